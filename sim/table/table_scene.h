// sim/table/table_scene.h — the table cell's bodies in one place: the physics world
// (sim/physics) holding the work table, the small table's tabletop and legs, the robot's
// link capsules and the person's capsules as kinematic bodies; the robot's model
// (sim/robot) that poses its links and its head camera; and the camera's view of it all
// (sim/render), rendered from the physics state. The sim.table world drives it: it sets
// the robot's joints and the person's arms, steps the physics and renders a frame
// (sim/table/README.md, "The scene").
//
// Not thread-safe: one thread (the world's) calls every member.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hrc/status.hpp"
#include "sim/physics/physics_world.h"
#include "sim/physics/table_cell.h"
#include "sim/render/camera.h"
#include "sim/render/kinect_noise.h"
#include "sim/render/render.h"
#include "sim/render/scene.h"
#include "sim/robot/robot_model.h"
#include "sim/table/person.h"

namespace hrc::sim {

// Labels of the render's label image (ground truth): which body a pixel shows.
inline constexpr uint16_t kLabelWorkTable = 1;
inline constexpr uint16_t kLabelTabletop = 2;
inline constexpr uint16_t kLabelLeg0 = 3;      // legs 0..3: 3..6
inline constexpr uint16_t kLabelRobot0 = 16;   // + the capsule's index in RobotModel::Capsules
inline constexpr uint16_t kLabelPerson0 = 64;  // + the capsule's index in BodyCapsules

struct TableSceneConfig {
  std::string urdf;  // the robot's URDF (config/robots/hiro.urdf)
  // Where WAIST stands in the cell (x forward towards the person, z up). Default: 0.80 m up.
  Eigen::Isometry3d robot_base = Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.80));
  // The work table: x from 0.25 to 1.15 m, y +-0.6 m, top at 0.72 m.
  WorkTableGeometry work_table = {Eigen::Vector3d(0.9, 1.2, 0.72), Eigen::Vector3d(0.70, 0, 0)};
  SmallTableGeometry small_table;
  PersonBody person;
  PhysicsConfig physics;
  CameraIntrinsics camera = CameraIntrinsics::KinectVga();
  bool noise = true;  // the Kinect noise model on the rendered frame. Default: on
  NoiseConfig noise_config;
  // Linear RGB albedos.
  std::array<float, 3> work_table_albedo{0.55f, 0.45f, 0.35f};
  std::array<float, 3> tabletop_albedo{0.85f, 0.80f, 0.70f};
  std::array<float, 3> leg_albedo{0.35f, 0.25f, 0.15f};
  std::array<float, 3> robot_albedo{0.80f, 0.80f, 0.82f};
};

class TableScene {
 public:
  // Loads the robot, checks the config and builds the world: the tabletop lying on the work
  // table in front of the person, the legs lying beside it, the robot at q = 0 with the
  // neck pitched down to the table, the person's hands at rest over the table edge.
  static Result<std::unique_ptr<TableScene>> Create(const TableSceneConfig& config);

  TableScene(const TableScene&) = delete;
  TableScene& operator=(const TableScene&) = delete;
  ~TableScene();

  const TableSceneConfig& config() const { return config_; }
  PhysicsWorld& physics() { return *physics_; }
  const RobotModel& robot() const { return *robot_; }
  BodyId tabletop() const { return tabletop_; }
  BodyId leg(int i) const { return legs_[static_cast<size_t>(i)]; }
  // The body of a person's hand (its glove), to attach a carried part to.
  BodyId hand(Side side) const;
  // A robot link's body (its first capsule), e.g. "LARM_JOINT5_Link" to hold a part.
  std::optional<BodyId> RobotLinkBody(const std::string& link) const;

  // Poses the robot's link bodies for joint vector q (size robot().dof()). Physics sees the
  // motion at the next step.
  Status SetRobot(const Eigen::VectorXd& q);
  const Eigen::VectorXd& robot_q() const { return q_; }
  // Poses the person's body bodies for the two arms' postures.
  Status SetPerson(const ArmPose& left, const ArmPose& right);
  const ArmPose& arm(Side side) const { return side == Side::kLeft ? left_ : right_; }

  // The head camera's pose in the cell (HEAD_CAMERA at the current q): optical frame.
  Eigen::Isometry3d CameraPose() const;
  // The render scene of the current state (every body, at its physics pose).
  const Scene& BuildScene();
  // Renders the camera's view of the current state; with noise on, `frame_seed` seeds it
  // (FrameSeed(run seed, frame number)). The result is valid until the next call.
  const RenderOutput& RenderFrame(uint64_t frame_seed);

 private:
  explicit TableScene(const TableSceneConfig& config);
  Status Build();

  TableSceneConfig config_;
  std::unique_ptr<RobotModel> robot_;
  std::unique_ptr<PhysicsWorld> physics_;
  BodyId work_table_{}, tabletop_{};
  std::array<BodyId, 4> legs_{};
  std::vector<BodyId> robot_bodies_;   // one per RobotModel::Capsules entry, in order
  std::vector<int> robot_body_link_;   // its link index
  std::vector<BodyId> person_bodies_;  // one per BodyCapsules entry, in order
  Eigen::VectorXd q_;
  ArmPose left_, right_;
  Scene scene_;
  RenderOutput frame_;
};

// The physics pose of a capsule a-b: centred, its local z along b - a.
Eigen::Isometry3d CapsulePose(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace hrc::sim
