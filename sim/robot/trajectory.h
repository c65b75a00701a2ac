// sim/robot/trajectory.h — joint-space motions at the joints' velocity and acceleration
// limits: from q0 to q1 every joint follows a trapezoidal (or, if too short to cruise,
// triangular) velocity profile at its own acceleration limit, its cruise speed lowered so
// that all joints start and stop together at the slowest joint's time; a sequence of
// waypoints is a chain of such rest-to-rest segments. Pure, doubles, deterministic:
// sampled at any virtual time t (seconds from the start). Choices: sim/robot/README.md.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::sim {

class Trajectory {
 public:
  // Errors (kInvalidArgument): sizes differ, a non-finite entry, a limit not > 0.
  static Result<Trajectory> Plan(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1,
                                 const Eigen::VectorXd& max_velocity,
                                 const Eigen::VectorXd& max_acceleration);

  Trajectory(const Trajectory&) = default;
  Trajectory& operator=(const Trajectory&) = default;
  Trajectory(Trajectory&&) noexcept = default;
  Trajectory& operator=(Trajectory&&) noexcept = default;

  double duration() const { return duration_; }  // s; 0 when q0 == q1
  const Eigen::VectorXd& start() const { return q0_; }
  const Eigen::VectorXd& end() const { return q1_; }
  // Position (and velocity, if `velocity` is not null) at t; before 0: q0 at rest, from
  // duration() on: exactly q1 at rest.
  Eigen::VectorXd Position(double t, Eigen::VectorXd* velocity = nullptr) const;

 private:
  Trajectory() = default;
  struct Profile {
    double distance = 0;  // |q1 - q0|
    double sign = 0;      // of q1 - q0
    double accel = 0;     // the joint's acceleration limit
    double cruise = 0;    // the top speed, <= the velocity limit
    double ramp = 0;      // cruise / accel: the time to reach it
  };
  Eigen::VectorXd q0_, q1_;
  std::vector<Profile> profiles_;
  double duration_ = 0;
};

// Waypoints w0 .. wn: segment k is the Trajectory from w(k) to w(k+1), at rest at each.
class WaypointTrajectory {
 public:
  // REQUIRES nothing; errors (kInvalidArgument): fewer than one waypoint, or those of
  // Trajectory::Plan, prefixed "segment k: ".
  static Result<WaypointTrajectory> Plan(const std::vector<Eigen::VectorXd>& waypoints,
                                         const Eigen::VectorXd& max_velocity,
                                         const Eigen::VectorXd& max_acceleration);

  WaypointTrajectory(const WaypointTrajectory&) = default;
  WaypointTrajectory& operator=(const WaypointTrajectory&) = default;
  WaypointTrajectory(WaypointTrajectory&&) noexcept = default;
  WaypointTrajectory& operator=(WaypointTrajectory&&) noexcept = default;

  double duration() const { return starts_.back(); }
  const std::vector<Trajectory>& segments() const { return segments_; }
  double segment_start(size_t k) const { return starts_[k]; }  // s
  Eigen::VectorXd Position(double t, Eigen::VectorXd* velocity = nullptr) const;

 private:
  WaypointTrajectory() = default;
  Eigen::VectorXd first_;
  std::vector<Trajectory> segments_;
  std::vector<double> starts_;  // starts_[k]: segment k's start; back(): the end
};

}  // namespace hrc::sim
