// daemon/core/replay.h — the fold, shared by the core loop and replay.
//
// Fold() is the pure step the daemon applies to every input (and to each
// run_start, which the model reads as its start input): it calls the model
// engine and builds the derived step record (docs/events.md). Replay() folds a
// recorded log again under the RECORDED model of each run start (or another
// model, for a what-if), recomputes every step record and compares it field by
// field in canonical encoding with the recorded one; the first divergence is
// reported with its seq, both values and the state before it.
//
// Replay also re-runs pure plugins through the ABI (docs/architecture.md, "Restart and
// replay"): with a Rerunner (daemon/core/rerun.h loads the recorded .so files), every
// action_result of a request whose action a re-runnable plugin served (hrc.replay/1,
// recorded in the run start) is answered again from the step record that issued it, and
// the outcome and result are diffed: each is a RerunCheck in the report, "same" or the
// first differing JSON path with both values. A difference does not stop the fold.
// An in-process PureRerun hook per action (tests) is compared the same way but stops the
// replay as a divergence at the action_result's seq, field "result.<first field>".
//
// Thread: pure functions; Replay reads through the callback it is given.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/core/events.h"
#include "daemon/model/model.h"
#include "hrc/status.hpp"
#include "store/store.h"

namespace hrc::core {

// The model input for a recorded input event at `seq`.
model::Input ToModelInput(const InputEvent& e, uint64_t seq);
// The start input folded for a run_start record at `seq`.
model::Input StartInput(uint64_t seq, int64_t vtime);

// Steps `*state` by `input` and returns the step record for it. `scratch` is
// reused between calls. Pure.
StepRecord Fold(const model::Model& m, model::State* state, const model::Input& input,
                model::StepResult* scratch);

// The published form of a state: {"seq", "hash", "state": StateToJson(...)}.
nlohmann::json StateJson(const model::Model& m, const model::State& s, uint64_t seq);

// A hook to re-run a pure plugin (allocation) on a recorded request: given the
// request's action and args (from the step record that issued it) and the recorded
// `result` of its ok action_result, it returns the result the plugin gives now, or
// nullopt to skip this one. Replay compares the two in canonical encoding and reports
// the first differing top-level field of `result` as a divergence at the
// action_result's seq (field "result.<name>").
using PureRerun = std::function<std::optional<nlohmann::json>(
    const std::string& action, const nlohmann::json& args, const nlohmann::json& recorded)>;

// The process's hooks by action name. A part that is linked into an executable only
// in some builds registers its hook from a static initialiser of its own file (hrcctl:
// daemon/ctl/ctl_alloc.cc registers "allocation.allocate"); the core never names it.
// Not thread-safe: register before main.
void RegisterPureRerun(const std::string& action, PureRerun hook);
std::map<std::string, PureRerun> RegisteredPureReruns();

// The first place where two JSON values differ, walking objects in key order and arrays
// by index. `path` is a JSON Pointer (RFC 6901: "/answer/starts/0/task", "" for the whole
// value); a key or element present on one side only has `*_present` false there.
struct JsonDifference {
  std::string path;
  nlohmann::json recorded, rerun;
  bool recorded_present = true, rerun_present = true;
};
// nullopt when equal (numbers compare by value and type: 1 and 1.0 differ, as their
// canonical encodings do).
std::optional<JsonDifference> FirstJsonDifference(const nlohmann::json& recorded,
                                                  const nlohmann::json& rerun);

// One recorded request of a re-runnable action, as replay re-sends it: the step record
// that issued it gives everything.
struct RerunRequest {
  std::string id;  // "seq.index", the recorded request id
  std::string action;
  nlohmann::json args = nlohmann::json::object();
  int64_t deadline = INT64_MAX;  // deadline_vtime_ns of the step (INT64_MAX: none)
  int64_t vtime = 0;             // the issuing step's virtual time: the plugin's now_vtime
};

// What the plugin answered: "ok" | "failure" | "timeout" and the result object.
struct RerunAnswer {
  std::string outcome;
  nlohmann::json result = nlohmann::json::object();
};

// Re-runs recorded requests through plugins. BeginRun is called at every run_start; an
// error there (a recorded file gone or changed) fails the replay. PluginFor says which
// plugin re-runs a request of `action` in the current run (nullopt: not re-run); Rerun
// answers one request, an error meaning "no answer" (it is reported as a difference).
class Rerunner {
 public:
  virtual ~Rerunner() = default;
  virtual Status BeginRun(const RunStart& run_start, uint64_t seq) = 0;
  virtual std::optional<std::string> PluginFor(const std::string& action) const = 0;
  virtual Result<RerunAnswer> Rerun(const std::string& plugin, const RerunRequest& request) = 0;
};

// The verdict on one re-run request.
struct RerunCheck {
  uint64_t seq = 0;     // the recorded action_result
  std::string request;  // its request id, "seq.index"
  std::string action;
  std::string plugin;
  bool same = true;
  // When not the same: the first differing JSON pointer into {outcome, result}
  // ("/outcome", "/result/answer/starts/0"; "" with `message` when there was no answer),
  // and both values there (JsonDifference's presence flags).
  JsonDifference difference;
  std::string message;  // one line for people when not the same
};

struct ReplayOptions {
  std::optional<uint64_t> until;  // stop after this seq and report the state
  // What-if: fold under this model instead. Its step records are compared without
  // `state_hash` (the canonical state encodes the model's hash, so every hash
  // differs); a divergence is then a difference in behaviour.
  std::string model_file;
  // action -> hook, called for every ok action_result of a request of that action.
  // Default: the registered hooks (RegisteredPureReruns()) when the options are made.
  std::map<std::string, PureRerun> pure_reruns = RegisteredPureReruns();
  // Re-runs the requests of re-runnable plugins (not owned; nullptr: none are re-run).
  Rerunner* rerunner = nullptr;
};

struct Divergence {
  uint64_t seq = 0;             // the recorded record that differs
  std::string field;            // first differing top-level field, e.g. "requests"
  nlohmann::json recorded;      // its recorded value (the whole record if no field)
  nlohmann::json recomputed;    // and what the fold gives
  nlohmann::json state_before;  // StateJson before the input
  std::string message;          // one line for people
};

struct ReplayReport {
  uint64_t records = 0;
  uint64_t inputs = 0;  // inputs and run starts folded
  uint64_t steps_checked = 0;
  uint64_t reruns_checked = 0;     // action_results re-run (PureRerun hooks and the Rerunner)
  std::vector<RerunCheck> reruns;  // the Rerunner's, in log order
  uint64_t rerun_differences = 0;  // of them, not the same
  uint64_t last_seq = 0;
  uint64_t runs = 0;
  std::optional<Divergence> divergence;  // the first one; replay stops there
  nlohmann::json state;                  // StateJson after the last folded record (or at --until)
  std::string state_hash;
};

// Reads records in order with `next` (false = end). kInvalidArgument /
// kDataLoss on records it cannot decode (naming the seq), a divergence is not an
// error: it is in the report.
using NextRecord = std::function<Result<bool>(store::Record*)>;
Result<ReplayReport> Replay(const NextRecord& next, const ReplayOptions& options);

// Replay of a data directory, opened read-only (works beside a live daemon).
Result<ReplayReport> ReplayDir(const std::string& dir, const ReplayOptions& options);

}  // namespace hrc::core
