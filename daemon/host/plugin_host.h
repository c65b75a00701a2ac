// daemon/host/plugin_host.h — the plugin host: loads plugin libraries through the C ABI
// of hrc/plugin.h, dispatches action requests to them on a worker pool, and hands
// everything they report to the core through ONE interface, HostSink.
//
// Why here: the core thread is the only writer (docs/architecture.md, "Data flow: the flow
// of one event"). The host never touches state; it validates what plugins say (declared
// event types, own request ids, well-formed JSON), stamps the source, turns exceptions,
// missed deadlines, hangs and malformed results into failure completions, and records
// what it discards or refuses as notices. The core turns each callback into a queued input.
//
// Request lifecycle: Dispatch(id) → pending → exactly one Completion (from the plugin,
// or a failure made by the host: start error, malformed result, FailRequest, watchdog,
// disabled plugin) → expired. A plugin result for an expired or unknown id is
// discarded with a kDiscarded notice. An accepted request with no completion after the
// hang timeout gets a kHang notice and stays pending (the core stops waiting for it; its
// virtual deadline still fails it). Every failure the plugin caused is counted in its
// PluginInfo (failures, errors → health "degraded"; docs/plugins.md, "Health").
#pragma once

#include <chrono>
#include <compare>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/host/frames.h"
#include "hrc/plugin.h"
#include "hrc/status.hpp"

