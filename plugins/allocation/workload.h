// plugins/allocation/workload.h — the worker's ergonomic workload, paper 001 Eqs. 4-5.
//
//   Eq. 4   E = sum_i 1/2 k_i (theta_i - theta_i*)^2      over the upper-body joints
//   Eq. 5   W(T) = (1/T) int_0^T (E(t) - E_L) dt          as printed ("eq5")
//   excess  dX/dt = max(E - E_L, 0) - r * max(E_L - E, 0), X >= 0        ("excess")
//
// The gate of the greedy rule: the human is over the limit when W(t) > 0, i.e. when the
// running mean of E since the start exceeds E_L. The excess variant does not credit
// earlier rest against later strain one-for-one: only strain above the limit
// accumulates, and time below the limit recovers at rate r per unit of headroom.
// The planned policy keeps X(t) <= X_max as a constraint. docs/allocation.md says why.
//
// E(t) is piecewise constant in this library (one posture per task, rest energy when idle),
// so both integrals are exact sums. Pure values and functions; no I/O, no clock.
#pragma once

#include <map>
#include <string>

#include "plugins/allocation/cell.h"

namespace hrc::alloc {

// The REBA calibration: rest angles and the edge of each joint's worst REBA band;
// stiffnesses k_i = 2 (E_cal / n) / (edge_i - rest_i)^2, so that E = E_cal when every one
// of the n joints sits at its edge. Defaults as in config/agents/human.yaml.
struct WorkloadCalibration {
  std::map<std::string, double> rest_deg;  // joint -> rest angle
  std::map<std::string, double> edge_deg;  // joint -> edge of worst REBA band
  double energy_at_edges = 0.5;
};
WorkloadCalibration DefaultCalibration();
WorkloadModel Calibrate(const WorkloadCalibration& cal);

// Eq. 4. Joints absent from `angles` sit at rest; joints absent from the model are an
// error (kInvalidArgument naming the joint).
Result<double> Energy(const WorkloadModel& m, const JointAngles& angles);

enum class WorkloadVariant { kEq5, kExcess };
const char* WorkloadVariantName(WorkloadVariant v);  // "eq5" | "excess"

struct WorkloadParams {
  double limit = 0.4;          // E_L
  double recovery_rate = 0.5;  // r, excess variant
  double excess_cap = 2.0;     // X_max (energy * s), excess variant's constraint
  double rest_energy = 0.0;    // E while the worker is idle (neutral posture)
};

// The integrals of both variants since t = 0. Value type, copyable.
struct WorkloadState {
  double elapsed_s = 0;
  double eq5_integral = 0;        // int_0^t (E - E_L) dt
  double excess = 0;              // X(t)
  double peak_excess = 0;         // max X seen
  double eq5_peak = 0;            // max W(t) at segment ends (t > 0)
  double time_over_eq5_s = 0;     // measure of {t : W(t) > 0}
  double time_over_excess_s = 0;  // measure of {t : X(t) > X_max}
  double excess_violation = 0;    // int (X(t) - X_max)^+ dt: what the planned policy minimises
};

// The part of int (X - X_max)^+ still to come if the worker rests from now on.
double ExcessViolationTail(const WorkloadState& s, const WorkloadParams& p);

// W(t) of Eq. 5; 0 at t = 0.
double Eq5(const WorkloadState& s);
// True when the gate says "over the limit": W(t) > 0.
bool OverLimitEq5(const WorkloadState& s);
bool OverLimitExcess(const WorkloadState& s, const WorkloadParams& p);

// Advances both integrals by `dt` seconds at constant energy `energy`. Pure.
WorkloadState Advance(const WorkloadState& s, double energy, double dt, const WorkloadParams& p);

}  // namespace hrc::alloc
