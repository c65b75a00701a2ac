// plugins/allocation/exact.h — the exact reference of the benchmark (instances up to ~30
// tasks): depth-first branch-and-bound over schedules built in non-decreasing start
// order (every semi-active schedule arises so), with a critical-path / load bound and a
// dominance memo. Optionally under the planned policy's workload constraint X(t) <= X_max.
//
// Benchmark and tests only, never on the decision path: it stops on a node limit or a
// wall-clock limit, and then reports the best schedule and the best proven bound.
#pragma once

#include <cstdint>

#include "plugins/allocation/planner.h"

namespace hrc::alloc {

struct ExactOptions {
  int64_t node_limit = 50'000'000;
  double time_limit_s = 10.0;        // wall clock; 0 = none
  bool workload_constraint = false;  // require violation == 0 (see planner.h)
  double initial_upper_bound = 0;    // 0 = none; a known makespan to prune against
};

struct ExactResult {
  bool optimal = false;   // search completed
  bool feasible = false;  // a schedule was found
  double makespan = 0;    // best found
  double bound = 0;       // proven lower bound (== makespan when optimal)
  int64_t nodes = 0;
  Schedule schedule;
};

ExactResult SolveExact(const Problem& p, const ExactOptions& o);

}  // namespace hrc::alloc
