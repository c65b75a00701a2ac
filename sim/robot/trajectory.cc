// sim/robot/trajectory.cc — the synchronised trapezoidal profiles.
//
// Joint i alone, distance D, limits v and a: T_i = D/v + v/a if D >= v²/a (it cruises),
// else 2 sqrt(D/a). T = max T_i. At T, joint i keeps its acceleration a and cruises at the
// speed c that covers D in T: D = c (T - c/a), the smaller root c = (aT - sqrt(a²T² - 4aD))/2,
// which is <= v because T >= T_i (c = v exactly for the slowest, cruising joint; c = aT/2
// and no cruise for the slowest, triangular one).
#include "sim/robot/trajectory.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace hrc::sim {

Result<Trajectory> Trajectory::Plan(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1,
                                    const Eigen::VectorXd& max_velocity,
                                    const Eigen::VectorXd& max_acceleration) {
  const Eigen::Index n = q0.size();
  if (q1.size() != n || max_velocity.size() != n || max_acceleration.size() != n) {
    return InvalidArgument("trajectory: q0, q1 and the limits differ in size");
  }
  Trajectory tr;
  tr.q0_ = q0;
  tr.q1_ = q1;
  tr.profiles_.resize(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = max_velocity[i], a = max_acceleration[i];
    if (!std::isfinite(q0[i]) || !std::isfinite(q1[i])) {
      return InvalidArgument("trajectory: joint " + std::to_string(i) +
                             ": a position is not finite");
    }
    if (!(v > 0) || !(a > 0) || !std::isfinite(v) || !std::isfinite(a)) {
      return InvalidArgument("trajectory: joint " + std::to_string(i) +
                             ": limits must be finite and > 0");
    }
    Profile& p = tr.profiles_[static_cast<size_t>(i)];
    const double d = q1[i] - q0[i];
    p.distance = std::abs(d);
    p.sign = d > 0 ? 1 : (d < 0 ? -1 : 0);
    p.accel = a;
    const double alone =
        p.distance >= v * v / a ? p.distance / v + v / a : 2 * std::sqrt(p.distance / a);
    tr.duration_ = std::max(tr.duration_, alone);
  }
  const double t = tr.duration_;
  for (Eigen::Index i = 0; i < n; ++i) {
    Profile& p = tr.profiles_[static_cast<size_t>(i)];
    if (p.distance == 0) continue;
    const double a = p.accel;
    const double disc = std::max(0.0, a * a * t * t - 4 * a * p.distance);
    p.cruise = std::min((a * t - std::sqrt(disc)) / 2, max_velocity[i]);
    p.ramp = std::min(p.cruise / a, t / 2);
  }
  return tr;
}

Eigen::VectorXd Trajectory::Position(double t, Eigen::VectorXd* velocity) const {
  const Eigen::Index n = q0_.size();
  if (velocity != nullptr) velocity->setZero(n);
  if (t <= 0) return q0_;
  if (t >= duration_) return q1_;
  Eigen::VectorXd q(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Profile& p = profiles_[static_cast<size_t>(i)];
    double s = 0, ds = 0;  // distance covered, speed
    if (p.distance != 0) {
      const double left = duration_ - t;
      if (t < p.ramp) {
        s = 0.5 * p.accel * t * t;
        ds = p.accel * t;
      } else if (left > p.ramp) {
        s = 0.5 * p.accel * p.ramp * p.ramp + p.cruise * (t - p.ramp);
        ds = p.cruise;
      } else {
        s = p.distance - 0.5 * p.accel * left * left;
        ds = p.accel * left;
      }
    }
    q[i] = q0_[i] + p.sign * s;
    if (velocity != nullptr) (*velocity)[i] = p.sign * ds;
  }
  return q;
}

Result<WaypointTrajectory> WaypointTrajectory::Plan(const std::vector<Eigen::VectorXd>& waypoints,
                                                    const Eigen::VectorXd& max_velocity,
                                                    const Eigen::VectorXd& max_acceleration) {
  if (waypoints.empty()) return InvalidArgument("trajectory: no waypoints");
  WaypointTrajectory w;
  w.first_ = waypoints.front();
  w.starts_.push_back(0);
  for (size_t k = 0; k + 1 < waypoints.size(); ++k) {
    Result<Trajectory> s =
        Trajectory::Plan(waypoints[k], waypoints[k + 1], max_velocity, max_acceleration);
    if (!s.ok()) return s.status().Prefixed("segment " + std::to_string(k));
    w.starts_.push_back(w.starts_.back() + s.value().duration());
    w.segments_.push_back(std::move(s).value());
  }
  if (w.segments_.empty()) {  // one waypoint: check it like a segment to itself
    HRC_RETURN_IF_ERROR(
        Trajectory::Plan(w.first_, w.first_, max_velocity, max_acceleration).status());
  }
  return w;
}

Eigen::VectorXd WaypointTrajectory::Position(double t, Eigen::VectorXd* velocity) const {
  if (segments_.empty()) {
    if (velocity != nullptr) velocity->setZero(first_.size());
    return first_;
  }
  // The last segment whose start is <= t (the first for t before 0).
  const auto it = std::upper_bound(starts_.begin(), starts_.end() - 1, t);
  const size_t k = it == starts_.begin() ? 0 : static_cast<size_t>(it - starts_.begin()) - 1;
  return segments_[std::min(k, segments_.size() - 1)].Position(t - starts_[k], velocity);
}

}  // namespace hrc::sim
