// plugins/allocation/planner.h — the planned policy's machinery and the fast dispatcher
// shared with the exact reference.
//
// A schedule is encoded as (order, assignment): a topological order of the remaining
// tasks and an agent per task. The dispatcher (serial schedule generation) walks the order
// and starts each task on its agent at max(agent free, predecessors finished); every
// semi-active schedule has such an encoding, so the search space contains a
// makespan-optimal schedule. The worker's excess workload X(t) is evaluated along the
// human's timeline (idle gaps at rest energy); the objective is lexicographic
// (workload violation above X_max, makespan).
//
// Start: earliest-finish list scheduling by longest remaining path (a task may wait for
// the busy agent when that agent would still finish it first). Then local search —
// flip one assignment, swap two tasks' agents, shift a task within its precedence window,
// perturb after a stall — bounded by an iteration count and seeded. Pure and
// deterministic for a given problem, budget and seed.
#pragma once

#include <cstdint>
#include <vector>

#include "plugins/allocation/decide.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/workload.h"

namespace hrc::alloc {

// The dispatcher's problem: the remaining not-running tasks, with running work folded
// into agent free times and task ready times.
struct Problem {
  int n = 0, m = 0;
  int human = -1;                              // agent index of the worker, or -1
  std::vector<std::vector<double>> dur;        // [task][agent], < 0 = incapable
  std::vector<std::vector<int>> preds, succs;  // within the problem
  std::vector<double> ready;                   // earliest start from running predecessors
  std::vector<double> agent_free;              // per agent
  std::vector<double> energy;                  // per task
  double now = 0;
  WorkloadParams wp;
  WorkloadState ws;                    // at `now`
  double human_busy_energy_until = 0;  // human's running task keeps its energy until free
  double human_running_energy = 0;
};

struct Schedule {
  std::vector<int> agent;
  std::vector<double> start, finish;
  double makespan = 0;
  double violation = 0;                  // max over t of (X(t) - X_max)^+, 0 = within the limit
  bool Better(const Schedule& o) const;  // lexicographic (violation, makespan), eps 1e-9
};

Problem ProblemFromInstance(const Instance& inst);

// Serial schedule generation. REQUIRES: order is a topological order of all n tasks,
// assign[i] is capable for i.
Schedule Dispatch(const Problem& p, const std::vector<int>& order, const std::vector<int>& assign);

struct Encoding {
  std::vector<int> order, assign;
};

// Earliest-finish list scheduling by longest remaining path.
Encoding ListSchedule(const Problem& p);

// Local search from `start`; returns the best encoding, never worse than `start`.
// b.iterations moves per pass; a second pass of b.iterations, from `start` again, only
// when the first pass ends above the workload limit (docs/allocation.md, "Planned").
// b.placements (when > 0) caps the dispatcher's task placements of both passes together;
// the first pass stops at half of it when its best is still above the limit. With
// `stats`, what was used.
Encoding Improve(const Problem& p, const Encoding& start, const PlannerBudget& b, uint64_t seed,
                 SearchStats* stats = nullptr);

// The greedy rule as a dispatcher over the same problem (used for the "planned is never
// worse than greedy" candidate and the benchmark): deterministic, durations as expected.
Encoding GreedyEncoding(const Problem& p);

}  // namespace hrc::alloc
