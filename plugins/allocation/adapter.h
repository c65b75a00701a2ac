// plugins/allocation/adapter.h — the daemon side of allocation.allocate: from the model's
// short args {agent, now, status, by, started, ended} (docs/allocation.md, "The short args
// form") and the cell, loaded once from the plugin's config section, to the full Request
// of decide.h; and from the Decision back to the asking agent's {decision, task}.
//
// BuildRequest is a pure function of (AllocSetup, args): the remaining task graph from the
// status group and the precedence, the running agents from `by`, their expected free
// time from `started` and the duration model (duration.h) updated with every completed
// task's observed duration (ended - started) in order of completion (ties: task-file
// order), the worker's workload integrals over the [started, ended-or-now] intervals of
// the human's tasks (rest energy elsewhere) from the first start on, each at its measured
// energy (the mean of the allocation.energy results of the worker's joint-angle samples
// that the model sums in its esum/esamples groups) or, with no sample yet, its posture
// profile's, and a seed that is
// the config seed mixed with `now` (two agents asking at one instant get one decision).
// For the planned policy the search runs once per decision instant, on the state the args
// say held at that instant before its starts, from the previous instant's plan
// (docs/allocation.md, "The incumbent plan"): the chain of plans at the assembly's origin,
// at every completion up to `now` and at `now`, each derived from the args alone, so the
// result stays a pure function of (AllocSetup, args). The request then carries the
// chain's plan at `now` as its incumbent and no search budget of its own: every agent
// asking at one instant follows one plan, and the plan carried is never lost between
// instants. The chain's plans are memoised in the setup (PlanMemo): a cache of that pure
// function, never an input.
//
// Thread-safety: all functions are reentrant; an AllocSetup is a value whose only shared
// part, the memo, is internally locked.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hrc/status.hpp"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/duration.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/sim.h"