namespace hrc::host {

// Virtual time in ns, as in the ABI (hrc_vtime). kNoTime = HRC_VTIME_NONE.
using VTime = int64_t;
inline constexpr VTime kNoTime = HRC_VTIME_NONE;

// (input seq, output index), as made by the model engine. Printed "seq.index".
struct RequestId {
  uint64_t seq = 0;
  uint32_t index = 0;
  auto operator<=>(const RequestId&) const = default;
  std::string ToString() const { return std::to_string(seq) + "." + std::to_string(index); }
  hrc_request_id ToC() const { return hrc_request_id{seq, index, 0}; }
  static RequestId FromC(hrc_request_id c) { return RequestId{c.seq, c.index}; }
};

// An input event a plugin proposed, validated: `event_type` is declared by the plugin,
// `payload` is a JSON object. `source` is the plugin id (stamped by the host).
struct Proposal {
  std::string source;
  std::string event_type;
  nlohmann::json payload;
  VTime vtime = 0;
};

enum class Outcome { kOk, kFailure, kTimeout };
const char* OutcomeName(Outcome o);  // "ok" | "failure" | "timeout"

// The single answer to a dispatched request. `result` is a JSON object; for a failure
// made by the host it is {"error": reason}. `by_host` tells the host made it (an
// exception caught by the SDK counts as the plugin's own failure).
struct Completion {
  RequestId request;
  std::string source;  // plugin id that owned the request
  std::string action;
  Outcome outcome = Outcome::kOk;
  nlohmann::json result = nlohmann::json::object();
  VTime vtime = 0;
  bool by_host = false;
  // A request waiting on the world (hrc.streaming/1) whose virtual deadline passed while it
  // waited: the host ended it (and called the plugin's cancel) in AdvanceClock. The core's
  // own deadline timer already times it out in the model, so this is no input; it only
  // clears the core's in-flight bookkeeping (docs/plugins.md, "Streaming actions").
  bool deadline_expired = false;
};

// Something the host did that belongs in the log as a record but is not an input.
enum class NoticeKind {
  kLoaded,     // a plugin was loaded (id, version, file, sha256 in `detail`)
  kDiscarded,  // a result for an unknown or expired request id was dropped
  kRefused,    // a proposal of an undeclared type, a result for another plugin's id
  kMalformed,  // a result or proposal that was not a JSON object (request failed)
  kUnhealthy,  // start_action did not return within the hang timeout
  kDisabled,   // the plugin hung max_hangs times; no more dispatch to it
  kHang,       // an accepted request got no completion within the hang timeout (wall clock):
               // the request stays pending, the core stops waiting for it when settling
  kFailed,     // a verbal message failed (the core records it: message results are not
               // logged as action_result records)
  kLog,        // the plugin logged (level in detail["level"])
  kFramesDropped,  // hrc.frames/1 frames lost since the last such notice (FlushFrameDrops):
                   // detail {"drops": [{camera, subscriber, reason, count, last_frame_id}]}
};
const char* NoticeKindName(NoticeKind k);

struct Notice {
  NoticeKind kind = NoticeKind::kLog;
  std::string plugin_id;
  std::optional<RequestId> request;
  std::string message;  // human-readable, names the plugin, request and reason
  nlohmann::json detail = nlohmann::json::object();
};

// Where the host delivers everything. Implemented by the core.
// [thread-safe]: every method may be called from any thread — worker threads, the
// watchdog thread, plugin-owned threads, and the worlds' threads while the core thread
// waits for a world hook or a world's start_action — so an implementation must enqueue,
// never block on the core thread, and never call back into PluginHost.
class HostSink {
 public:
  virtual ~HostSink() = default;
  virtual void OnProposal(Proposal p) = 0;
  virtual void OnCompletion(Completion c) = 0;
  virtual void OnHostNotice(Notice n) = 0;
  // The current virtual time, for hrc_host.now_vtime. [thread-safe]
  virtual VTime NowVtime() const = 0;
};

struct HostOptions {
  // Directories scanned for "*.so" (regular files, sorted by name). Default: none.
  std::vector<std::filesystem::path> plugin_dirs;
  // Additional single files to load. Default: none.
  std::vector<std::filesystem::path> plugin_files;
  // Plugin id → its config section (a JSON object). Default: {} for each.
  // A section with "instance_of": LIB (a string) is an instance of library LIB (ABI 1.1,
  // docs/plugins.md "Instances"): its key is the instance's id, and LIB then gets exactly
  // the instances naming it instead of one with its own id. "instance_of" is removed from
  // the section the instance sees.
  std::map<std::string, nlohmann::json> plugin_config;
  // Action name, or prefix ending in '.' or '*' ("perception.", "perception.*"), →
  // plugin id (the cell's `actions:`). The longest match wins. An action no route names goes to the
  // only loaded plugin offering it; two offering it without a route is a config error. Default:
  // empty.
  std::map<std::string, std::string> routes;
  // Worker threads for start_action calls. Default: 4.
  int workers = 4;
  // Start calls waiting for a worker; Dispatch past it returns kResourceExhausted.
  // Default: 1024.
  size_t queue_limit = 1024;
  // A start_action call running longer than this (wall clock) is a hang. Default: 2 s.
  std::chrono::milliseconds hang_timeout{2000};
  // An accepted request (start_action returned HRC_OK) of an ordinary plugin that has no
  // completion after this long (wall clock) is a hang too: a kHang notice, counted like a
  // hung start_action; the request stays pending (its virtual deadline still applies).
  // Default: the same as hang_timeout; zero or negative: hang_timeout.
  std::chrono::milliseconds answer_timeout{0};
  // After this many hangs the plugin is disabled. Default: 3.
  int max_hangs = 3;
  // How often the watchdog looks. Default: 50 ms.
  std::chrono::milliseconds watchdog_period{50};
  // Expired request ids remembered (to tell "expired" from "unknown"). Default: 4096.
  size_t expired_memory = 4096;
  // The frame rings of hrc.frames/1 (daemon/host/frames.h): slots per camera, the realtime
  // queue bound, lockstep or realtime. A frame a plugin keeps queued or held past
  // answer_timeout is taken back by the watchdog as a hang.
  FrameOptions frames;
  // hrc.cell/1 (docs/plugins.md, "The cell description"): the cell description's canonical
  // JSON that every instance gets (hrcd: the config's; replay: the run start's record,
  // daemon/core/cell_record.h). "" (the default): the host offers no hrc.cell/1.
  std::string cell_json;
};

// What `plugins.list` shows, and the run-start record needs.
struct PluginInfo {
  std::string id;
  std::string version;
  std::string kind;
  std::string file;    // absolute path as loaded
  std::string sha256;  // hex of the file's bytes
  uint32_t abi_major = 0;
  uint32_t abi_minor = 0;
  // The library's descriptor id when this is one of its configured instances (`id` is the
  // instance's id); "" for a library's single instance.
  std::string instance_of;
  std::vector<std::string> actions;
  std::vector<std::string> event_types;
  std::string description;
  // "ok"; "degraded": start_action failed (an error code, an exception caught by the
  // SDK) or a result was malformed, `errors` times; "unhealthy": it hung (`hangs`);
  // "disabled": it hung max_hangs times. The worst applies.
  std::string health;
  int hangs = 0;
  int failures = 0;  // requests it failed: its own failure results and the host's for it
  int errors = 0;    // start_action errors and malformed results (a subset of failures)
  // The cell's route rules naming it, and the offered actions that route to it.
  std::vector<std::string> routes;
  std::vector<std::string> serves;
  // Requests dispatched to it and not yet answered: how many, the oldest (by dispatch,
  // wall clock) and its age, and how many of them the watchdog reported as hangs.
  size_t in_flight = 0;
  std::string in_flight_oldest;
  int64_t in_flight_oldest_age_ms = 0;
  size_t in_flight_hung = 0;
  // The oldest of them (at most 16): [{id, action, age_ms, hung, deadline_vtime_ns?}].
  nlohmann::json in_flight_requests = nlohmann::json::array();
  nlohmann::json ToJson() const;
};

struct ActionRequest {
  RequestId id;
  std::string action;
  nlohmann::json args = nlohmann::json::object();
  VTime deadline = kNoTime;
};

// Checks only, no loading: mode (not writable by group/others), readable ELF file.
// Exposed for `hrcd --check-config`.
Status CheckPluginFile(const std::filesystem::path& file);
// Hex SHA-256 of a file's bytes.
Result<std::string> FileSha256(const std::filesystem::path& file);

class PluginHost {
 public:
  // Loads every plugin (dlopen RTLD_NOW|RTLD_LOCAL), checks each file's mode, the
  // descriptor's ABI major and kind, duplicate ids, and the routes; calls each library's
  // init (ABI 1.1), creates its instances — one, or one per config section naming it in
  // `instance_of` — and starts the workers and the watchdog. The destructor destroys every
  // instance, then calls each library's deinit, then dlcloses. Any refusal fails the whole call
  // with a message naming the file and how to fix it. `*sink` must outlive the host.
  // [core-thread]
  static Result<std::unique_ptr<PluginHost>> Create(HostOptions options, HostSink* sink);

