// sim/render/scene.h — what the simulated RGB-D camera sees: a list of simple primitives in
// the cell frame (metres, z up by the table cell's convention, though nothing here assumes
// it), each with an albedo and a body label, plus the background and the light.
// See sim/render/README.md.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace hrc::sim {

enum class PrimitiveKind : uint8_t {
  kBox,       // centred on the pose origin; half_extents along local x, y, z
  kCylinder,  // axis = local z; radius, half_length
  kCapsule,   // segment a..b in the cell frame (pose unused), radius
  kSphere,    // centre = pose translation, radius
  kPlane,     // infinite plane through the pose origin, normal = local +z; seen from both sides
};

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  // Cell-from-local pose (T_cell_primitive). Unused by kCapsule.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents{0.1, 0.1, 0.1};    // kBox
  double radius = 0.05;                           // kCylinder, kCapsule, kSphere
  double half_length = 0.1;                       // kCylinder
  Eigen::Vector3d a{0, 0, 0}, b{0, 0, 0.1};       // kCapsule endpoints, cell frame
  std::array<float, 3> albedo{0.7f, 0.7f, 0.7f};  // linear RGB in [0, 1]
  uint16_t label = 0;                             // body id; 0 = background

  static Primitive Box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half_extents,
                       std::array<float, 3> albedo, uint16_t label);
  static Primitive Cylinder(const Eigen::Isometry3d& pose, double radius, double half_length,
                            std::array<float, 3> albedo, uint16_t label);
  static Primitive Capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                           std::array<float, 3> albedo, uint16_t label);
  static Primitive Sphere(const Eigen::Vector3d& centre, double radius, std::array<float, 3> albedo,
                          uint16_t label);
  static Primitive Plane(const Eigen::Isometry3d& pose, std::array<float, 3> albedo,
                         uint16_t label);
};

struct Scene {
  std::vector<Primitive> primitives;
  // Pixels that hit nothing. Default: black, no depth reading (0).
  std::array<uint8_t, 3> background_rgb{0, 0, 0};
  double background_depth_m = 0;  // > 0: a frontal wall at this camera z. Default: 0 (none)
  // Lambert shading: colour = albedo * (ambient + diffuse * max(0, n . light)).
  // light_dir_cell points from the surface towards the light. Default: from above, oblique.
  Eigen::Vector3d light_dir_cell{0.3, -0.4, 1.0};  // normalised by Render
  float ambient = 0.25f;                           // Default: 0.25
  float diffuse = 0.75f;                           // Default: 0.75
};

}  // namespace hrc::sim