namespace hrc::alloc {

// One instant's plan of the chain (ChainPlan) and what its search used:
// {at_s, iterations, placements, passes, plan_makespan_s, plan_violation}.
struct ChainStep {
  Plan plan;  // full: the tasks it starts at once first
  nlohmann::json search;
};
// The chain's plans by the fingerprint of the state they were made in (ChainPlan).
// A cache: clearing it changes no result, only the time.
struct PlanMemo {
  std::mutex mu;
  std::map<std::string, ChainStep> plans;
  int64_t computed = 0;  // chain plans computed (a miss), for tests and the benchmark
};

// What the plugin reads once from its config section.
struct AllocSetup {
  Instance instance;  // tasks in task-file order; durations with capability applied
  Policy policy = Policy::kGreedy;
  PlannerBudget budget;
  uint64_t seed = 1;
  bool learn_durations = true;     // update expected durations from completed tasks
  std::string human_id, robot_id;  // the cell's agents behind the model's human / robot
  WorkloadModel workload_model;    // Eq. 4 (allocation.energy): the cell's calibration
  bool carry_incumbent = true;     // planned: the request carries the incumbent plan
  std::shared_ptr<PlanMemo> memo = std::make_shared<PlanMemo>();  // shared by copies
};

// Config section (a JSON object; the daemon adds "cell_dir", the cell file's directory):
//   config_dir   the config tree, relative to cell_dir. Default: "." (cell_dir itself)
//   cell         cell name (config/cells/<cell>/tasks.yaml). Required
//   agents       agent ids (config/agents/<id>.yaml). Default: [human, panda]
//   policy       greedy | sequential | planned. Default: greedy
//   e_limit      workload limit E_L. Default: 0.4
//   recovery_rate, excess_cap, rest_energy   excess variant (workload.h). Defaults 0.5, 2, 0
//   seed         non-negative integer. Default: 1
//   budget       {iterations, kick_after, kick_size, placements} of the planned policy.
//                Defaults: PlannerBudget's (decide.h)
//   learn_durations  true | false. Default: true
//   carry_incumbent  true | false (planned: the incumbent plan in each request). Default: true
// Errors name the field (plugins.<id>.<field>) and, for the cell files, the file.
Result<AllocSetup> SetupFromConfig(const nlohmann::json& section);
// The same with the cell already turned into an instance (tests); `cell`, `config_dir`
// and `agents` are then ignored, and the workload model is DefaultCalibration()'s.
Result<AllocSetup> SetupFromInstance(Instance inst, const nlohmann::json& section);

// True when `args` is the full Request form (it has "version" or "tasks").
bool IsFullRequest(const nlohmann::json& args);

// The short args, checked against the setup's tasks. Per task, in task-file order.
struct ShortTask {
  std::string status;  // pending | human | robot | done
  std::string by;      // none | human | robot
  int64_t started_ms = 0, ended_ms = 0;
  // Groups energy (esum_Tk: the sum of the task's allocation.energy results in µJ, i.e.
  // energy × 1e6) and samples (esamples_Tk: how many). Both groups or neither; 0 when
  // absent (the profile energy is used).
  int64_t esum_uj = 0, esamples = 0;
};
struct ShortArgs {
  std::string agent;  // human | robot
  int64_t now_ms = 0;
  std::vector<ShortTask> tasks;  // parallel to AllocSetup::instance.tasks
};
Result<ShortArgs> ParseShortArgs(const AllocSetup& s, const nlohmann::json& args);

// One taken task's interval, in seconds of virtual time; running ones end at now.
struct TaskInterval {
  std::string task, agent;  // agent: the cell's id (e.g. "panda")
  double start_s = 0, end_s = 0;
  bool done = false;
  double energy = 0;    // the worker's energy on the task (Eq. 4): TaskEnergy
  int64_t samples = 0;  // joint-angle samples behind `energy`; 0: the profile's
};
// The energy of task i for the workload: the measured mean esum_uj / esamples / 1e6 when
// the task has at least one sample, else the Eq. 4 energy of its posture profile.
double TaskEnergy(const AllocSetup& s, const ShortArgs& a, std::size_t i);
// Every task that was taken (status not pending) and names its agent, in start order
// (ties: task-file order); energies from TaskEnergy.
std::vector<TaskInterval> Intervals(const AllocSetup& s, const ShortArgs& a);
// The assembly's time origin in ms: the earliest start of a taken task, else now.
int64_t OriginMs(const ShortArgs& a);

// Integrates the worker's energy from origin_s to until_s: each human interval at its
// energy, rest energy elsewhere. With `curve`, appends a point at every change of E and
// at the end (times relative to origin_s).
WorkloadState IntegrateWorkload(const std::vector<TaskInterval>& intervals,
                                const std::string& human_id, double origin_s, double until_s,
                                const WorkloadParams& p, std::vector<WorkloadPoint>* curve);

// The full request for the short args. Pure (the memo only saves time).
Result<Request> BuildRequest(const AllocSetup& s, const nlohmann::json& args);

// The short args as they stood at `tau_ms`, before any start at tau: a task done
// by tau stays done; one started before tau and not done by it runs, with no energy
// sample yet (its profile energy); every other task is pending.
ShortArgs Truncate(const ShortArgs& a, int64_t tau_ms);  // tau_ms <= now
// The planned policy's plan at `a.now_ms` (docs/allocation.md, "The incumbent plan"): the
// chain over the instants origin (the first start, once a task was taken), each distinct
// completion time up to now, and now, where each instant's plan is Decide() on
// Truncate(a, instant) — the configured budget — with the previous instant's plan as its
// incumbent. nullopt when the policy is not planned, carry_incumbent is off, or the
// args' history does not read at some instant (the request then searches itself).
std::optional<ChainStep> ChainPlan(const AllocSetup& s, const ShortArgs& a);
// `plan` restricted to the request's tasks that are not running, in its order and with
// its agents; nullopt when it does not cover all of them with capable agents.
std::optional<Plan> RestrictPlan(const Plan& plan, const Request& r);

// One observed duration folded into the duration model (docs/allocation.md, "Duration
// updates"), with Update's inputs for its (task, agent) so replay can re-run it alone.
struct DurationUpdate {
  std::string task, agent;  // agent: the cell's id
  int64_t ended_ms = 0;
  double observed_s = 0;                               // ended - started
  double expected_before_s = 0, expected_after_s = 0;  // Expected(task, agent) around it
  double factor_after = 1;                             // the agent's speed factor after it
  // Update's inputs: base duration, the agent's factor, the pair's (count, mean) before.
  double base_s = 0, factor_before = 1;
  int observed_n = 0;
  double observed_mean_s = 0;
  double factor_rate = 0.3, prior_weight = 1.0;
};
// The config's durations updated with every completed task's observed duration, in order
// of `ended` (ties: task-file order), as BuildRequest uses them; with `updates`, appends
// each update in that order. No updates when s.learn_durations is false. Pure.
Result<DurationModel> LearnDurations(const AllocSetup& s, const ShortArgs& a,
                                     std::vector<DurationUpdate>* updates);
// {task, agent, observed_s, expected_before_s, expected_after_s, factor_after,
//  inputs: {base_s, factor, observed_n, observed_mean_s, factor_rate, prior_weight}}
nlohmann::json DurationUpdateJson(const DurationUpdate& u);
// Re-runs Update on a recorded duration_update's inputs and observed_s; the recomputed
// JSON, or {"error": ...} when it does not read.
nlohmann::json RerunDurationUpdate(const nlohmann::json& recorded_update);

// The asking agent's view of a decision (docs/allocation.md, "Result"): `start` with its
// task when answer.starts has a start for it (model human -> the request's human agent,
// robot -> its first robot); `none` when no task of the request is ready or blocked
// (every remaining task runs); else `wait`. Reads only the request and the answer.
struct AgentDecision {
  std::string decision;  // start | wait | none
  std::string task;      // start only
};
AgentDecision MapDecision(const nlohmann::json& request, const nlohmann::json& answer,
                          const std::string& agent);

// The plugin's result for the short form:
//   {decision, task?, agent, policy, request: <Request JSON>, answer: <Decision JSON>,
//    duration_update?}
// duration_update (DurationUpdateJson) when the asking agent completed a task at `now`
// (status done, by == agent, ended == now) and learn_durations is on; absent otherwise.
Result<nlohmann::json> AllocateShort(const AllocSetup& s, const nlohmann::json& args);

// What allocation.allocate does: the full form gives the Decision JSON (DecideJson),
// the short form the result above (`setup` null: kFailedPrecondition, no config).
Result<nlohmann::json> Allocate(const AllocSetup* setup, const nlohmann::json& args);

// allocation.energy (docs/allocation.md, "The energy action"): Eq. 4 of one joint-angle
// sample. args: exactly the eight joints (trunk, neck, shoulder_left, shoulder_right,
// elbow_left, elbow_right, wrist_left, wrist_right), numbers of degrees in [-360, 360].
// Result: {energy_uj: round(E × 1e6), energy: E, joints: {<joint>: {rest_deg, k}}} — the
// rest angles and stiffnesses used, so replay re-runs it from the record alone. A missing,
// unknown or non-numeric field is kInvalidArgument naming it.
Result<nlohmann::json> EnergyOfPosture(const WorkloadModel& m, const nlohmann::json& args);
// Replay's pure re-run of a recorded ok allocation.energy result: EnergyOfPosture(args)
// under the recorded `joints`; {"error": ...} when they or the args do not read.
nlohmann::json RerunEnergy(const nlohmann::json& args, const nlohmann::json& recorded_result);

// Replay's pure re-run of a recorded ok result: for a short-form result, the recorded
// result with `answer` = DecideJson(recorded.request) and decision/task/policy mapped
// again for recorded.agent, and a recorded duration_update re-run (RerunDurationUpdate); for a
// full-form one, DecideJson(args). A request the library rejects gives {"error": "<status>"}. The
// caller diffs it with the recorded result.
nlohmann::json RerunAllocate(const nlohmann::json& args, const nlohmann::json& recorded_result);

}  // namespace hrc::alloc