  // Every check of Create that needs no instance — each file's mode, dlopen, the
  // descriptor, ABI major, kind, duplicate ids, config sections and routes — with the same
  // errors, but creates no instance and starts nothing (the files are dlclosed again).
  // What Create would load. hrcd calls it before it creates anything on disk.
  static Result<std::vector<PluginInfo>> Validate(const HostOptions& options);

  // Drops queued starts, cancels every pending request WITHOUT a completion (a restart
  // re-issues or fails in-flight actions by the model's rules), refuses later plugin
  // calls with HRC_E_UNAVAILABLE, joins the workers and the watchdog, destroys the
  // instances and dlcloses. A start_action that never returns blocks this. [core-thread]
  ~PluginHost();
  PluginHost(const PluginHost&) = delete;
  PluginHost& operator=(const PluginHost&) = delete;
  PluginHost(PluginHost&&) = delete;
  PluginHost& operator=(PluginHost&&) = delete;

  // Sends `request` to the plugin its action routes to. Returns an error, and promises
  // no completion, only for a caller mistake: no plugin offers the action
  // (kNotFound), the id is pending or was used before (kInvalidArgument), or the start
  // queue is full (kResourceExhausted). Otherwise exactly one Completion follows via
  // the sink (immediately, as a failure, if the plugin is disabled).
  // Non-world plugins are started on a worker; world plugins ("hrc.world/1") are
  // started on the world's own thread and waited for, so that when Dispatch returns the
  // world has scheduled its answer (the quiescence rule of the world protocol).
  // [core-thread]
  Status Dispatch(ActionRequest request);

