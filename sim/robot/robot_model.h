// sim/robot/robot_model.h — the HIRO-like humanoid of the table cell as a kinematic tree:
// loaded from a URDF (config/robots/hiro.urdf), its actuated joints in a fixed order with
// their limits, forward kinematics of every link and named frame, and the collision
// capsules in the cell frame for a renderer and a physics world. Inverse kinematics:
// sim/robot/ik.h; joint trajectories: sim/robot/trajectory.h; figures, frames and the
// capsule convention: sim/robot/README.md.
//
// liburdfdom stays in robot_model.cc. A RobotModel is immutable after loading: every
// method is const, pure and thread-safe; copy and move are allowed (plain values).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::sim {

// The actuated joints, in the order of every joint vector q of this library: waist, neck,
// left arm, right arm, grippers. A URDF must declare all of them and no other actuated
// (revolute or prismatic, non-mimic) joint.
inline constexpr std::array<const char*, 17> kJointOrder = {
    "CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1",  // 0-2
    "LARM_JOINT0",  "LARM_JOINT1", "LARM_JOINT2",
    "LARM_JOINT3",  "LARM_JOINT4", "LARM_JOINT5",  // 3-8
    "RARM_JOINT0",  "RARM_JOINT1", "RARM_JOINT2",
    "RARM_JOINT3",  "RARM_JOINT4", "RARM_JOINT5",  // 9-14
    "LHAND_JOINT",  "RHAND_JOINT"};                // 15-16
inline constexpr size_t kWaist = 0, kHeadYaw = 1, kHeadPitch = 2, kLeftArm = 3, kRightArm = 9,
                        kLeftHand = 15, kRightHand = 16, kArmDof = 6;

// Named frames (links of the URDF).
inline constexpr const char* kBaseFrame = "WAIST";
inline constexpr const char* kLeftGraspFrame = "LARM_GRASP";
inline constexpr const char* kRightGraspFrame = "RARM_GRASP";
inline constexpr const char* kCameraFrame = "HEAD_CAMERA";  // optical: z forward, x right, y down

// Acceleration limits (URDF has none), chosen by the joint's name prefix.
struct AccelerationDefaults {
  double waist = 3.0;    // CHEST_*, rad/s². Default: 3
  double head = 6.0;     // HEAD_*, rad/s². Default: 6
  double arm = 6.0;      // LARM_*, RARM_*, rad/s². Default: 6
  double gripper = 0.2;  // LHAND_*, RHAND_*, m/s². Default: 0.2
};

enum class JointType { kFixed, kRevolute, kPrismatic };

struct JointLimits {
  double lower = 0;  // rad (revolute) or m (prismatic)
  double upper = 0;
  double velocity = 0;      // rad/s or m/s, > 0
  double acceleration = 0;  // rad/s² or m/s², > 0 (from AccelerationDefaults)
  double effort = 0;        // N·m or N, as written; unused by the kinematics
};

// A capsule: the segment a-b swept by a sphere of `radius`.
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0;
};

struct Link {
  std::string name;
  int parent_joint = -1;          // index into joints(); -1 for the root
  double mass = 0;                // kg; 0 without <inertial>
  std::vector<Capsule> capsules;  // in the link's frame
};

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1, child_link = -1;                     // indices into links()
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // child link frame at q = 0,
                                                             // in the parent link's frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // unit, in the child link's frame
  int index = -1;  // position in q, -1 for a fixed or a mimic joint
  int mimic = -1;  // a mimic joint: value = multiplier * q[mimic] + offset
  double mimic_multiplier = 1, mimic_offset = 0;
  JointLimits limits;  // as written (a mimic joint's are not enforced)
};

// A capsule in the cell frame, with the link it belongs to.
struct PlacedCapsule {
  int link = -1;  // index into links()
  Capsule capsule;
};

class RobotModel {
 public:
  // Reads and checks the URDF at `path`: kNotFound if it cannot be opened, kInvalidArgument
  // for anything wrong in it (messages name the file, the line and the element).
  static Result<RobotModel> Load(const std::string& path,
                                 const AccelerationDefaults& acceleration = {});
  // The same from text; `source` names it in errors.
  static Result<RobotModel> Parse(const std::string& xml, const std::string& source,
                                  const AccelerationDefaults& acceleration = {});

  RobotModel(const RobotModel&) = default;
  RobotModel& operator=(const RobotModel&) = default;
  RobotModel(RobotModel&&) noexcept = default;
  RobotModel& operator=(RobotModel&&) noexcept = default;

  size_t dof() const { return actuated_.size(); }  // kJointOrder.size()
  // The actuated joint q[i] (an index into joints()).
  const Joint& actuated(size_t i) const { return joints_[actuated_[i]]; }
  const std::vector<Link>& links() const { return links_; }     // parents before children
  const std::vector<Joint>& joints() const { return joints_; }  // parents before children
  std::optional<int> LinkIndex(std::string_view name) const;
  std::optional<int> JointIndex(std::string_view name) const;  // into joints()

  Eigen::VectorXd LowerLimits() const;
  Eigen::VectorXd UpperLimits() const;
  Eigen::VectorXd VelocityLimits() const;
  Eigen::VectorXd AccelerationLimits() const;
  // q with each entry clamped to its joint's [lower, upper]. REQUIRES: q.size() == dof().
  Eigen::VectorXd Clamp(const Eigen::VectorXd& q) const;

  // Where WAIST stands in the cell. Default: identity (the cell frame is WAIST's).
  const Eigen::Isometry3d& base_pose() const { return base_pose_; }
  void set_base_pose(const Eigen::Isometry3d& pose) { base_pose_ = pose; }

  // Every link's pose in the cell frame, indexed like links(). REQUIRES: q.size() == dof().
  std::vector<Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q) const;
  // One named frame's pose (any link: LARM_GRASP, HEAD_CAMERA, ...); nullopt for an
  // unknown name. REQUIRES: q.size() == dof().
  std::optional<Eigen::Isometry3d> FramePose(const Eigen::VectorXd& q,
                                             std::string_view frame) const;
  // Every link's capsules in the cell frame, links in links() order.
  std::vector<PlacedCapsule> Capsules(const Eigen::VectorXd& q) const;

  // The actuated joints (indices into q) from the root to `link`, root first.
  std::vector<int> ChainTo(int link) const;
  // The value of joints()[j] for q (0 for a fixed joint).
  double JointValue(const Eigen::VectorXd& q, int j) const;

 private:
  RobotModel() = default;

  std::string source_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<int> actuated_;  // q index -> joints_ index
  Eigen::Isometry3d base_pose_ = Eigen::Isometry3d::Identity();
};

}  // namespace hrc::sim
