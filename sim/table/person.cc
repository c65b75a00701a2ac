// sim/table/person.cc — see person.h.
#include "sim/table/person.h"

#include <algorithm>
#include <cmath>

#include "sim/draw/draw.h"

namespace hrc::sim {
namespace {

constexpr int64_t kMs = 1'000'000;

int64_t SecondsNs(double s) { return std::max<int64_t>(std::llround(s * 1000.0), 1) * kMs; }

std::string Key(std::string_view what, int a, int b = 0) {
  std::string k(what);
  k += '#';
  k += std::to_string(a);
  k += '#';
  k += std::to_string(b);
  return k;
}

}  // namespace

Eigen::Vector3d MinJerk(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double u) {
  u = std::clamp(u, 0.0, 1.0);
  const double u3 = u * u * u;
  const double s = u3 * (10.0 - 15.0 * u + 6.0 * u * u);
  return a + (b - a) * s;
}

int64_t HandPath::MoveTo(int64_t start_ns, int64_t duration_ns, const Eigen::Vector3d& target) {
  Move m;
  m.start = std::max(start_ns, EndTime());
  m.end = m.start + std::max<int64_t>(duration_ns, kMs);
  m.from = Target();
  m.to = target;
  moves_.push_back(m);
  return m.end;
}

void HandPath::StopAt(int64_t t) {
  const Eigen::Vector3d here = At(t);
  while (!moves_.empty() && moves_.back().start > t) moves_.pop_back();
  if (!moves_.empty() && moves_.back().end > t) {
    moves_.back().end = t;
    moves_.back().to = here;
    if (moves_.back().end <= moves_.back().start) {
      moves_.pop_back();
      rest_ = here;
    }
  }
}

Eigen::Vector3d HandPath::At(int64_t t) const {
  Eigen::Vector3d p = rest_;
  for (const Move& m : moves_) {
    if (t < m.start) break;
    if (t >= m.end) {
      p = m.to;
      continue;
    }
    const double u = static_cast<double>(t - m.start) / static_cast<double>(m.end - m.start);
    return MinJerk(m.from, m.to, u);
  }
  return p;
}

bool HandPath::Moving(int64_t t) const {
  for (const Move& m : moves_) {
    if (t < m.start) return false;
    if (t < m.end) return true;
  }
  return false;
}

Eigen::Vector3d Shoulder(const PersonBody& body, Side side) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d left = up.cross(body.facing).normalized();
  const double s = side == Side::kLeft ? 1.0 : -1.0;
  return body.stand + up * body.shoulder_height + left * (s * body.shoulder_half_width);
}

ArmPose SolveArm(const PersonBody& body, Side side, const Eigen::Vector3d& wrist_target) {
  ArmPose pose;
  pose.shoulder = Shoulder(body, side);
  const double l1 = body.upper_arm;
  const double l2 = body.forearm;
  Eigen::Vector3d to = wrist_target - pose.shoulder;
  double d = to.norm();
  const double d_min = std::abs(l1 - l2) + 1e-6;
  const double d_max = l1 + l2 - 1e-6;
  Eigen::Vector3d u = d > 1e-9 ? Eigen::Vector3d(to / d) : Eigen::Vector3d(body.facing);
  if (d < d_min || d > d_max) {
    pose.reachable = false;
    d = std::clamp(d, d_min, d_max);
  }
  pose.wrist = pose.shoulder + u * d;
  // The elbow lies on the circle of points l1 from the shoulder and l2 from the wrist; take
  // the one nearest to "down and outwards".
  const double a = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
  const double h = std::sqrt(std::max(0.0, l1 * l1 - a * a));
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d left = up.cross(body.facing).normalized();
  const double s = side == Side::kLeft ? 1.0 : -1.0;
  Eigen::Vector3d pref = (-up + 0.4 * s * left).normalized();
  Eigen::Vector3d v = pref - pref.dot(u) * u;
  if (v.norm() < 1e-6) {  // the target straight below or above the shoulder
    v = (s * left) - (s * left).dot(u) * u;
  }
  v.normalize();
  pose.elbow = pose.shoulder + u * a + v * h;
  const Eigen::Vector3d fore = (pose.wrist - pose.elbow).normalized();
  pose.tip = pose.wrist + fore * body.hand_length;
  return pose;
}

std::vector<BodyCapsule> BodyCapsules(const PersonBody& body, const ArmPose& left,
                                      const ArmPose& right) {
  std::vector<BodyCapsule> out;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // The torso ends a little below the shoulders: its radius rounds the top.
  out.push_back({"torso", body.stand + up * body.hip_height,
                 body.stand + up * (body.shoulder_height - 0.05), body.torso_radius,
                 body.shirt_rgb});
  for (const auto* arm : {&left, &right}) {
    const std::string side = arm == &left ? "left_" : "right_";
    out.push_back({side + "upper_arm", arm->shoulder, arm->elbow, body.arm_radius, body.shirt_rgb});
    out.push_back(
        {side + "forearm", arm->elbow, arm->wrist, body.arm_radius * 0.85, body.skin_rgb});
    out.push_back({side + "hand", arm->wrist, arm->tip, body.hand_radius, body.glove_rgb});
  }
  return out;
}

std::array<int, 4> Behaviour::PositionOrder() const {
  // Fisher-Yates with keyed draws: every one of the 24 orders is possible.
  std::array<int, 4> order{0, 1, 2, 3};
  for (int i = 3; i > 0; --i) {
    const int j = std::min(i, static_cast<int>(Uniform01(seed_, Key("order", i)) * (i + 1)));
    std::swap(order[i], order[j]);
  }
  return order;
}

bool Behaviour::BadPutdown(int attempt) const {
  return attempt == 0 && Chance(seed_, Key("bad_putdown", attempt), config_.p_bad_putdown);
}

bool Behaviour::FarLeg() const { return Chance(seed_, Key("far_leg", 0), config_.p_far_leg); }

int Behaviour::FarLegIndex() const {
  return std::min(3, static_cast<int>(Uniform01(seed_, Key("far_leg_index", 0)) * 4));
}

bool Behaviour::AttachFails(int position, int attempt) const {
  return attempt == 0 &&
         Chance(seed_, Key("attach_fails", position, attempt), config_.p_fail_attach);
}

int64_t Behaviour::AttachNs(int position, int attempt) const {
  return SecondsNs(Uniform(seed_, Key("attach_s", position, attempt), config_.attach_min_s,
                           config_.attach_max_s));
}

int64_t Behaviour::ReactNs(std::string_view what, int n) const {
  return SecondsNs(Uniform(seed_, Key(std::string("react_") + std::string(what), n),
                           config_.react_min_s, config_.react_max_s));
}

int64_t Behaviour::ReachNs(std::string_view what, int n) const {
  return SecondsNs(Uniform(seed_, Key(std::string("reach_") + std::string(what), n),
                           config_.reach_min_s, config_.reach_max_s));
}

}  // namespace hrc::sim
