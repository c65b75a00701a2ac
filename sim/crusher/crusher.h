// sim/crusher/crusher.h — the crusher world's logic, without the plugin ABI: the seeded
// durations of the robot's elementary motions and of the worker's tasks, the schedule of
// answers and signals in virtual time, and its reconstruction after a restart.
// sim/crusher/crusher_world.cc wraps it as the hrc.world/1 plugin `sim.crusher`;
// semantics and config: sim/crusher/README.md.
//
// Pure: time is an argument, randomness is a hash of (seed, task, step), nothing reads a
// clock or a file after construction. Not thread-safe: the plugin holds a mutex.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "hrc/status.hpp"
#include "cell/cell.h"

namespace hrc::crusher {

// The plugin's config section (cell file, plugins: sim.crusher:).
struct SimConfig {
  std::string config_dir;         // the config root (agents/, objects/, cells/). Relative paths are
                                  // relative to the cell file's directory. Default: ".."
  std::string cell = "crusher";   // cells/<cell>/tasks.yaml, objects/<cell>.yaml. Default: crusher
  uint64_t seed = 1;              // Default: 1
  double spread = 0.15;           // factor uniform in [1 - spread, 1 + spread], 0 <= spread
                                  // <= 0.9. Default: 0.15
  std::string output = "stdout";  // where the event lines go: stdout | stderr | none.
                                  // Default: stdout (hrcd's log, beside the speech lines)
  int64_t posture_period_ns = 1'000'000'000;  // key posture_period (seconds, whole ms):
                                              // a human.posture sample every period while the
                                              // worker is on a task; 0 disables. Default: 1 s
  double posture_noise_deg = 3;               // each joint angle uniform in profile ± this, 0..45.
                                              // Default: 3
};

// Reads {config_dir, cell, seed, spread, output, posture_period, posture_noise_deg, cell_dir};
// `cell_dir` is what the daemon adds. kInvalidArgument naming the field on a wrong type or range.
Result<SimConfig> ParseSimConfig(const nlohmann::json& section);

// The seeded duration factor of (task, step): uniform in [1 - spread, 1 + spread], a pure
// function of its arguments (SplitMix64 over seed ^ FNV-1a("task#step")).
double Factor(uint64_t seed, std::string_view task, std::string_view step, double spread);

// The upper-body joints of a human.posture sample (paper 001 Eq. 4; docs/allocation.md).
inline constexpr const char* kJoints[] = {"trunk",          "neck",       "shoulder_left",
                                          "shoulder_right", "elbow_left", "elbow_right",
                                          "wrist_left",     "wrist_right"};

// One joint angle of sample `sample` of `task`, whole degrees: profile_deg + noise_deg ×
// (2u − 1), u ∈ [0, 1) from SplitMix64 over seed ^ FNV-1a("task#posture#sample#joint"),
// rounded; clamped to [-180, 180], wrists (a magnitude) to [0, 180]. Pure.
int PostureAngle(uint64_t seed, std::string_view task, int64_t sample, std::string_view joint,
                 double profile_deg, double noise_deg);

// The observation the world proposes when the worker begins a task, so that a restart
// finds the pending task_done in the world's own recorded events. The model declares no
// such input: its step record is `ignored`.
inline constexpr const char* kInstructedName = "crusher.instructed";
inline constexpr const char* kStartSignal = "start_signal";
inline constexpr const char* kTaskDone = "task_done";
// The worker's joint angles while on a task: {task, sample, trunk, neck, shoulder_*,
// elbow_*, wrist_*} (ints, degrees), the first at the instruction, then every
// posture_period while the task runs (none at or after its task_done).
inline constexpr const char* kPostureName = "human.posture";

// One thing the world does, at the virtual time given to TakeDue (or at once).
struct Act {
  enum class Kind { kComplete, kFail, kPropose, kLog };
  Kind kind = Kind::kLog;
  uint64_t seq = 0;  // kComplete / kFail: the request id
  uint32_t index = 0;
  std::string event_type;  // kPropose: human_signal | observation | operator_command
  nlohmann::json payload;  // kComplete: result; kFail: {error}; kPropose: {name, args}
  std::string note;        // logged when done (kLog: the message)
  bool error = false;      // log the note as an error
};

class Sim {
 public:
  // Schedules the start_signal at virtual time 0.
  Sim(cell::Description cell, SimConfig config);
  Sim(const Sim&) = default;
  Sim& operator=(const Sim&) = default;
  Sim(Sim&&) = default;
  Sim& operator=(Sim&&) = default;

