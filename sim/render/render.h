// sim/render/render.h — a deterministic CPU ray caster for the simulated Kinect v1: one
// colour image, one depth image and one label image of a Scene, seen from a pinhole camera.
//
// Each primitive is moved into the camera frame once per frame (float), its bounding box is
// projected to a screen rectangle, and only the pixels of that rectangle are ray-tested
// against it, into a z-buffer; a second pass shades each pixel from the primitive that won
// it. The result is the same as testing every ray against every primitive (render_test
// checks it against such a loop). See sim/render/README.md.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "sim/render/camera.h"
#include "sim/render/scene.h"

namespace hrc::sim {

namespace render_internal {
// One primitive moved into the camera frame for one frame; filled by Render.
struct CameraPrimitive {
  int kind = 0;
  uint16_t label = 0;
  float albedo[3] = {0, 0, 0};
  float m[9] = {};              // local-from-camera rotation, row-major: dir_local = m * dir_camera
  float o[3] = {};              // the camera centre in the local frame
  float h[3] = {};              // box half extents; cylinder (r, r, half_length)
  float inv_h[3] = {};          // box: 1 / h
  uint8_t face_rgb[6][3] = {};  // box: shaded colour of each face; plane: [0]
  float r = 0;                  // radius (cylinder, capsule, sphere)
  float pa[3] = {};             // capsule/sphere: first point (centre) in the camera frame
  float ba[3] = {};             // capsule: b - a in the camera frame
  float baba = 0;               // capsule: |b - a|^2
  float w[3] = {};              // capsule: unit axis (b - a) / len, camera frame
  float op[3] = {};             // capsule: camera centre - a, less its component along w
  float ow = 0, len = 0;        // capsule: (camera centre - a) . w; |b - a|
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  // inclusive pixel rectangle; empty if u1 < u0
};
}  // namespace render_internal

// Images of one frame, row-major, tightly packed, width * height pixels. Render sizes them on
// first use (or when the camera's size changes) and reuses them afterwards: no allocation
// per frame once sized. Copyable and movable (plain buffers).
struct RenderOutput {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb8;      // 3 bytes per pixel, R G B
  std::vector<uint16_t> depth16;  // millimetres along the optical axis (camera z); 0 = none
  std::vector<uint16_t> label;    // Primitive::label of the surface seen; 0 = background
  std::vector<float> depth_m;     // camera z in metres, float; 0 = none (the noise model's input)
  std::vector<float> cos_incidence;  // cos of the angle between surface normal and ray; 0 = none

  // Scratch reused between frames; not part of the result.
  std::vector<int32_t> hit;                     // index of the winning primitive, -1 = none
  std::vector<float> ray_x, ray_y;              // (u - cx) / fx per column, (v - cy) / fy per row
  std::vector<float> inv_ray_norm;              // 1 / |(x, y, 1)| per pixel
  CameraIntrinsics rays_for{0, 0, 0, 0, 0, 0};  // the camera ray_x, ray_y, inv_ray_norm are for
  std::vector<render_internal::CameraPrimitive> prims;
  std::vector<float> noisy_z;        // ApplyKinectNoise: one row of noisy depth
  std::vector<uint64_t> noise_bits;  // ApplyKinectNoise: one row of random words
};

// Near clipping distance of the ray caster (camera z, metres): surfaces nearer are not seen.
inline constexpr float kRenderNearM = 0.05f;

// Renders `scene` through `camera` placed at T_cell_camera (OpenCV optical frame) into
// *out (resized if needed). Deterministic: the same inputs give the same bytes. A camera
// inside a primitive does not see that primitive. Scene::primitives must hold fewer than
// 2^31 entries. [any thread; `out` must not be shared during the call]
void Render(const Scene& scene, const CameraIntrinsics& camera,
            const Eigen::Isometry3d& T_cell_camera, RenderOutput& out);

}  // namespace hrc::sim
