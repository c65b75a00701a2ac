// daemon/core/events.h — the record types of hrcd's log and their payloads.
//
// The store frames records and never interprets them; this file gives the
// daemon's meaning to each record `type` (a u16 whose high byte is the class:
// 0x01 input, 0x02 derived, 0x03 meta) and the canonical JSON encoding of each
// payload. The spec is docs/events.md; keep the two in step.
//
// Canonical encoding: a JSON object dumped by nlohmann::json (objects are
// std::map, so keys are sorted), no insignificant whitespace, UTF-8. Times are
// integer nanoseconds (virtual time) — no floats in our own fields. Plugin
// supplied values (args, results) pass through as given; a float there is
// printed by nlohmann's shortest round-trip rule, which is deterministic.
//
// Thread: pure functions over values; callable from any thread.
#pragma once

#include <compare>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hrc/status.hpp"

namespace hrc::core {

enum class RecordClass : uint8_t { kUnknown = 0, kInput = 1, kDerived = 2, kMeta = 3 };

namespace rt {  // record types (u16). Never renumber: they are in logs on disk.
// input — everything the fold consumes
inline constexpr uint16_t kActionResult = 0x0101;
inline constexpr uint16_t kHumanSignal = 0x0102;
inline constexpr uint16_t kObservation = 0x0103;
inline constexpr uint16_t kTimerFired = 0x0104;
inline constexpr uint16_t kOperatorCommand = 0x0105;
// derived — what the fold produced for one input
inline constexpr uint16_t kStep = 0x0201;
// meta — about the run, never folded
inline constexpr uint16_t kRunStart = 0x0301;
inline constexpr uint16_t kSnapshotMark = 0x0302;
inline constexpr uint16_t kShutdown = 0x0303;
inline constexpr uint16_t kOperatorRepair = 0x0304;
inline constexpr uint16_t kDiscard = 0x0305;
inline constexpr uint16_t kPluginHealth = 0x0306;
}  // namespace rt

// Schema version written with every record of this daemon.
inline constexpr uint16_t kEventSchema = 1;

RecordClass ClassOf(uint16_t type);
// "action_result", "step", "run_start", ... or "unknown".
std::string_view TypeName(uint16_t type);
// The inverse, for the names plugins use in hrc_host.propose.
std::optional<uint16_t> TypeFromName(std::string_view name);

// The id of one action request: the seq of the input whose step produced it and
// its index among that step's requests. Printed "seq.index".
struct RequestId {
  uint64_t seq = 0;
  uint32_t index = 0;
  std::string ToString() const;
  static Result<RequestId> Parse(std::string_view s);
  auto operator<=>(const RequestId&) const = default;
};

// One input, as the core assigns and the fold reads it. Which fields are
// meaningful depends on `type` (docs/events.md lists them per type).
struct InputEvent {
  uint16_t type = rt::kHumanSignal;
  int64_t vtime = 0;    // virtual ns, set by the proposer (world) or the core
  std::string source;   // stamped by the host/core: plugin id, "socket", "core"
  uint64_t counter = 0; // tie-break within (vtime, source)
  // action_result
  RequestId request;
  std::string outcome;  // "ok" | "failure" | "timeout"
  nlohmann::json result = nlohmann::json::object();
  // human_signal / observation / timer_fired / operator_command
  std::string name;     // signal, observation, timer id, or command name
  nlohmann::json args = nlohmann::json::object();
  std::string client_request_id;  // socket requests only; "" = none
  // With a client_request_id: what the request was for, hex SHA-256 of "<method> <canonical
  // params>" (docs/events.md "request_fingerprint"), so a request_id reused for another
  // request is refused even after a restart. "" = none (logs written before it existed).
  std::string request_fingerprint;
};

nlohmann::json ToJson(const InputEvent& e);
// `seq` only names the record in errors: "seq 12: action_result.request: ...".
Result<InputEvent> InputFromJson(uint16_t type, const nlohmann::json& j, uint64_t seq);

// The derived record written right after each input (and after each run_start,
// which the fold reads as the model's start input), in the same group commit, so
// its seq is always input_seq + 1. `body` is the model's StepResultToJson()
// (ignored, reason, taken, requests, messages, timers_armed, timers_cancelled,
// requests_cancelled, finished); the record is body's fields plus the four below.
struct StepRecord {
  uint64_t input_seq = 0;
  int64_t vtime = 0;           // the input's virtual time
  std::string state_hash;      // hex SHA-256 of the canonical state after the step
  std::vector<std::string> active;  // active states after the step (for people)
  nlohmann::json body = nlohmann::json::object();
};

nlohmann::json ToJson(const StepRecord& s);
Result<StepRecord> StepFromJson(const nlohmann::json& j, uint64_t seq);

// Field-by-field comparison in canonical encoding: "" if equal, else the first
// differing field's name (e.g. "requests", "state_hash").
std::string FirstDifference(const nlohmann::json& recorded, const nlohmann::json& recomputed);

// The meta record that begins a run.
struct RunStart {
  uint64_t run = 1;                 // 1 for the first run of a data dir, +1 per run.new
  std::string daemon_version;
  nlohmann::json config;            // DaemonConfig::ToJson()
  std::string model_text;
  // The model's tasks_file text ("" when it has none): replay builds the recorded model
  // from these two texts, never from today's files. Absent in logs before it existed.
  std::string tasks_text;
  std::string model_hash;           // hex SHA-256 of model_text + "\0" + tasks_text
  nlohmann::json plugins = nlohmann::json::array();  // [{id, version, kind, file, sha256}]
  nlohmann::json seeds = nlohmann::json::object();
  int64_t vtime = 0;                // virtual time at the start of the run
  int64_t wall_ns = 0;              // wall time (left out of canonical dumps)
};
nlohmann::json ToJson(const RunStart& r);
Result<RunStart> RunStartFromJson(const nlohmann::json& j, uint64_t seq);

// Canonical bytes of a payload (compact dump of key-sorted JSON).
std::string Encode(const nlohmann::json& j);
// Parses a payload; errors name the seq and the record type.
Result<nlohmann::json> Decode(std::string_view bytes, uint16_t type, uint64_t seq);

// The payload as `hrcctl log dump --canonical` prints it: wall times, log ids and
// machine-specific paths (data dir, socket, config/cell/model/plugin file paths)
// removed, so two runs of one seed in different directories diff equal.
nlohmann::json CanonicalForDump(uint16_t type, const nlohmann::json& payload);

}  // namespace hrc::core
