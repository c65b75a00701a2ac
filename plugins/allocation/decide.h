// plugins/allocation/decide.h — the allocation decision as a pure function of a
// self-contained request (docs/allocation.md, "Request JSON" / "Decision JSON").
//
// The core puts into each request everything a decision needs: the remaining task graph
// with each task's status, per-agent expected durations and capability, the posture
// energy, each agent's availability and expected free time, the workload integrals so far,
// the policy, its iteration budget and seed, and the planned policy's previous plan.
// Decide() reads nothing else — no clock, no file, no global — so `replay --verify` re-runs
// it on a recorded request and diffs the canonical JSON of the answer.
//
// Thread-safety: all functions are reentrant; no shared state.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hrc/status.hpp"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/workload.h"

namespace hrc::alloc {

enum class Policy { kGreedy, kSequential, kPlanned };
const char* PolicyName(Policy p);  // "greedy" | "sequential" | "planned"
std::optional<Policy> ParsePolicy(const std::string& s);

enum class TaskStatus { kReady, kBlocked, kRunning };

struct RequestAgent {
  std::string id;
  AgentKind kind = AgentKind::kHuman;
  bool available = true;     // false from its assignment until its completion input
  std::string running_task;  // when busy
  double free_at_s = 0;      // expected completion of the running task (virtual s)
};

struct RequestTask {
  std::string id;
  std::vector<std::string> after;  // unfinished predecessors only
  TaskStatus status = TaskStatus::kBlocked;
  std::string agent;                            // running: who runs it
  std::vector<std::optional<double>> duration;  // per request agent; nullopt = not capable
  double energy = 0;                            // Eq. 4 energy of the worker doing it
};

// The planned policy's plan: remaining not-running tasks in dispatch order, each with
// its agent. Returned in every planned decision; the core passes it back in the next
// request as the incumbent, so a re-plan is never worse than keeping the plan.
struct Plan {
  std::vector<std::string> order;
  std::vector<std::string> agent;  // parallel to order
};

// Budget of the planned policy's local search: counts, never wall time
// (docs/allocation.md, "Planned: the budget"). The search stops at whichever comes first.
struct PlannerBudget {
  int iterations = 1'000'000;  // local-search moves per pass
  int kick_after = 200;        // iterations without improvement before a perturbation
  int kick_size = 3;           // assignments changed by one perturbation
  // Task placements of the dispatcher for the whole decision, both passes together (a
  // move costs the placements of the suffix it re-dispatches, about n/2); 0 = no limit.
  // When the first pass is still above the workload limit at half of it, the second pass
  // gets the rest. The default is sized to most of the 50 ms a decision may take
  // (docs/performance.md, "Allocation: the budget").
  int64_t placements = 1'200'000;
};

// What a search used (reported in the planned decision's reason).
struct SearchStats {
  int iterations = 0;      // moves tried, both passes
  int64_t placements = 0;  // dispatcher task placements, both passes
  int passes = 0;
};

struct Request {
  int version = 1;
  Policy policy = Policy::kGreedy;
  double now_s = 0;
  uint64_t seed = 0;
  std::vector<RequestAgent> agents;
  std::vector<RequestTask> tasks;  // every unfinished task, running ones included
  WorkloadParams workload;
  WorkloadState workload_state;  // integrals from the start to now_s
  PlannerBudget budget;
  std::optional<Plan> incumbent;
};

struct Start {
  std::string task, agent;
};

struct Decision {
  std::vector<Start> starts;        // empty = wait
  nlohmann::json reason;            // docs/allocation.md, "Reason record"
  std::optional<Plan> plan;         // planned policy only
  double predicted_makespan_s = 0;  // planned: of the plan; others: 0
};

Result<Request> RequestFromJson(const nlohmann::json& j);
nlohmann::json ToJson(const Request& r);
nlohmann::json ToJson(const Decision& d);
Result<Decision> DecisionFromJson(const nlohmann::json& j);

// Validates the request (ids unique, references resolve, a running task names a busy
// agent, durations positive for capable agents) and decides. Errors are values.
Result<Decision> Decide(const Request& r);

// JSON in, JSON out: what the plugin action `allocation.allocate` does.
Result<nlohmann::json> DecideJson(const nlohmann::json& request);

}  // namespace hrc::alloc