  // Fails a pending request: a missed virtual deadline (outcome kTimeout) or an
  // operator abort (kFailure). Emits its Completion with {"error": reason}, calls the
  // plugin's cancel, and remembers the id as expired. kNotFound if not pending.
  // [thread-safe]
  Status FailRequest(RequestId id, Outcome outcome, std::string reason, VTime vtime);

  // FailRequest(kTimeout) for every pending request with deadline <= now, in id order.
  // Returns how many. [thread-safe]
  size_t ExpireDeadlines(VTime now);
  // The earliest deadline among pending requests, or kNoTime. [thread-safe]
  VTime NextDeadline() const;
  // Requests dispatched and not yet completed. [thread-safe]
  size_t pending() const;
  // Start calls queued or running on workers (world starts are synchronous). The core
  // is quiescent only when this is 0. [thread-safe]
  size_t starts_in_flight() const;

  // ABI 1.1 extensions and streaming (docs/plugins.md, "ABI 1.1", "Streaming actions").
  // The extension `ext` that instance `plugin` offers (hrc_plugin.get_extension), or
  // nullptr: unknown id, unknown instance, or a 1.0 instance. [thread-safe]
  const void* PluginExtension(const std::string& plugin, const char* ext) const;
  // Requests now waiting on the world (hrc.streaming/1 wait), sorted. The core does not
  // wait for them when settling. [thread-safe]
  std::vector<RequestId> Waiting() const;
  // The earliest `until` among waiting requests, or kNoTime: a time virtual time must
  // stop at. [thread-safe]
  VTime NextWake() const;
  // Virtual time is now `t` (after the worlds' advance): ends each waiting request whose
  // deadline is <= t (a Completion with deadline_expired, the plugin's cancel), makes
  // every other waiting request whose wait is over (until <= t, or until = none) in flight
  // again, then calls hrc.clock/1 advanced(t) once on each instance that had one, in load
  // order. Returns how many instances it called. [core-thread]
  size_t AdvanceClock(VTime t);

  // hrc.frames/1 (docs/plugins.md, "Frames"): the host's frame rings, for the core
  // (Outstanding, StatusJson) and host-internal subscribers such as frame recording
  // (AddInternalSubscriber). Lives as long as the host. [thread-safe]
  FrameService& frames();
  // hrc.frames-sink/1: calls frames_ready(camera) once per (instance, camera) with frames
  // queued since the last call, for instances offering it, in (instance id, camera) order.
  // Returns how many calls. [core-thread]
  size_t NotifyFrames();
  // The frame drops since the last call (FrameService::TakeDrops), as one kFramesDropped
  // notice through the sink; nothing when there were none. Returns the frames dropped.
  // [thread-safe]
  uint64_t FlushFrameDrops();

  // Which plugin id an action routes to, or kNotFound. [thread-safe]
  Result<std::string> Route(const std::string& action) const;
  // All plugins in load order. [thread-safe]
  std::vector<PluginInfo> List() const;

  // World plugins in load order (ids). [thread-safe]
  std::vector<std::string> Worlds() const;
  // World hooks, by plugin id; kNotFound if no such world. Each runs on the world's own
  // thread (daemon/host/world_thread.h) and returns once the hook has returned, so what
  // the world proposed from inside it is queued by then. [core-thread]
  Status Deliver(const std::string& world, const nlohmann::json& record);
  Result<std::optional<VTime>> NextTime(const std::string& world);
  Status Advance(const std::string& world, VTime t);
  Status Resume(const std::string& world, VTime last_vtime, const nlohmann::json& own_events);
  // Deliver / Advance on several worlds at once (in parallel, each on its own thread);
  // returns when all have returned. [core-thread]
  Status DeliverWorlds(const std::vector<std::string>& worlds, const nlohmann::json& record);
  Status AdvanceWorlds(const std::vector<std::string>& worlds, VTime t);

  class Impl;

 private:
  explicit PluginHost(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hrc::host
