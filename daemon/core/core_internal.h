// daemon/core/core_internal.h — private to daemon/core: the state of Core (Core::Impl) and
// the helpers shared by the files it is defined in (core.cc: the core loop; core_open.cc:
// open, restart and checkpoint; core_world.cc: the plugin host's inputs, settling and
// virtual time; core_backend.cc: the rpc::Backend). See core.h and docs/architecture.md.
#pragma once

#include <algorithm>
#include <chrono>
#include <optional>
#include <unordered_map>

#include "daemon/core/core.h"
#include "daemon/frames/ring_recorder.h"

namespace hrc::core {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

inline int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline host::RequestId ToHost(RequestId id) { return {id.seq, id.index}; }

// The largest payload the log takes (store::Options::max_payload_bytes, which the core
// leaves at its default). Every input is measured against it where it is accepted, after
// canonical encoding, so that no input can make an append fail (docs/events.md, "Limits").
const size_t kMaxPayload = store::Options{}.max_payload_bytes;
// What the core adds to an input after it is measured: the counter (up to 20 digits).
constexpr size_t kAssignedSlack = 32;
// A refused input's detail in its discard record is cut to this many bytes.
constexpr size_t kDetailBytes = 4096;
// Client request_ids the core remembers (docs/protocol.md, "Idempotency"): the newest
// this many by seq, the same before and after a restart (the checkpoint carries them).
constexpr size_t kDedupRetention = 8192;

// The encoded size of an input once the core has stamped it.
inline size_t InputBytes(const InputEvent& in) {
  return Encode(ToJson(in)).size() + kAssignedSlack;
}

// A JSON value's text cut to kDetailBytes, for a discard record's "detail".
inline json CutDetail(const json& j) {
  std::string t = j.dump();
  if (t.size() <= kDetailBytes) return j;
  return t.substr(0, kDetailBytes) + "...";
}

// The socket method an input of `type`/`name` came from (for messages about request_ids).
inline std::string MethodOf(uint16_t type, const std::string& name) {
  if (type == rt::kHumanSignal) return "human.signal";
  if (type == rt::kOperatorCommand) return name == "run.new" ? "run.new" : "cell." + name;
  return std::string(TypeName(type));
}

// One queued item.
struct Item {
  enum Kind { kInput, kNotice, kSpeechDone } kind = kInput;
  InputEvent input;
  json notice;                           // kNotice: discard record payload
  std::optional<rpc::ControlDone> done;  // socket control request
  std::string control;                   // "pause" | "resume" | "abort" | "run.new" | ""
  uint64_t arrival = 0;                  // enqueue order: the last tie-break only (see FoldReady)
};

class Core::Impl {
 public:
  Core* self = nullptr;
  DaemonConfig cfg;
  CoreOptions opts;
  std::unique_ptr<store::Store> store;
  std::shared_ptr<const model::Model> model;
  std::string model_hash;
  // The model's human_signal inputs (set once in Open, read by socket threads):
  // human.signal refuses any other name before anything is appended.
  std::set<std::string> human_signals;
  model::State state;
  model::StepResult scratch;
  std::unique_ptr<host::PluginHost> host;
  // The cell's `record_frames:` (daemon/frames/ring_recorder.h; core_frames.cc), or null.
  // Subscribed to host->frames(): reset before the host.
  std::unique_ptr<frames::RingRecorder> recorder;
  std::unique_ptr<rpc::Server> server;
  // The cell's world plugins in its listed order (`worlds:`), empty if none: every one gets
  // each step record and the idle notice and is advanced, in this order (docs/architecture.md,
  // "The world protocol"). Set in Open, then read-only (read by plugin threads too).
  std::vector<std::string> worlds;
  bool IsWorld(const std::string& id) const {
    return std::find(worlds.begin(), worlds.end(), id) != worlds.end();
  }
  uint64_t run = 0;
  uint64_t run_start_seq = 0;

  // What a restart needs besides the model state, kept by the core thread as it folds and
  // written beside each snapshot as the checkpoint (docs/events.md, "Checkpoint"), so
  // that Open reads only the log after it.
  int64_t run_vtime = 0;        // the current run start's virtual time
  std::string run_model_hash;   // and its recorded model hash
  uint64_t last_input_seq = 0;  // the newest input (or run start) folded
  int64_t last_vtime = 0;       // its virtual time
  // This run's inputs from the worlds, each with its "source" (the world's id): Resume
  // gives each world its own.
  std::vector<json> world_events;
  std::map<std::string, json> requests_by_id;  // "seq.index" -> request json (this run)

