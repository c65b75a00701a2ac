// sim/table/person.h — the simulated person of the table cell: a kinematic upper body
// (torso, two arms and gloved hands as capsules) whose hands move on minimum-jerk paths in
// virtual time, and the behaviour that decides what the person does, drawn from the seed
// (sim/table/README.md, "The person").
//
// Pure: time is an argument (integer ns of virtual time), randomness is a keyed draw of
// (seed, key) (sim/draw), nothing reads a clock or a file. Not thread-safe: the world that
// owns a Person calls it from its own thread only.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hrc::sim {

// Minimum-jerk interpolation from a to b (Flash and Hogan's profile
// s(u) = 10u^3 - 15u^4 + 6u^5): zero velocity and acceleration at both ends. u in [0, 1]
// (clamped).
Eigen::Vector3d MinJerk(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double u);

// A hand's path in virtual time: a rest point, then moves appended in time order, each a
// minimum-jerk segment to its target. Between and after moves the hand holds still.
class HandPath {
 public:
  explicit HandPath(const Eigen::Vector3d& rest) : rest_(rest) {}
  HandPath(const HandPath&) = default;
  HandPath& operator=(const HandPath&) = default;
  HandPath(HandPath&&) = default;
  HandPath& operator=(HandPath&&) = default;

  // Appends a move that starts at max(start_ns, EndTime()) and lasts duration_ns (>= 1 ms;
  // shorter is taken as 1 ms). Returns the move's end time.
  int64_t MoveTo(int64_t start_ns, int64_t duration_ns, const Eigen::Vector3d& target);
  // Drops every move that starts after t and cuts the one running at t so the hand stays
  // where it is at t: what a person does when interrupted.
  void StopAt(int64_t t);

  Eigen::Vector3d At(int64_t t) const;
  // True while a move runs at t (start <= t < end).
  bool Moving(int64_t t) const;
  // The end of the last move (0 when there is none).
  int64_t EndTime() const { return moves_.empty() ? 0 : moves_.back().end; }
  // Where the hand is once every move is done.
  Eigen::Vector3d Target() const { return moves_.empty() ? rest_ : moves_.back().to; }

 private:
  struct Move {
    int64_t start;
    int64_t end;
    Eigen::Vector3d from;
    Eigen::Vector3d to;
  };
  Eigen::Vector3d rest_;
  std::vector<Move> moves_;  // in time order, not overlapping
};

enum class Side { kLeft = 0, kRight = 1 };

// The body's dimensions, in metres, and the glove colour (config: person: in the cell).
struct PersonBody {
  // Where the person stands: the point on the floor between the feet; the person faces
  // `facing` (a horizontal unit vector; default: towards -x, the robot, across the work
  // table whose near edge is at x = 1.15).
  Eigen::Vector3d stand{1.30, 0.0, 0.0};
  Eigen::Vector3d facing{-1.0, 0.0, 0.0};
  // Shoulders a little lower than a standing adult's: the person leans over the table,
  // which the upright torso capsule does not show. Default: 1.30 m
  double shoulder_height = 1.30;
  double shoulder_half_width = 0.18;
  double hip_height = 0.90;
  double torso_radius = 0.15;
  double upper_arm = 0.30;  // shoulder to elbow
  double forearm = 0.27;    // elbow to wrist
  double arm_radius = 0.045;
  double hand_length = 0.10;  // wrist to finger tips, along the forearm
  double hand_radius = 0.045;
  std::array<uint8_t, 3> glove_rgb{40, 170, 60};  // a green glove
  std::array<uint8_t, 3> skin_rgb{200, 160, 130};
  std::array<uint8_t, 3> shirt_rgb{60, 70, 110};
};

// One capsule of the body: the segment a-b swept by a sphere of `radius`.
struct BodyCapsule {
  std::string name;  // "torso", "left_upper_arm", "left_forearm", "left_hand", ...
  Eigen::Vector3d a;
  Eigen::Vector3d b;
  double radius;
  std::array<uint8_t, 3> rgb;
};

// An arm's posture for a wrist target, by the two-link analytic solution with the elbow
// down and outwards. A target out of reach is pulled onto the reachable shell along the
// shoulder-target line and `reachable` is false.
struct ArmPose {
  Eigen::Vector3d shoulder;
  Eigen::Vector3d elbow;
  Eigen::Vector3d wrist;
  Eigen::Vector3d tip;  // the hand's far end
  bool reachable = true;
};

Eigen::Vector3d Shoulder(const PersonBody& body, Side side);
ArmPose SolveArm(const PersonBody& body, Side side, const Eigen::Vector3d& wrist_target);

// The body at one instant: torso, and per side upper arm, forearm and hand (the glove).
std::vector<BodyCapsule> BodyCapsules(const PersonBody& body, const ArmPose& left,
                                      const ArmPose& right);

// The person's free choices, each a keyed draw of the seed (keys in sim/table/README.md):
// what a real user decides that the robot must cope with.
struct BehaviourConfig {
  double p_bad_putdown = 0.3;   // the first put-down of the tabletop leaves no feasible grasp
  double p_far_leg = 0.4;       // one leg starts out of the person's reach (the robot passes it)
  double p_fail_attach = 0.15;  // a leg's first attachment fails
  double attach_min_s = 6.0, attach_max_s = 12.0;  // time to screw a leg in
  double react_min_s = 0.5, react_max_s = 1.5;     // from hearing a request to moving
  double reach_min_s = 0.8, reach_max_s = 1.6;     // one reaching move of a hand
};

class Behaviour {
 public:
  Behaviour(const BehaviourConfig& config, uint64_t seed) : config_(config), seed_(seed) {}
  Behaviour(const Behaviour&) = default;
  Behaviour& operator=(const Behaviour&) = default;

  // The order in which the person attaches at the four positions (indices 0..3 =
  // A1, A2, B1, B2): one of the 24 permutations.
  std::array<int, 4> PositionOrder() const;
  // Whether put-down number `attempt` (from 0) leaves no feasible grasp point; only the
  // first can.
  bool BadPutdown(int attempt) const;
  // Whether one leg starts out of reach, and which of the four (0..3).
  bool FarLeg() const;
  int FarLegIndex() const;
  // Whether the attachment of the leg at `position` on try `attempt` (from 0) fails; only
  // a first try can.
  bool AttachFails(int position, int attempt) const;
  int64_t AttachNs(int position, int attempt) const;
  int64_t ReactNs(std::string_view what, int n) const;
  int64_t ReachNs(std::string_view what, int n) const;

  const BehaviourConfig& config() const { return config_; }
  uint64_t seed() const { return seed_; }

 private:
  BehaviourConfig config_;
  uint64_t seed_;
};

}  // namespace hrc::sim
