// sim/table/robot_driver.h — how the table cell's robot holds the tabletop: the two grasp
// points on the tabletop's edge nearest the robot, the arms' inverse kinematics there, and
// the joint-space motion to them and back (sim/table/README.md, "The robot's driver").
// Until the motion plugin exists (issue 13) the motion interpolates in joint space, with
// no collision check.
//
// Pure: every function is a function of its arguments. The same plan is the truth the
// stand-in perception reports as "a feasible grasp point" (perception.estimate_tabletop).
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "hrc/status.hpp"
#include "sim/physics/table_cell.h"
#include "sim/robot/robot_model.h"
#include "sim/robot/trajectory.h"

namespace hrc::sim {

struct HoldOptions {
  // The grasp points' distance from the edge's middle, along the edge. Default: 0.12 m
  // (clamped to leave 0.04 m to the edge's ends).
  double grasp_offset = 0.12;
  // How far before the edge each gripper stops on its way in and out. Default: 0.08 m
  double approach = 0.08;
  // Where the robot is: the grasped edge is the one whose outward normal points most
  // towards this point (its WAIST, projected). Default: the cell origin.
  Eigen::Vector3d robot_xy = Eigen::Vector3d::Zero();
};

// A plan to hold the tabletop lying at `top` (its centre's pose).
struct HoldPlan {
  bool feasible = false;
  std::string why;  // when not feasible: which arm, and how far short its IK ended
  Eigen::Isometry3d left_target = Eigen::Isometry3d::Identity();   // LARM_GRASP at the grasp
  Eigen::Isometry3d right_target = Eigen::Isometry3d::Identity();  // RARM_GRASP at the grasp
  Eigen::VectorXd q_approach;  // both grippers `approach` short of the edge, open
  Eigen::VectorXd q_grasp;     // both grippers at the edge, open
};

// The grasp targets and the arms' joints for them, from the robot's joints `q` (the rest of
// q is kept: waist, neck). Grippers open; the caller closes them (q[kLeftHand] = 0 ...).
HoldPlan PlanHold(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::Isometry3d& top,
                  const SmallTableGeometry& geometry, const HoldOptions& options = {});

// The motion through `waypoints` at the robot's limits (rest at each).
Result<WaypointTrajectory> PlanMotion(const RobotModel& model,
                                      const std::vector<Eigen::VectorXd>& waypoints);

}  // namespace hrc::sim
