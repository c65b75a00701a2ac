// plugins/allocation/sim.h — a discrete-event simulation of a whole assembly under a
// policy: agents, durations drawn (seeded) around the expected ones, the worker's posture
// energy per task feeding the workload, a decision at the start, at every completion and
// at every overrun of an expected finish (a deviation), duration estimates updated from
// each completion. Produces the Gantt data, the workload curve and every request/decision
// pair (for replay checks and decision timing).
//
// Used by tests and the benchmark; the daemon's own run is driven by its log instead.
// Pure given its arguments (the seed is one of them).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hrc/status.hpp"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/instance.h"

namespace hrc::alloc {

struct SimOptions {
  Policy policy = Policy::kGreedy;
  uint64_t seed = 1;
  double noise = 0.0;            // actual = expected * (1 + noise * (u1 + u2 - 1)), u ~ U[0,1)
  bool learn_durations = false;  // update estimates from completions (duration.h)
  bool record = false;           // keep every request and decision
  PlannerBudget budget;
};

struct GanttBar {
  std::string task, agent;
  double start_s = 0, end_s = 0;
};

struct WorkloadPoint {
  double t_s = 0;
  double energy = 0;  // E(t) from t on
  double eq5 = 0;     // W(t)
  double excess = 0;  // X(t)
};

struct SimResult {
  std::vector<GanttBar> bars;           // in start order
  std::vector<WorkloadPoint> workload;  // at every change of E and at the end
  std::vector<std::string> agents;
  double makespan_s = 0;
  double limit = 0;
  WorkloadState final_workload;
  double excess_violation = 0;  // int (X - X_max)^+ including the rest after the end
  std::vector<double> idle_s;   // per agent, within [0, makespan]
  double both_busy_share = 0;   // share of [0, makespan] with every agent busy
  int decisions = 0;
  std::vector<nlohmann::json> requests, decisions_json;  // when record
};

Result<SimResult> Simulate(const Instance& inst, const SimOptions& o);

}  // namespace hrc::alloc
