// sim/robot/ik.cc — damped least squares: Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e over the geometric
// Jacobian of the frame, e = [p_t − p; w · θ u] with θ u the axis-angle of R_t Rᵀ.
#include "sim/robot/ik.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace hrc::sim {
namespace {

struct Residual {
  Eigen::Matrix<double, 6, 1> e;
  double position = 0, orientation = 0;
};

Residual ResidualOf(const Eigen::Isometry3d& target, const Eigen::Isometry3d& at, double w) {
  Residual r;
  const Eigen::Vector3d dp = target.translation() - at.translation();
  const Eigen::AngleAxisd rot(target.linear() * at.linear().transpose());
  r.e.head<3>() = dp;
  r.e.tail<3>() = w * rot.angle() * rot.axis();
  r.position = dp.norm();
  r.orientation = std::abs(rot.angle());
  return r;
}

}  // namespace

IkResult SolveIk(const RobotModel& model, std::string_view frame, const std::vector<int>& joints,
                 const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                 const IkOptions& options) {
  IkResult out;
  out.q = seed;
  const std::optional<int> tip = model.LinkIndex(frame);
  if (!tip) {
    out.status = InvalidArgument("IK: no frame '" + std::string(frame) + "'");
    return out;
  }
  if (static_cast<size_t>(seed.size()) != model.dof()) {
    out.status = InvalidArgument("IK: the seed has " + std::to_string(seed.size()) +
                                 " joints, the model " + std::to_string(model.dof()));
    return out;
  }
  for (int k : joints) {
    if (k < 0 || static_cast<size_t>(k) >= model.dof()) {
      out.status = InvalidArgument("IK: joint index " + std::to_string(k) + " out of range");
      return out;
    }
  }
  const double w = options.orientation_weight;
  const int n = static_cast<int>(joints.size());
  Eigen::VectorXd q = model.Clamp(seed);
  Eigen::MatrixXd jac(6, n);
  for (int it = 0;; ++it) {
    const std::vector<Eigen::Isometry3d> poses = model.LinkPoses(q);
    const Eigen::Isometry3d& at = poses[*tip];
    const Residual r = ResidualOf(target, at, w);
    out.q = q;
    out.position_error = r.position;
    out.orientation_error = r.orientation;
    out.iterations = it;
    if (r.position < options.position_tolerance && r.orientation < options.orientation_tolerance) {
      out.success = true;
      return out;
    }
    if (it == options.max_iterations) return out;

    for (int c = 0; c < n; ++c) {
      const Joint& joint = model.actuated(joints[c]);
      const Eigen::Isometry3d& frame_c = poses[joint.child_link];
      const Eigen::Vector3d axis = frame_c.linear() * joint.axis;
      if (joint.type == JointType::kRevolute) {
        jac.col(c).head<3>() = axis.cross(at.translation() - frame_c.translation());
        jac.col(c).tail<3>() = w * axis;
      } else {
        jac.col(c).head<3>() = axis;
        jac.col(c).tail<3>().setZero();
      }
    }
    // Two passes at most: a joint at a limit that the first step pushes further out is
    // held (its column zeroed) and the step is solved again without it.
    Eigen::VectorXd dq;
    for (int pass = 0; pass < 2; ++pass) {
      const Eigen::Matrix<double, 6, 6> a =
          jac * jac.transpose() +
          options.damping * options.damping * Eigen::Matrix<double, 6, 6>::Identity();
      dq = jac.transpose() * a.ldlt().solve(r.e);
      bool held = false;
      for (int c = 0; c < n; ++c) {
        const JointLimits& lim = model.actuated(joints[c]).limits;
        const double v = q[joints[c]];
        if ((v <= lim.lower && dq[c] < 0) || (v >= lim.upper && dq[c] > 0)) {
          if (!jac.col(c).isZero()) held = true;
          jac.col(c).setZero();
        }
      }
      if (!held) break;
    }
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step) dq *= options.max_step / largest;
    for (int c = 0; c < n; ++c) q[joints[c]] += dq[c];
    q = model.Clamp(q);
  }
}

IkResult SolveArmIk(const RobotModel& model, Arm arm, const Eigen::Isometry3d& target,
                    const Eigen::VectorXd& seed, const IkOptions& options) {
  const size_t first = arm == Arm::kLeft ? kLeftArm : kRightArm;
  std::vector<int> joints;
  if (options.use_waist) joints.push_back(static_cast<int>(kWaist));
  for (size_t i = 0; i < kArmDof; ++i) joints.push_back(static_cast<int>(first + i));
  return SolveIk(model, arm == Arm::kLeft ? kLeftGraspFrame : kRightGraspFrame, joints, target,
                 seed, options);
}

}  // namespace hrc::sim
