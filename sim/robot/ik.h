// sim/robot/ik.h — inverse kinematics of one arm's grasp frame (position and orientation)
// by damped least squares, from a seed configuration. Deterministic: a fixed number of
// iterations at most, a fixed damping, no randomness, no restarts; the joints stay inside
// their limits (clamped after every step, a joint held at a limit leaves the Jacobian
// while the step would push it further). Choices: sim/robot/README.md, "IK".
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/status.hpp"
#include "sim/robot/robot_model.h"

namespace hrc::sim {

enum class Arm { kLeft, kRight };

struct IkOptions {
  int max_iterations = 200;          // Default: 200
  double damping = 0.02;             // λ of (J Jᵀ + λ² I). Default: 0.02
  double max_step = 0.25;            // rad (or m): the largest |Δq_i| of one step. Default: 0.25
  double position_tolerance = 1e-6;  // m: success when under it and ... Default: 1e-6
  double orientation_tolerance = 1e-5;  // rad: ... the rotation angle is under this. Default: 1e-5
  double orientation_weight = 0.3;      // m per rad: weighs the rotation error against the
                                        // position error in one residual. Default: 0.3
  bool use_waist = false;  // SolveArmIk: CHEST_JOINT0 moves too (else held). Default: false
};

struct IkResult {
  bool success = false;          // both errors under their tolerances
  Eigen::VectorXd q;             // the seed with the solved joints replaced; within limits
  double position_error = 0;     // m, |p_target - p(q)|
  double orientation_error = 0;  // rad, the angle of R_target R(q)ᵀ
  int iterations = 0;            // steps taken
  Status status;  // invalid_argument for bad input only (unknown frame, wrong size); else ok
};

// Moves the joints `joints` (indices into q) so that `frame` reaches `target` (cell frame),
// starting from `seed` (size dof()). Joints outside the frame's chain do not move it.
IkResult SolveIk(const RobotModel& model, std::string_view frame, const std::vector<int>& joints,
                 const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                 const IkOptions& options = {});

// The arm's six joints (and CHEST_JOINT0 if options.use_waist) for its grasp frame
// (LARM_GRASP / RARM_GRASP).
IkResult SolveArmIk(const RobotModel& model, Arm arm, const Eigen::Isometry3d& target,
                    const Eigen::VectorXd& seed, const IkOptions& options = {});

}  // namespace hrc::sim
