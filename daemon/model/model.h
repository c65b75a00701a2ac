// daemon/model/model.h — the task-model engine: load a declarative YAML task model
// (paper 000's Mealy FSM, paper 001's hierarchical FSM) into an immutable, precompiled
// Model, and step it purely: (model, state, input) -> (state, outputs).
//
// Why: the core's Apply() folds every input event through Step(); replay folds the same
// inputs again and must get the same bits, so Step reads no clock, no random source,
// no file and no global, and iterates nothing unordered into its outputs. The format
// and the semantics (an SCXML subset, every deviation listed) are in docs/task-models.md.
//
// Threads: a Model is immutable after loading and may be shared by any number of
// threads. State, Input and StepResult are plain values; a function taking them reads
// only its arguments. Nothing here throws (yaml-cpp and nlohmann exceptions are caught
// inside the loader and turned into Status).
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::model {

class Model;  // defined in daemon/model/compiled.h (private); use the functions below.

// ---------------------------------------------------------------------------------------
// Loading

// Loads and validates a model file. Relative paths inside it (tasks_file:) are resolved
// against the model file's directory. On error the Status is kInvalidArgument (or
// kNotFound for an unreadable file) and its message is one or more lines
//   "<file>:<line>:<column>: <what is wrong>; <what to change>"
// (line and column 1-based, as yaml-cpp's Mark + 1). All errors found are reported,
// at most 20, in file order.
Result<std::shared_ptr<const Model>> LoadModelFile(const std::string& path);

// Same from text; `source_name` is used as <file> in messages and `base_dir` resolves
// tasks_file: (empty = the current directory). Never crashes on arbitrary bytes.
// `tasks_text`, when given, is used as the tasks_file's content instead of reading the
// file (replay of a run start, which records both texts: the path may not exist there).
Result<std::shared_ptr<const Model>> LoadModelText(
    std::string_view text, std::string_view source_name, const std::string& base_dir = "",
    const std::optional<std::string>& tasks_text = std::nullopt);

// The tasks_file text the model was built from ("" when it has no tasks_file:). The core
// records it in each run start beside the model text.
const std::string& TasksText(const Model& model);
// Hex SHA-256 of the model text and its tasks_file text: what `model differs` compares.
const std::string& SourceHash(const Model& model);

// Counts reported by `hrcctl model` and docs/task-models.md.
struct ModelSummary {
  std::string name;         // `model:` key
  std::string source_hash;  // SHA-256 hex of the model text (+ tasks_file text, if any)
  int control_states = 0;   // atomic + final states (the paper's flat-machine basis)
  int all_states = 0;       // every state including compound, parallel and regions
  int edges = 0;            // transitions + every invoke's on_failure/on_timeout branch
  int transitions = 0;      // transitions written as `on:`/`after:` (incl. template copies)
  int descriptors = 0;
  int inputs = 0;                    // declared external inputs (human signals, observations, ...)
  std::vector<std::string> actions;  // action kinds the model invokes, sorted
};
ModelSummary Summarize(const Model& model);

// ---------------------------------------------------------------------------------------
// Inputs and outputs of one step

// A (log seq, index) pair. Requests, messages and timers produced while folding input
// `seq` are numbered seq.0, seq.1, ... in the order they are produced. As text: "12.3".
struct RequestId {
  uint64_t seq = 0;
  uint32_t index = 0;
  friend bool operator==(const RequestId&, const RequestId&) = default;
  friend auto operator<=>(const RequestId&, const RequestId&) = default;
};
std::string ToString(RequestId id);                              // "12.3"
std::optional<RequestId> ParseRequestId(std::string_view text);  // inverse; nullopt if bad

enum class InputKind : uint8_t {
  kStart,         // run start: enters the initial configuration (see InitialState)
  kActionResult,  // an invoked action finished: request_id + outcome (+ fields if ok)
  kHumanSignal,   // e.g. "task_done" (the worker's button), name + fields
  kTimer,         // a timer the model armed fired: request_id = the timer's id
  kOperator,      // an operator command, name + fields
  kObservation,   // a world observation, name + fields
};
std::string_view InputKindName(InputKind k);  // "start", "action_result", ...

enum class Outcome : uint8_t { kOk, kFailure, kTimeout };
std::string_view OutcomeName(Outcome o);  // "ok", "failure", "timeout"

// One input event as the core folds it. `seq` and `vtime_ns` come from the log record.
struct Input {
  InputKind kind = InputKind::kStart;
  std::string name;                // human signal / operator / observation name; ignored for
                                   // results and timers (they are matched by request_id)
  RequestId request_id;            // kActionResult: the request it answers; kTimer: timer id
  Outcome outcome = Outcome::kOk;  // kActionResult only
  nlohmann::json fields;           // result fields (ok results) or signal args; object or null
  uint64_t seq = 0;                // log sequence number of this input
  int64_t vtime_ns = 0;            // virtual time of this input
};

// An action the robot side must run: dispatched by the core once durable.
struct ActionRequest {
  RequestId id;
  std::string action;             // "perception.track_hands", "motion.hold_tabletop", ...
  std::string args_json;          // canonical JSON text (nlohmann dump(), keys sorted)
  int64_t deadline_vtime_ns = 0;  // input vtime + the invoke's deadline
};

// A verbal message (speech.say). It also carries an id so the core can dispatch it as a
// speech.say action; the model never waits for its result (results for message ids are
// ignored as unknown requests — the core need not fold them).
struct Message {
  RequestId id;
  std::string text;  // the template filled from descriptors and the input's result fields
};

enum class TimerKind : uint8_t { kAfter, kDeadline };
// A timer for the core to arm: when virtual time reaches fire_at_vtime_ns, the core folds
// an Input{kind=kTimer, request_id=id}. Deadline timers have the id of their request.
struct TimerArm {
  RequestId id;
  TimerKind kind = TimerKind::kAfter;
  int64_t fire_at_vtime_ns = 0;
};

// One transition taken (microstep), in the order taken. Indices are into the model;
// name them with StateName / TransitionLabel.
struct Taken {
  int32_t edge = -1;   // transition index (an invoke's failure/timeout branch has its own)
  int32_t from = -1;   // source state index
  int32_t to = -1;     // target state index (== from for a targetless transition)
  int32_t event = -1;  // event index (EventName); internal events (done.state.X, raised)
};

struct StepResult {
  bool ignored = false;  // the state does not take the input; state unchanged
  std::string reason;    // why ignored, e.g. "request 12.0 is not pending (late,
                         // duplicated or unknown result)"; empty when not ignored
  std::vector<Taken> taken;
  std::vector<ActionRequest> requests;
  std::vector<Message> messages;
  std::vector<TimerArm> timers_armed;
  std::vector<RequestId> timers_cancelled;    // armed earlier, no longer wanted
  std::vector<RequestId> requests_cancelled;  // pending requests whose owner state exited
  bool finished = false;                      // a top-level final state is active after this step
  void Clear();                               // empties every vector, keeps their capacity
};

// ---------------------------------------------------------------------------------------
// State

// A pending request: what the model waits for. `invoke` indexes the model's invokes.
struct Pending {
  RequestId id;
  int32_t invoke = -1;
  int32_t owner = -1;  // state whose exit cancels the request
  int64_t deadline_vtime_ns = 0;
  friend bool operator==(const Pending&, const Pending&) = default;
};
struct ArmedTimer {
  RequestId id;
  int32_t transition = -1;  // the `after` transition it fires
  int32_t owner = -1;
  int64_t fire_at_vtime_ns = 0;
  friend bool operator==(const ArmedTimer&, const ArmedTimer&) = default;
};

// The whole state of one run of a model: a plain value, copyable and movable.
// REQUIRES for every function: the State came from InitialState/Step/DecodeState of the
// same Model (DecodeState checks the model hash).
struct State {
  bool started = false;
  bool finished = false;
  std::vector<uint64_t> active;    // bitset over state indices (the configuration)
  std::vector<int32_t> values;     // one per descriptor (bool 0/1, enum index, int, set mask)
  std::vector<Pending> pending;    // sorted by id
  std::vector<ArmedTimer> timers;  // sorted by id
  friend bool operator==(const State&, const State&) = default;
};

// The state before the run starts: descriptors at their initial values, no active state.
// The machine is entered by folding an Input{kind=kStart} (the core folds one for the
// run.start record): that step enters the initial configuration and returns its entry
// outputs (e.g. the first perception.track_hands request of the table model). Any other
// input before start is ignored with reason "not started"; a second start is ignored.
State InitialState(const Model& model);

// The pure step. Never fails: an input the state does not take gives ignored=true and
// the unchanged state. Results are matched by request_id against State::pending; a late,
// duplicated or unknown result (or a timer no longer armed) is ignored with a reason.
struct StepOutput {
  State state;
  StepResult result;
};
StepOutput Step(const Model& model, const State& state, const Input& input);

// The same, in place, reusing `out`'s buffers (the hot path of the core and the
// benchmark). On ignored, *state is unchanged. REQUIRES: state, out not null.
void StepInPlace(const Model& model, State* state, const Input& input, StepResult* out);

// ---------------------------------------------------------------------------------------
// Canonical encoding and hash (docs/task-models.md, "Canonical state encoding")

// Little-endian binary: magic "HRCMS1", the model's 32-byte source hash, flags, the
// active state indices, descriptor values, pending requests and timers (all sorted).
std::string EncodeState(const Model& model, const State& state);
// Refuses (kInvalidArgument / kDataLoss) bytes of another model or a damaged encoding.
Result<State> DecodeState(const Model& model, std::string_view bytes);
// SHA-256 of EncodeState, lowercase hex (64 characters).
std::string StateHash(const Model& model, const State& state);

// ---------------------------------------------------------------------------------------
// Names, JSON, DOT

std::string_view StateName(const Model& model, int32_t state);  // full id, e.g. "robot.exec_T5"
std::string_view EventName(const Model& model, int32_t event);
// "holding --perception.count_legs [result.far_leg]--> estimating_legs"
std::string TransitionLabel(const Model& model, int32_t edge);
// Names of the active atomic/final states, in document order.
std::vector<std::string> ActiveStates(const Model& model, const State& state);

// {name, summary, domains, descriptors, inputs, actions, states: tree, transitions}.
nlohmann::json ModelToJson(const Model& model);
// {started, finished, active: [...], descriptors: {name: value}, pending: [{id, action,
//  owner, deadline_vtime_ns}], timers: [...], hash}.
nlohmann::json StateToJson(const Model& model, const State& state);
// {ignored, reason?, taken: [{edge, from, to, event}], requests: [{id, action, args,
//  deadline_vtime_ns}], messages: [{id, text}], timers_armed, timers_cancelled,
//  requests_cancelled, finished}: the body of the derived `step` record.
nlohmann::json StepResultToJson(const Model& model, const StepResult& result);

// Graphviz DOT coloured like paper 000 Fig. 7: inputs blue, recognition actions green,
// manipulation actions red; compound and parallel states as nested clusters; the active
// states of `current` filled when given.
std::string ToDot(const Model& model, const State* current = nullptr);

// ---------------------------------------------------------------------------------------
// Explicit exploration (tests, `hrcctl model --explore`)

// Breadth-first search over abstract states (the State with request/timer ids
// renumbered) from the started state, feeding every input the state could take: each
// pending request's ok result with every value of its declared result fields, its
// failure and its timeout, every armed timer, and every declared external input with
// every value of its fields. Bounded by max_states.
struct ExploreReport {
  size_t states = 0;                   // distinct abstract states reached
  size_t edges = 0;                    // distinct (state, input) -> state steps that moved
  bool complete = false;               // false if max_states was hit
  size_t finals = 0;                   // states with finished == true
  std::vector<std::string> dead_ends;  // up to 10: states from which no final is reachable
  // Distinct active-configuration sets reached (the control-state basis), and the
  // distinct (configuration, descriptors) pairs ignoring pending requests.
  size_t configurations = 0;
  size_t configurations_with_descriptors = 0;
};
ExploreReport Explore(const Model& model, size_t max_states);

}  // namespace hrc::model
