// plugins/allocation/workload.cc — Eqs. 4-5 and the excess variant (workload.h).
#include "plugins/allocation/workload.h"

#include <algorithm>

namespace hrc::alloc {

WorkloadCalibration DefaultCalibration() {
  WorkloadCalibration c;
  c.rest_deg = {{"trunk", 0},          {"neck", 10},       {"shoulder_left", 0},
                {"shoulder_right", 0}, {"elbow_left", 80}, {"elbow_right", 80},
                {"wrist_left", 0},     {"wrist_right", 0}};
  c.edge_deg = {{"trunk", 60},          {"neck", 20},        {"shoulder_left", 90},
                {"shoulder_right", 90}, {"elbow_left", 100}, {"elbow_right", 100},
                {"wrist_left", 15},     {"wrist_right", 15}};
  c.energy_at_edges = 0.5;
  return c;
}

WorkloadModel Calibrate(const WorkloadCalibration& cal) {
  WorkloadModel m;
  const double share = cal.energy_at_edges / static_cast<double>(cal.rest_deg.size());
  for (const auto& [joint, rest] : cal.rest_deg) {
    auto e = cal.edge_deg.find(joint);
    double d = e == cal.edge_deg.end() ? 0 : e->second - rest;
    m.rest_deg[joint] = rest;
    m.stiffness[joint] = d == 0 ? 0 : 2.0 * share / (d * d);
  }
  return m;
}

Result<double> Energy(const WorkloadModel& m, const JointAngles& angles) {
  for (const auto& [joint, deg] : angles) {
    if (!m.rest_deg.count(joint))
      return InvalidArgument("workload: unknown joint '" + joint +
                             "' (model has trunk, neck, "
                             "shoulder_*, elbow_*, wrist_*)");
    (void)deg;
  }
  double e = 0;
  for (const auto& [joint, rest] : m.rest_deg) {
    auto a = angles.find(joint);
    double d = (a == angles.end() ? rest : a->second) - rest;
    e += 0.5 * m.stiffness.at(joint) * d * d;  // Eq. 4
  }
  return e;
}

const char* WorkloadVariantName(WorkloadVariant v) {
  return v == WorkloadVariant::kEq5 ? "eq5" : "excess";
}

double Eq5(const WorkloadState& s) { return s.elapsed_s > 0 ? s.eq5_integral / s.elapsed_s : 0; }

bool OverLimitEq5(const WorkloadState& s) { return Eq5(s) > 0; }

bool OverLimitExcess(const WorkloadState& s, const WorkloadParams& p) {
  return s.excess > p.excess_cap;
}

WorkloadState Advance(const WorkloadState& s, double energy, double dt, const WorkloadParams& p) {
  WorkloadState n = s;
  if (!(dt > 0)) return n;
  const double diff = energy - p.limit;
  // Eq. 5: the integrand is constant, W(t) = (I0 + diff (t - t0)) / t is monotone on the
  // segment, so its sign changes at most once: at t* = t0 - I0 / diff.
  const double t0 = s.elapsed_s, t1 = s.elapsed_s + dt;
  n.elapsed_s = t1;
  n.eq5_integral = s.eq5_integral + diff * dt;
  double over = 0;
  if (diff == 0) {
    over = s.eq5_integral > 0 ? dt : 0;
  } else {
    const double ts = t0 - s.eq5_integral / diff;  // zero of the integral
    over = diff > 0 ? t1 - std::max(ts, t0) : std::min(ts, t1) - t0;
    over = std::clamp(over, 0.0, dt);
  }
  n.time_over_eq5_s = s.time_over_eq5_s + over;
  n.eq5_peak = std::max(s.eq5_peak, Eq5(n));
  // Excess variant: linear in t on the segment, clamped at 0.
  const double rate = diff > 0 ? diff : p.recovery_rate * diff;  // diff <= 0: recovery
  double x1 = std::max(0.0, s.excess + rate * dt);
  double above = 0;
  if (rate > 0) {
    if (x1 > p.excess_cap) above = s.excess >= p.excess_cap ? dt : (x1 - p.excess_cap) / rate;
  } else if (s.excess > p.excess_cap && rate < 0) {
    above = std::min(dt, (s.excess - p.excess_cap) / -rate);
  } else if (s.excess > p.excess_cap) {
    above = dt;
  }
  {
    const double g0 = s.excess - p.excess_cap, g1 = g0 + rate * dt;
    double v = 0;
    if (g0 >= 0 && g1 >= 0)
      v = 0.5 * (g0 + g1) * dt;
    else if (g0 > 0)
      v = g0 * g0 / (2 * -rate);
    else if (g1 > 0)
      v = g1 * g1 / (2 * rate);
    n.excess_violation = s.excess_violation + v;
  }
  n.excess = x1;
  n.peak_excess = std::max(s.peak_excess, x1);
  n.time_over_excess_s = s.time_over_excess_s + above;
  return n;
}

double ExcessViolationTail(const WorkloadState& s, const WorkloadParams& p) {
  const double rate = p.recovery_rate * (p.rest_energy - p.limit);
  const double g0 = s.excess - p.excess_cap;
  if (g0 <= 0) return 0;
  return rate < 0 ? g0 * g0 / (2 * -rate) : 1e6 * g0;
}

}  // namespace hrc::alloc