  void TrackInput(const InputEvent& e, uint64_t seq);
  void TrackStep(const json& body);
  void Track(const InputEvent& in, uint64_t seq, const StepRecord& s);
  json OwnEvents(const std::string& w) const;

  // queue
  std::mutex qmu;
  std::condition_variable qcv;
  std::deque<Item> queue;  // guarded by qmu
  // Per-source counters of the current run's folded inputs, from 0 at each run start and
  // restored from the log on resume, so a restart numbers on as an uninterrupted run
  // would. Core thread.
  std::map<std::string, uint64_t> counters;
  uint64_t arrivals = 0;                   // enqueue order; qmu
  bool stopping = false;                   // qmu
  std::set<RequestId> messages_in_flight;  // qmu
  std::set<RequestId> nonworld_in_flight;  // qmu
  std::set<RequestId> expired;             // core-cancelled ids; qmu
  // Ids the host's watchdog reported as hangs (accepted, never answered): no longer waited
  // for when settling (docs/plugins.md, "The watchdog"); a late answer still arrives. qmu
  std::set<RequestId> released_messages;
  std::set<RequestId> released_nonworld;

  // core-thread only
  std::vector<Item> ready;
  // The core's request_id table (docs/protocol.md, "Idempotency"): what each remembered
  // client request_id was for and its first answer; the newest kDedupRetention by seq.
  struct DedupEntry {
    uint64_t seq = 0;
    bool accepted = true;
    std::string reason;
    uint16_t type = 0;        // the input's record type and name: all a log written
    std::string name;         // before request_fingerprint lets the core compare
    std::string fingerprint;  // "" in such logs
  };
  std::unordered_map<std::string, DedupEntry> dedup;
  std::map<uint64_t, std::string> dedup_order;  // seq -> request_id, oldest first

  void Remember(const std::string& rid, DedupEntry e);

  Result<rpc::ControlReply> DedupAnswer(const InputEvent& in, const DedupEntry& d) const;
  std::atomic<bool> paused{false};  // written by the core thread, read by Status()
  bool idle_told = false;
  uint64_t since_snapshot = 0;
  Clock::time_point last_snapshot = Clock::now();
  Clock::time_point wall_start = Clock::now();
  int64_t vtime_start = 0;

  // published (durable) view
  mutable std::mutex pmu;
  rpc::JsonText published;                                              // pmu
  uint64_t published_seq = 0;                                           // pmu
  std::map<rpc::SubscriptionId, std::shared_ptr<rpc::EventSink>> subs;  // pmu
  rpc::SubscriptionId next_sub = 1;                                     // pmu
  std::vector<double> sync_us;  // ring of WaitDurable latencies; pmu
  size_t sync_pos = 0;          // pmu

  // ---------------------------------------------------------------------
  void Enqueue(Item it, bool from_core_thread);

  bool Settled();
  // Frame drops (hrc.frames/1) become one discard record of kind frames_dropped: every turn
  // of the loop in virtual time (a deterministic point), at most once a second under
  // --realtime, and always when `force` (the graceful stop). Core thread.
  void FlushFrameDrops(bool force);
  // core_frames.cc: starts the recorder when the cell records frames (after the plugins
  // added their cameras); and queues each stop it reported as a `discard` record of kind
  // frames_recording_stopped (`drain`: first wait for the frames handed to it). Returns
  // whether it queued any.
  hrc::Status StartFrameRecording();
  bool TakeFrameNotices(bool drain);
  Clock::time_point last_frames_flush = Clock::now();

  Result<uint64_t> AppendDurable(const std::vector<std::pair<uint16_t, std::string>>& recs);

  void Publish(uint64_t upto);

  // The effects of one folded step, released after durability.
  struct Effects {
    json step_record;  // delivered to every world
    std::vector<host::ActionRequest> dispatch;
    std::vector<host::ActionRequest> say;
    std::vector<RequestId> cancel;
    std::optional<rpc::ControlDone> done;
    rpc::ControlReply reply;
  };

  Effects EffectsOf(const StepRecord& s);

  void Release(Effects& e);

  void Cancel(RequestId id, host::Outcome o, const std::string& why);

  bool ReadOnly() const;
  hrc::Status ReadOnlyError() const;
  void RefuseReadOnly();

  hrc::Status FoldReady();

  RunStart MakeRunStart();

  hrc::Status NewRunRecords(std::vector<std::pair<uint16_t, std::string>>* recs,
                            std::vector<Effects>* effects, uint64_t* next_seq);

  json CheckpointJson(uint64_t seq);

  void MaybeSnapshot(bool force);

  void Drain();

  bool Advance();
};

}  // namespace hrc::core
