// sim/table/robot_driver.cc — see robot_driver.h.
#include "sim/table/robot_driver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/robot/ik.h"

namespace hrc::sim {
namespace {

// An IK seed with the elbow bent, from which both arms reach the table in front of the
// robot (robot_driver_test checks the default scene's grasp from it).
Eigen::VectorXd BentElbowSeed(const Eigen::VectorXd& q, size_t arm_base) {
  Eigen::VectorXd seed = q;
  seed[static_cast<Eigen::Index>(arm_base + 1)] = -0.8;
  seed[static_cast<Eigen::Index>(arm_base + 2)] = -1.5;
  return seed;
}

std::string Short(const char* arm, const IkResult& ik) {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "the %s arm cannot reach its grasp point (IK ended %.3f m and %.3f rad short)", arm,
                ik.position_error, ik.orientation_error);
  return buf;
}

}  // namespace

HoldPlan PlanHold(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::Isometry3d& top,
                  const SmallTableGeometry& geometry, const HoldOptions& options) {
  HoldPlan plan;
  const Eigen::Vector3d half = geometry.top_size / 2;
  const Eigen::Vector3d centre = top.translation();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // The four side edges in the tabletop's frame: outward normal and half length along it.
  struct Edge {
    Eigen::Vector3d normal_local;
    double distance;     // from the centre to the edge
    double half_length;  // along the edge
    Eigen::Vector3d along_local;
  };
  const Edge edges[4] = {{Eigen::Vector3d::UnitX(), half.x(), half.y(), Eigen::Vector3d::UnitY()},
                         {-Eigen::Vector3d::UnitX(), half.x(), half.y(), Eigen::Vector3d::UnitY()},
                         {Eigen::Vector3d::UnitY(), half.y(), half.x(), Eigen::Vector3d::UnitX()},
                         {-Eigen::Vector3d::UnitY(), half.y(), half.x(), Eigen::Vector3d::UnitX()}};
  Eigen::Vector3d to_robot = options.robot_xy - centre;
  to_robot.z() = 0;
  to_robot.normalize();
  const Edge* best = &edges[0];
  double best_dot = -2;
  for (const Edge& e : edges) {
    Eigen::Vector3d n = top.linear() * e.normal_local;
    n.z() = 0;
    const double d = n.normalized().dot(to_robot);
    if (d > best_dot + 1e-12) {
      best_dot = d;
      best = &e;
    }
  }
  Eigen::Vector3d normal = top.linear() * best->normal_local;  // outward, towards the robot
  normal.z() = 0;
  normal.normalize();
  Eigen::Vector3d along = normal.cross(up);  // along the edge, to the robot's left
  const Eigen::Vector3d edge_mid = centre + normal * best->distance;
  const double offset = std::min(options.grasp_offset, std::max(0.0, best->half_length - 0.04));
  // The grasp frame's z is the approach (towards the tabletop), y the fingers' closing
  // axis (vertical: they pinch the tabletop's thickness), x = y × z.
  Eigen::Matrix3d r;
  const Eigen::Vector3d z = -normal;
  const Eigen::Vector3d y = up;
  r.col(0) = y.cross(z);
  r.col(1) = y;
  r.col(2) = z;
  plan.left_target.linear() = r;
  plan.right_target.linear() = r;
  plan.left_target.translation() = edge_mid + along * offset;
  plan.right_target.translation() = edge_mid - along * offset;

  const IkResult left = SolveArmIk(model, Arm::kLeft, plan.left_target, BentElbowSeed(q, kLeftArm));
  const IkResult right =
      SolveArmIk(model, Arm::kRight, plan.right_target, BentElbowSeed(q, kRightArm));
  if (!left.success) {
    plan.why = Short("left", left);
    return plan;
  }
  if (!right.success) {
    plan.why = Short("right", right);
    return plan;
  }
  plan.q_grasp = q;
  plan.q_grasp.segment(kLeftArm, kArmDof) = left.q.segment(kLeftArm, kArmDof);
  plan.q_grasp.segment(kRightArm, kArmDof) = right.q.segment(kRightArm, kArmDof);
  const double open = model.actuated(kLeftHand).limits.upper;
  plan.q_grasp[static_cast<Eigen::Index>(kLeftHand)] = open;
  plan.q_grasp[static_cast<Eigen::Index>(kRightHand)] = open;
  // The approach: the same orientation, `approach` back along the normal, from the grasp.
  Eigen::Isometry3d la = plan.left_target, ra = plan.right_target;
  la.translation() += normal * options.approach;
  ra.translation() += normal * options.approach;
  const IkResult lpre = SolveArmIk(model, Arm::kLeft, la, plan.q_grasp);
  const IkResult rpre = SolveArmIk(model, Arm::kRight, ra, plan.q_grasp);
  if (!lpre.success || !rpre.success) {
    plan.why =
        Short(lpre.success ? "right" : "left", lpre.success ? rpre : lpre) + " on the way in";
    return plan;
  }
  plan.q_approach = plan.q_grasp;
  plan.q_approach.segment(kLeftArm, kArmDof) = lpre.q.segment(kLeftArm, kArmDof);
  plan.q_approach.segment(kRightArm, kArmDof) = rpre.q.segment(kRightArm, kArmDof);
  plan.feasible = true;
  return plan;
}

Result<WaypointTrajectory> PlanMotion(const RobotModel& model,
                                      const std::vector<Eigen::VectorXd>& waypoints) {
  return WaypointTrajectory::Plan(waypoints, model.VelocityLimits(), model.AccelerationLimits());
}

}  // namespace hrc::sim