  // Expected duration × factor, rounded to whole milliseconds, in ns.
  // Robot: the task's robot duration divided over its elementary steps, step `step`.
  Result<int64_t> RobotStepNs(const std::string& task, size_t step) const;
  Result<int64_t> HumanNs(const std::string& task) const;
  // The args of sample `sample` of `task`'s human.posture: {task, sample, <joint>: int...}
  // around the task's ergonomic profile (a joint the profile lacks: its rest angle).
  Result<nlohmann::json> PostureArgs(const std::string& task, int64_t sample) const;
  // The index of the elementary step of `task` with this kind, object and target.
  Result<size_t> FindStep(const std::string& task, const std::string& kind,
                          const std::string& object, const std::string& target) const;

  // A derived record ({"kind":"step",...} or {"kind":"idle",...}). Learns the issue time of
  // each request; when a taken transition of the step enters instructing_Tk, schedules
  // task_done at vtime + HumanNs(Tk) and Tk's human.posture samples (vtime + k × period
  // while before it), and returns the crusher.instructed proposal (to make
  // now, at the record's vtime). A task the worker is doing that this world has not seen
  // begin (a restart lost its crusher.instructed) is taken from the next
  // allocation.allocate request's args (status_Tk == human, started_Tk ms), or, if the cell
  // goes idle first, begun at the idle time. Drops the scheduled press and samples of a task
  // the active states no longer instruct (DropEnded). Also returns log lines (finished, idle
  // before the end, a dropped press).
  std::vector<Act> Deliver(const nlohmann::json& record);

  // A motion.* request "seq.index" with args {task, object, target}. Schedules its ok answer
  // at (issue time, else `now`) + RobotStepNs. A request the cell cannot answer (unknown
  // task or step, a task the robot cannot do) is failed 1 s later (so a model that retries
  // at once still lets virtual time move) and logged as an error.
  void Start(uint64_t seq, uint32_t index, std::string_view action, const nlohmann::json& args,
             int64_t now);
  // Drops the scheduled answer of a cancelled request.
  void Cancel(uint64_t seq, uint32_t index);

  std::optional<int64_t> NextTime() const;
  // Removes and returns what is scheduled at or before `t`, in schedule order.
  std::vector<Act> TakeDue(int64_t t);

  // After a restart: the last recorded vtime and the world's own recorded events
  // (core: {type, vtime, name, args[, request, outcome, action]}). Reschedules the
  // start_signal if it is not recorded, and every task_done whose crusher.instructed is
  // recorded but whose task_done is not, with that task's human.posture samples that are
  // not recorded (at their original times; one due before last_vtime comes at once). In-flight
  // motion requests come back through Deliver + Start (the core re-issues them with their original
  // issue time).
  void Resume(int64_t last_vtime, const nlohmann::json& own_events);

  const cell::Description& cell() const { return cell_; }
  const SimConfig& config() const { return config_; }

 private:
  // Ordered by (vtime, rank, key): the order does not depend on insertion order, so a
  // resumed world completes same-time items in the same order as an uninterrupted one.
  using Key = std::tuple<int64_t, int, std::string>;
  void ScheduleStart(int64_t t);
  void ScheduleHuman(const std::string& task, int64_t entered);
  // The human.posture samples of `task` begun at `entered`, due at `due`: sample k at
  // entered + k × period while < due, except those in `recorded`.
  void SchedulePostures(const std::string& task, int64_t entered, int64_t due,
                        const std::set<int64_t>& recorded);
  // A step record's active states: the scheduled task_done and human.posture samples of
  // every task the model no longer has the worker on (instructing_Tk not active: a manual
  // task_done from the socket ended it, or an abort) are dropped, so a stale press of Tk
  // never ends the worker's next task (issue 9, defect 15). A log line says so.
  void DropEnded(const std::vector<std::string>& active, int64_t t, std::vector<Act>* out);
  // The worker began `task` at t: schedule its task_done, propose crusher.instructed.
  // Once per task and run.
  void Begin(const std::string& task, int64_t t, std::vector<Act>* out);
  // An allocation.allocate request's args {status, started, ...}: a task whose status is
  // human and that this world has not seen begin (a restart lost its crusher.instructed)
  // began at started_Tk ms.
  // `t` is the record's vtime (used when it is in the started ms).
  void FromAllocationArgs(const nlohmann::json& args, int64_t t, std::vector<Act>* out);

  cell::Description cell_;
  SimConfig config_;
  std::map<Key, Act> schedule_;
  std::map<std::string, int64_t> issued_;  // request id -> vtime of the step that issued it
  std::set<std::string> instructed_;       // tasks the worker began in this run
  bool awaiting_start_ = false;            // start_signal scheduled or not yet folded
  std::vector<std::string> last_active_;
  bool finished_ = false;
};

// "12.345" (virtual seconds, ms precision).
std::string Seconds(int64_t vtime_ns);

}  // namespace hrc::crusher
