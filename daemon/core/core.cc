// daemon/core/core.cc — the core loop: see core.h and docs/architecture.md "The core loop
// and durability", "The world protocol".
//
// Determinism: in a world cell every input carries a virtual time; the core
// folds a set of inputs only once it is settled (no start call in flight and
// no non-world request or message unanswered), in (vtime, source, counter)
// order, so the log is a function of the script and seeds, not of threads.
// Speech completions are waited for but not logged (the model ignores results
// for message ids; the message itself is in the step record).
#include "daemon/core/core.h"

#include <spdlog/spdlog.h>
#include <sys/un.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "daemon/model/digest.h"

namespace hrc::core {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

host::RequestId ToHost(RequestId id) { return {id.seq, id.index}; }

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
size_t InputBytes(const InputEvent& in) { return Encode(ToJson(in)).size() + kAssignedSlack; }

// A JSON value's text cut to kDetailBytes, for a discard record's "detail".
json CutDetail(const json& j) {
  std::string t = j.dump();
  if (t.size() <= kDetailBytes) return j;
  return t.substr(0, kDetailBytes) + "...";
}

// The socket method an input of `type`/`name` came from (for messages about request_ids).
std::string MethodOf(uint16_t type, const std::string& name) {
  if (type == rt::kHumanSignal) return "human.signal";
  if (type == rt::kOperatorCommand) return name == "run.new" ? "run.new" : "cell." + name;
  return std::string(TypeName(type));
}

// docs/events.md "request_fingerprint": hex SHA-256 of "<method> <canonical params>".
std::string Fingerprint(const std::string& method, const json& params) {
  return model::digest::Hex(model::digest::Sha256Raw(method + " " + Encode(params)));
}

const char* ClassName(uint16_t type) {
  switch (ClassOf(type)) {
    case RecordClass::kInput: return "input";
    case RecordClass::kDerived: return "derived";
    case RecordClass::kMeta: return "meta";
    default: return "unknown";
  }
}

}  // namespace

std::string SnapshotKey(const std::string& model_hash) {
  return model_hash + "/HRCMS1/" + HRCD_VERSION;
}

std::string CheckpointKey() { return std::string("core-checkpoint/1/") + HRCD_VERSION; }

host::HostOptions HostOptionsOf(const DaemonConfig& config) {
  host::HostOptions ho;
  for (const auto& d : config.plugin_dirs) ho.plugin_dirs.emplace_back(d);
  ho.plugin_config = config.cell.plugin_config;
  for (const auto& r : config.cell.routes) {
    std::string rule = r.match;
    if (!rule.empty() && rule.back() == '*') rule.pop_back();
    ho.routes[rule] = r.plugin;
  }
  ho.hang_timeout = std::chrono::milliseconds(config.watchdog_hang_ms);
  ho.max_hangs = static_cast<int>(config.watchdog_max_hangs);
  return ho;
}

Result<std::vector<host::PluginInfo>> ValidatePlugins(const DaemonConfig& config) {
  auto infos = host::PluginHost::Validate(HostOptionsOf(config));
  if (!infos.ok()) return infos.status().Prefixed("loading plugins");
  for (const std::string& w : config.cell.world_plugins) {
    if (std::none_of(infos->begin(), infos->end(), [&](const host::PluginInfo& i) {
          return i.id == w && i.kind == HRC_KIND_WORLD;
        })) {
      return FailedPrecondition(config.cell.file + ": worlds: plugin '" + w +
                                "' is not a loaded hrc.world/1 plugin (check plugin_dirs)");
    }
  }
  return infos;
}

json EventJson(const store::Record& r) {
  json payload = json::parse(r.payload, nullptr, false);
  if (payload.is_discarded()) payload = nullptr;
  return {{"seq", r.seq},
          {"type", std::string(TypeName(r.type))},
          {"class", ClassName(r.type)},
          {"wall_ns", r.wall_time_ns},
          {"payload", payload}};
}

// One queued item.
struct Item {
  enum Kind { kInput, kNotice, kSpeechDone } kind = kInput;
  InputEvent input;
  json notice;                  // kNotice: discard record payload
  std::optional<rpc::ControlDone> done;  // socket control request
  std::string control;          // "pause" | "resume" | "abort" | "run.new" | ""
  uint64_t arrival = 0;         // enqueue order: the last tie-break only (see FoldReady)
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

  // Records an input folded at `seq` for a restart: its time, and for a world's own
  // inputs (its proposals, and the results of the requests routed to it, which it answers
  // itself) the event its Resume replays (an action result names its request).
  void TrackInput(const InputEvent& e, uint64_t seq) {
    last_input_seq = seq;
    last_vtime = e.vtime;
    if (!IsWorld(e.source)) return;
    json w = {{"type", std::string(TypeName(e.type))}, {"vtime", e.vtime},
              {"name", e.name}, {"args", e.args}, {"source", e.source}};
    if (e.type == rt::kActionResult) {
      std::string id = e.request.ToString();
      w["request"] = id;
      w["outcome"] = e.outcome;
      auto q = requests_by_id.find(id);
      if (q != requests_by_id.end()) {
        w["action"] = q->second.value("action", "");
        w["args"] = q->second.contains("args") ? q->second["args"] : json::object();
      }
    }
    world_events.push_back(std::move(w));
  }
  // Records the requests a step record issued.
  void TrackStep(const json& body) {
    auto r = body.find("requests");
    if (r == body.end() || !r->is_array()) return;
    for (const auto& q : *r) requests_by_id[q.value("id", "")] = q;
  }
  void Track(const InputEvent& in, uint64_t seq, const StepRecord& s) {
    TrackInput(in, seq);
    TrackStep(s.body);
  }
  // The events of world `w` in world_events, as its Resume takes them (without "source"; an
  // entry without one, from a checkpoint of a one-world core, is the first world's).
  json OwnEvents(const std::string& w) const {
    json out = json::array();
    for (const auto& e : world_events) {
      const std::string src = e.is_object() && e.contains("source") && e["source"].is_string()
                                  ? e["source"].get<std::string>()
                                  : worlds.front();
      if (src != w) continue;
      json c = e;
      if (c.is_object()) c.erase("source");
      out.push_back(std::move(c));
    }
    return out;
  }

  // queue
  std::mutex qmu;
  std::condition_variable qcv;
  std::deque<Item> queue;                 // guarded by qmu
  // Per-source counters of the current run's folded inputs, from 0 at each run start and
  // restored from the log on resume, so a restart numbers on as an uninterrupted run
  // would. Core thread.
  std::map<std::string, uint64_t> counters;
  uint64_t arrivals = 0;                     // enqueue order; qmu
  bool stopping = false;                  // qmu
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

  void Remember(const std::string& rid, DedupEntry e) {
    auto old = dedup.find(rid);
    if (old != dedup.end()) dedup_order.erase(old->second.seq);
    dedup_order[e.seq] = rid;
    dedup[rid] = std::move(e);
    while (dedup.size() > kDedupRetention) {
      dedup.erase(dedup_order.begin()->second);
      dedup_order.erase(dedup_order.begin());
    }
  }

  // The answer for a request whose request_id is remembered: the first answer when it is
  // the same request, else -32602 naming what the request_id was used for.
  Result<rpc::ControlReply> DedupAnswer(const InputEvent& in, const DedupEntry& d) const {
    const bool same = !d.fingerprint.empty() && !in.request_fingerprint.empty()
                          ? d.fingerprint == in.request_fingerprint
                          : d.type == in.type && d.name == in.name;
    if (!same) {
      return InvalidArgument("request_id \"" + in.client_request_id + "\" was already used for " +
                             MethodOf(d.type, d.name) + " at seq " + std::to_string(d.seq) +
                             "; use a fresh request_id (nothing was appended)");
    }
    rpc::ControlReply r;
    r.seq = d.seq;
    r.outcome =
        d.accepted ? rpc::ControlReply::Outcome::kAccepted : rpc::ControlReply::Outcome::kIgnored;
    r.reason = d.reason;
    return r;
  }
  std::atomic<bool> paused{false};  // written by the core thread, read by Status()
  bool idle_told = false;
  uint64_t since_snapshot = 0;
  Clock::time_point last_snapshot = Clock::now();
  Clock::time_point wall_start = Clock::now();
  int64_t vtime_start = 0;

  // published (durable) view
  mutable std::mutex pmu;
  rpc::JsonText published;  // pmu
  uint64_t published_seq = 0;  // pmu
  std::map<rpc::SubscriptionId, std::shared_ptr<rpc::EventSink>> subs;  // pmu
  rpc::SubscriptionId next_sub = 1;  // pmu
  std::vector<double> sync_us;  // ring of WaitDurable latencies; pmu
  size_t sync_pos = 0;          // pmu

  // ---------------------------------------------------------------------
  void Enqueue(Item it, bool from_core_thread) {
    std::unique_lock<std::mutex> lock(qmu);
    if (!from_core_thread && queue.size() >= cfg.queue_bound) {
      bool ok = qcv.wait_for(lock, std::chrono::milliseconds(cfg.propose_deadline_ms),
                             [&] { return queue.size() < cfg.queue_bound || stopping; });
      if (!ok) {
        spdlog::error("core: queue full ({} items) for {} ms: refusing an input from {}",
                      queue.size(), cfg.propose_deadline_ms, it.input.source);
        if (it.done) {
          // A socket client is told; nothing is appended (docs/protocol.md).
          (*it.done)(Unavailable("the core's queue stayed full past its deadline"));
          return;
        }
        // A plugin's input cannot be refused to its face (propose returns nothing), so the
        // loss is recorded: a discard record past the bound, which the core folds next.
        // The model's deadline for a lost action result still fires.
        if (it.kind == Item::kInput) {
          Item n;
          n.kind = Item::kNotice;
          n.input.source = it.input.source;
          n.notice = {{"kind", "refused"},
                      {"plugin", it.input.source},
                      {"message", "the core's queue stayed full past propose_deadline_ms; "
                                  "this input was not recorded"},
                      {"detail", ToJson(it.input)},
                      {"vtime", it.input.vtime}};
          queue.push_back(std::move(n));
          qcv.notify_all();
        }
        return;
      }
    }
    it.arrival = arrivals++;
    queue.push_back(std::move(it));
    qcv.notify_all();
  }

  // A request that waits on the world (hrc.streaming/1) is not waited for: it is answered
  // at a later advance of virtual time (docs/plugins.md, "Streaming actions").
  bool Settled() {
    const std::vector<host::RequestId> waiting =
        host ? host->Waiting() : std::vector<host::RequestId>{};
    std::lock_guard<std::mutex> lock(qmu);
    if (!messages_in_flight.empty() || (host != nullptr && host->starts_in_flight() != 0)) {
      return false;
    }
    for (const RequestId& id : nonworld_in_flight) {
      if (!std::binary_search(waiting.begin(), waiting.end(), host::RequestId{id.seq, id.index})) {
        return false;
      }
    }
    return true;
  }

  // Appends records; returns the seq of the first. Waits until durable.
  Result<uint64_t> AppendDurable(const std::vector<std::pair<uint16_t, std::string>>& recs) {
    std::vector<store::Event> evs;
    int64_t wall = WallNs();
    for (const auto& [type, payload] : recs) {
      evs.push_back({type, kEventSchema, wall, payload});
    }
    const uint64_t first = store->last_seq() + 1;
    auto t = store->Append(evs);
    if (!t.ok()) return t.status();
    HRC_DEMAND(*t == first + recs.size() - 1);
    auto t0 = Clock::now();
    HRC_RETURN_IF_ERROR(store->WaitDurable(*t));
    double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(pmu);
    if (sync_us.size() < 1024) sync_us.push_back(us);
    else sync_us[sync_pos++ % 1024] = us;
    return first;
  }

  void Publish(uint64_t upto) {
    json sj = StateJson(*model, state, upto);
    auto text = rpc::MakeJsonText(sj);
    std::vector<rpc::Event> events;
    uint64_t from;
    {
      std::lock_guard<std::mutex> lock(pmu);
      from = published_seq + 1;
    }
    if (from <= upto) {
      auto rd = store->ReadFrom(from);
      if (rd.ok()) {
        store::Record r;
        while (true) {
          auto more = (*rd)->Next(&r);
          if (!more.ok() || !*more || r.seq > upto) break;
          events.push_back({r.seq, rpc::MakeJsonText(EventJson(r))});
        }
      }
    }
    std::lock_guard<std::mutex> lock(pmu);
    published = text;
    published_seq = upto;
    for (auto it = subs.begin(); it != subs.end();) {
      bool alive = true;
      for (const auto& e : events) {
        if (!it->second->OnEvent(e)) {
          alive = false;
          break;
        }
      }
      it = alive ? std::next(it) : subs.erase(it);
    }
    self->finished_.store(state.finished);
  }

  // The effects of one folded step, released after durability.
  struct Effects {
    json step_record;  // delivered to every world
    std::vector<host::ActionRequest> dispatch;
    std::vector<host::ActionRequest> say;
    std::vector<RequestId> cancel;
    std::optional<rpc::ControlDone> done;
    rpc::ControlReply reply;
  };

  Effects EffectsOf(const StepRecord& s) {
    Effects e;
    e.step_record = ToJson(s);
    e.step_record["kind"] = "step";
    const json& b = s.body;
    if (b.contains("requests")) {
      for (const auto& q : b["requests"]) {
        host::ActionRequest a;
        auto id = RequestId::Parse(q.value("id", ""));
        if (!id.ok()) continue;
        a.id = ToHost(*id);
        a.action = q.value("action", "");
        if (q.contains("args")) {
          a.args = q["args"].is_string() ? json::parse(q["args"].get<std::string>(), nullptr, false)
                                         : q["args"];
          if (a.args.is_discarded() || !a.args.is_object()) a.args = json::object();
        }
        a.deadline = q.value("deadline_vtime_ns", host::kNoTime);
        e.dispatch.push_back(std::move(a));
      }
    }
    if (b.contains("messages")) {
      for (const auto& m : b["messages"]) {
        auto id = RequestId::Parse(m.value("id", ""));
        if (!id.ok()) continue;
        host::ActionRequest a;
        a.id = ToHost(*id);
        a.action = "speech.say";
        a.args = {{"text", m.value("text", "")}, {"vtime", s.vtime}};
        e.say.push_back(std::move(a));
      }
    }
    if (b.contains("requests_cancelled")) {
      for (const auto& c : b["requests_cancelled"]) {
        if (!c.is_string()) continue;
        auto id = RequestId::Parse(c.get<std::string>());
        if (id.ok()) e.cancel.push_back(*id);
      }
    }
    return e;
  }

  void Release(Effects& e) {
    // Every world hears the step before its requests are dispatched, in the cell's order.
    for (const auto& w : worlds) (void)host->Deliver(w, e.step_record);
    for (const auto& id : e.cancel) Cancel(id, host::Outcome::kFailure, "cancelled by the model");
    for (auto& a : e.dispatch) {
      bool to_world = false;  // a request any world answers is not waited for when settling
      auto route = host->Route(a.action);
      if (route.ok()) to_world = IsWorld(*route);
      RequestId id{a.id.seq, a.id.index};
      if (!to_world) {
        std::lock_guard<std::mutex> lock(qmu);
        nonworld_in_flight.insert(id);
      }
      auto st = host->Dispatch(a);
      if (!st.ok()) {
        spdlog::error("core: dispatch of {} {} failed: {}", id.ToString(), a.action,
                      st.ToString());
        std::lock_guard<std::mutex> lock(qmu);
        nonworld_in_flight.erase(id);
        Item it;
        it.input.type = rt::kActionResult;
        it.input.source = "core";
        it.input.vtime = self->now_.load();
        it.input.request = id;
        it.input.outcome = "failure";
        it.input.result = {{"error", st.message()}};
        it.arrival = arrivals++;
        queue.push_back(std::move(it));
      }
    }
    for (auto& a : e.say) {
      if (!host->Route(a.action).ok()) continue;
      RequestId id{a.id.seq, a.id.index};
      {
        std::lock_guard<std::mutex> lock(qmu);
        messages_in_flight.insert(id);
      }
      if (!host->Dispatch(a).ok()) {
        std::lock_guard<std::mutex> lock(qmu);
        messages_in_flight.erase(id);
      }
    }
    if (e.done) (*e.done)(e.reply);
  }

  void Cancel(RequestId id, host::Outcome o, const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(qmu);
      expired.insert(id);
    }
    (void)host->FailRequest(ToHost(id), o, why, self->now_.load());
  }

  // Folds `ready` (sorted) as one group commit and releases its effects.
  // The store went read-only (disk full at a segment roll, docs/log-format.md): nothing
  // can be recorded, so nothing is folded; reads go on from the durable view. A socket
  // request gets -32003 (kUnavailable), a plugin's input an error line (issue 9, defect 7).
  bool ReadOnly() const { return store->health().state == store::HealthState::kReadOnly; }
  hrc::Status ReadOnlyError() const {
    return Unavailable("the disk is full: the log is read-only and appends are refused (" +
                       store->health().status.message() +
                       "); nothing was appended; free space and restart hrcd");
  }
  void RefuseReadOnly() {
    for (auto& it : ready) {
      if (it.done) {
        (*it.done)(ReadOnlyError());
      } else {
        spdlog::error("core: {} from {} not recorded: {}", TypeName(it.input.type), it.input.source,
                      ReadOnlyError().message());
      }
    }
    ready.clear();
  }

  hrc::Status FoldReady() {
    if (ReadOnly()) {
      RefuseReadOnly();
      return hrc::Status::Ok();
    }
    const bool paused_at_start = paused;
    // Order: virtual time, source, then for action results their request id — several
    // results of one plugin at one virtual time (two agents' allocation answers) arrive in
    // thread order, which must not reach the log — then arrival (one source's own proposals
    // come from one thread in its order). The recorded counter is assigned here, after the
    // sort, so it too is a function of the inputs, not of threads.
    auto key = [](const Item& i) {
      const bool result = i.kind == Item::kInput && i.input.type == rt::kActionResult;
      return std::make_tuple(i.input.vtime, std::cref(i.input.source), result ? 1 : 0,
                             result ? i.input.request.seq : 0,
                             result ? i.input.request.index : 0u, i.arrival);
    };
    std::sort(ready.begin(), ready.end(),
              [&](const Item& a, const Item& b) { return key(a) < key(b); });
    for (auto& it : ready) {
      if (it.kind == Item::kInput) it.input.counter = counters[it.input.source]++;
    }
    std::vector<std::pair<uint16_t, std::string>> recs;
    std::vector<Effects> effects;
    std::vector<std::pair<rpc::ControlDone, Result<rpc::ControlReply>>> dup_answers;
    uint64_t next_seq = store->last_seq() + 1;
    // An input that would not fit the log: a socket client gets the error, a plugin's
    // input is recorded as a discard record naming the sizes (nothing of it is folded).
    auto refuse = [&](Item& it, size_t bytes, const char* what) {
      const std::string why = std::string("the ") + what + " encodes to " +
                              std::to_string(bytes) + " bytes, above the log's " +
                              std::to_string(kMaxPayload) + "-byte payload limit";
      spdlog::error("core: refusing a {} from {}: {}", TypeName(it.input.type), it.input.source,
                    why);
      if (it.done) {
        (*it.done)(InvalidArgument(MethodOf(it.input.type, it.input.name) + ": " + why +
                                   "; nothing was appended"));
        it.done.reset();
        return;
      }
      json n = {{"kind", "refused"},         {"plugin", it.input.source},
                {"message", why + "; this input was not recorded"},
                {"bytes", bytes},            {"limit", kMaxPayload},
                {"detail", CutDetail(ToJson(it.input))}, {"vtime", it.input.vtime}};
      recs.emplace_back(rt::kDiscard, Encode(n));
      ++next_seq;
    };
    for (auto& it : ready) {
      if (it.kind == Item::kNotice) {
        std::string bytes = Encode(it.notice);
        if (bytes.size() > kMaxPayload) {
          // A notice quotes what it is about; a huge quote is cut, never the append.
          const size_t was = bytes.size();
          it.notice["detail"] = CutDetail(it.notice.value("detail", json()));
          if (it.notice.value("message", "").size() > kDetailBytes) {
            it.notice["message"] = it.notice["message"].get<std::string>().substr(0, kDetailBytes);
          }
          it.notice["detail_bytes"] = was;
          bytes = Encode(it.notice);
        }
        recs.emplace_back(rt::kDiscard, std::move(bytes));
        ++next_seq;
        continue;
      }
      InputEvent& in = it.input;
      if (!in.client_request_id.empty()) {
        auto d = dedup.find(in.client_request_id);
        if (d != dedup.end()) {
          if (it.done) dup_answers.emplace_back(std::move(*it.done), DedupAnswer(in, d->second));
          continue;
        }
      }
      if (it.control == "run.new") {
        // The run start carries the whole config and model text: measured before anything
        // of the new run is done, like any input (docs/events.md, "Limits").
        if (const size_t n = Encode(ToJson(MakeRunStart())).size(); n > kMaxPayload) {
          refuse(it, n, "run_start record of the new run");
          continue;
        }
        hrc::Status st = NewRunRecords(&recs, &effects, &next_seq);
        if (!st.ok()) {
          if (it.done) (*it.done)(st);
          continue;
        }
      }
      const uint64_t seq = next_seq;
      const bool paused_before = paused;
      std::string control_ignored;  // a pause of a paused cell, a resume of a running one
      if (it.control == "pause" || it.control == "resume") {
        const bool want = it.control == "pause";
        if (paused == want) {
          control_ignored = want ? "the cell is already paused" : "the cell is not paused";
          in.args["ignored"] = control_ignored;  // so a restart answers a retry the same
        }
        paused = want;
      }
      std::string input_bytes = Encode(ToJson(in));
      if (input_bytes.size() > kMaxPayload) {
        // Checked where each input is accepted (Control, OnProposal, OnCompletion); this
        // is the last guard, so that no input can fail the group commit.
        paused = paused_before;
        refuse(it, input_bytes.size(), "input");
        continue;
      }
      model::State state_before = state;
      recs.emplace_back(in.type, std::move(input_bytes));
      StepRecord s = Fold(*model, &state, ToModelInput(in, seq), &scratch);
      std::string step_bytes = Encode(ToJson(s));
      if (step_bytes.size() > kMaxPayload) {
        // A step's size is the model's (texts and args are filled from integer fields,
        // daemon/model/step.cc), not the input's; a model whose step outgrows the log's
        // limit has its input refused and the fold undone, not the daemon stopped.
        recs.pop_back();
        state = std::move(state_before);
        paused = paused_before;
        refuse(it, step_bytes.size(), "step record of this input");
        continue;
      }
      recs.emplace_back(rt::kStep, std::move(step_bytes));
      next_seq += 2;
      Effects e = EffectsOf(s);
      const bool ignored = s.body.value("ignored", false);
      e.reply.seq = seq;
      e.reply.outcome = ignored && it.control.empty() ? rpc::ControlReply::Outcome::kIgnored
                                                      : rpc::ControlReply::Outcome::kAccepted;
      e.reply.reason = ignored && it.control.empty() ? s.body.value("reason", "") : "";
      if (!control_ignored.empty()) {
        e.reply.outcome = rpc::ControlReply::Outcome::kIgnored;
        e.reply.reason = control_ignored;
      }
      if (!in.client_request_id.empty()) {
        Remember(in.client_request_id,
                 {seq, e.reply.outcome == rpc::ControlReply::Outcome::kAccepted, e.reply.reason,
                  in.type, in.name, in.request_fingerprint});
      }
      Track(in, seq, s);
      if (it.control == "abort") {
        for (const auto& p : state.pending) e.cancel.push_back({p.id.seq, p.id.index});
      }
      if (in.type == rt::kTimerFired) {
        // A deadline timer: stop the plugin's work; its late answer is discarded.
        e.cancel.push_back(in.request);
      }
      if (in.type == rt::kObservation && in.name == "script.failed") {
        spdlog::error("world: {}", in.args.value("message", in.args.dump()));
      }
      if (it.done) e.done = std::move(*it.done);
      effects.push_back(std::move(e));
      ++since_snapshot;
    }
    ready.clear();
    if (!recs.empty()) {
      auto first = AppendDurable(recs);
      if (!first.ok() && ReadOnly()) {
        // Disk full at a segment roll: the store refuses whole batches, so nothing of this
        // one is in the log and nothing of it is released. The folded state is ahead of
        // the log; it is never published or snapshotted (MaybeSnapshot) until a restart.
        paused = paused_at_start;
        spdlog::error("core: {} records not recorded: {}", recs.size(), ReadOnlyError().message());
        for (auto& e : effects) {
          if (e.done) (*e.done)(ReadOnlyError());
        }
        for (auto& [done, ans] : dup_answers) done(std::move(ans));
        return hrc::Status::Ok();
      }
      if (!first.ok()) return first.status();
      Publish(store->last_seq());
    }
    for (auto& e : effects) Release(e);
    for (auto& [done, ans] : dup_answers) done(std::move(ans));
    MaybeSnapshot(false);
    return hrc::Status::Ok();
  }

  RunStart MakeRunStart() {
    RunStart rs;
    rs.run = run + 1;
    rs.daemon_version = HRCD_VERSION;
    rs.config = cfg.ToJson();
    rs.model_text = cfg.cell.model_text;
    rs.tasks_text = model::TasksText(*model);
    rs.model_hash = model_hash;
    rs.plugins = json::array();
    if (host) {
      for (const auto& p : host->List()) {
        rs.plugins.push_back({{"id", p.id}, {"version", p.version}, {"kind", p.kind},
                              {"file", p.file}, {"sha256", p.sha256}});
      }
    }
    rs.seeds = cfg.cell.seeds;
    rs.vtime = self->now_.load();
    rs.wall_ns = WallNs();
    return rs;
  }

  // Appends a run start (and its step) to `recs`.
  hrc::Status NewRunRecords(std::vector<std::pair<uint16_t, std::string>>* recs,
                       std::vector<Effects>* effects, uint64_t* next_seq) {
    for (const auto& p : state.pending) Cancel({p.id.seq, p.id.index}, host::Outcome::kFailure,
                                              "a new run began");
    RunStart rs = MakeRunStart();
    run = rs.run;
    run_start_seq = *next_seq;
    counters.clear();  // each run numbers its inputs from 0 (a restart resumes from the log)
    run_vtime = rs.vtime;
    run_model_hash = rs.model_hash;
    last_input_seq = *next_seq;
    last_vtime = rs.vtime;
    world_events.clear();
    requests_by_id.clear();
    recs->emplace_back(rt::kRunStart, Encode(ToJson(rs)));
    state = model::InitialState(*model);
    StepRecord s = Fold(*model, &state, StartInput(*next_seq, rs.vtime), &scratch);
    TrackStep(s.body);
    recs->emplace_back(rt::kStep, Encode(ToJson(s)));
    *next_seq += 2;
    effects->push_back(EffectsOf(s));
    return hrc::Status::Ok();
  }

  // The checkpoint (docs/events.md, "Checkpoint"): everything Open learns from the log
  // up to `seq` besides the model state, which is the snapshot of the same seq. Requests no
  // longer pending are dropped first, here and in memory alike, so that a resumed core
  // holds what an uninterrupted one would.
  json CheckpointJson(uint64_t seq) {
    std::map<std::string, json> live;
    for (const auto& p : state.pending) {
      auto q = requests_by_id.find(model::ToString(p.id));
      if (q != requests_by_id.end()) live.insert(*q);
    }
    requests_by_id.swap(live);
    json d = json::array();
    for (const auto& [s, rid] : dedup_order) {
      const DedupEntry& e = dedup.at(rid);
      d.push_back(json::array({rid, e.seq, e.accepted, e.reason, e.type, e.name, e.fingerprint}));
    }
    return {{"version", 1},
            {"seq", seq},
            {"run", run},
            {"run_start_seq", run_start_seq},
            {"run_model_hash", run_model_hash},
            {"run_vtime", run_vtime},
            {"last_input_seq", last_input_seq},
            {"last_vtime", last_vtime},
            {"counters", counters},
            {"paused", paused.load()},
            {"dedup", d},
            {"world_events", world_events},
            {"requests", requests_by_id}};
  }

  void MaybeSnapshot(bool force) {
    if (store->health().state != store::HealthState::kOk) return;  // state may be ahead
    bool due = force ||
               (cfg.snapshot_every_events > 0 && since_snapshot >= cfg.snapshot_every_events) ||
               (cfg.snapshot_every_seconds > 0 &&
                Clock::now() - last_snapshot >= std::chrono::seconds(cfg.snapshot_every_seconds));
    if (!due || store->last_seq() == 0) return;
    store::Snapshot snap;
    snap.key = SnapshotKey(model_hash);
    snap.seq = store->durable_seq();
    std::string h = model::StateHash(*model, state);
    for (size_t i = 0; i < 32 && 2 * i + 1 < h.size(); ++i) {
      snap.state_hash[i] = static_cast<uint8_t>(std::stoi(h.substr(2 * i, 2), nullptr, 16));
    }
    snap.bytes = model::EncodeState(*model, state);
    hrc::Status st = store->WriteSnapshot(snap);
    if (!st.ok()) spdlog::warn("core: snapshot at seq {} failed: {}", snap.seq, st.ToString());
    if (st.ok() && snap.seq == store->last_seq()) {
      store::Snapshot cp;
      cp.key = CheckpointKey();
      cp.seq = snap.seq;
      cp.state_hash = snap.state_hash;
      cp.bytes = Encode(CheckpointJson(snap.seq));
      st = store->WriteSnapshot(cp);
      if (!st.ok()) spdlog::warn("core: checkpoint at seq {} failed: {}", cp.seq, st.ToString());
    }
    since_snapshot = 0;
    last_snapshot = Clock::now();
  }

  // Moves queued items into `ready`. Speech completions only clear in-flight.
  void Drain() {
    std::lock_guard<std::mutex> lock(qmu);
    while (!queue.empty()) {
      ready.push_back(std::move(queue.front()));
      queue.pop_front();
    }
    qcv.notify_all();
  }

  // World protocol: when settled and nothing is ready, advance virtual time to the earliest
  // of every world's next time and the model's timers and deadlines, then let every world,
  // in the cell's order, propose what is due then (docs/architecture.md, "The world
  // protocol"). Returns false when there is nothing scheduled anywhere (idle).
  bool Advance() {
    std::optional<int64_t> t;
    for (const auto& w : worlds) {
      auto wt = host->NextTime(w);
      if (wt.ok() && wt->has_value() && (!t || **wt < *t)) t = **wt;
    }
    for (const auto& tm : state.timers) {
      if (!t || tm.fire_at_vtime_ns < *t) t = tm.fire_at_vtime_ns;
    }
    // Every pending request's deadline is a timer too: the model keeps it in the pending
    // entry (not in state.timers) and folds a timer_fired for the request id at or after it
    // as the request's timeout (docs/events.md, timer_fired). Without these, a request that
    // was never answered kept the cell idle for ever, and one answered late — a world's
    // motion.grasp at 355 s for a 339.5 s deadline — was taken as ok (issue 9, defect 12).
    // Once the model is in a final state nothing it still lists as pending can matter: its
    // deadline is not a reason to move the clock (a timer fired after the finish was folded
    // as an ignored step, and the run's last step no longer said finished).
    if (!state.finished) {
      for (const auto& p : state.pending) {
        if (!t || p.deadline_vtime_ns < *t) t = p.deadline_vtime_ns;
      }
    }
    // A streaming request waiting until a virtual time stops the clock there.
    if (const host::VTime w = host->NextWake(); w != host::kNoTime && (!t || w < *t)) t = w;
    if (!t) return false;
    int64_t target = std::max(*t, self->now_.load());
    if (cfg.realtime) {
      const int64_t scale = static_cast<int64_t>(std::max<uint64_t>(cfg.time_scale, 1));
      auto due = wall_start + std::chrono::nanoseconds((target - vtime_start) / scale);
      std::unique_lock<std::mutex> lock(qmu);
      qcv.wait_until(lock, due, [&] { return stopping || !queue.empty(); });
      if (stopping || !queue.empty()) return true;  // come back later
    }
    self->now_.store(target);
    idle_told = false;
    auto fire = [&](model::RequestId id) {
      Item it;
      it.input.type = rt::kTimerFired;
      it.input.source = "core";
      it.input.vtime = target;
      it.input.request = {id.seq, id.index};
      Enqueue(std::move(it), true);
    };
    for (const auto& tm : state.timers) {
      if (tm.fire_at_vtime_ns <= target) fire(tm.id);
    }
    if (!state.finished) {
      for (const auto& p : state.pending) {
        if (p.deadline_vtime_ns <= target) fire(p.id);
      }
    }
    // Each world's proposals at `target` are queued, not folded, until all have run; the
    // fold sorts them by (vtime, source, ...), so the call order does not reach the log.
    for (const auto& w : worlds) (void)host->Advance(w, target);
    // Then every plugin whose streaming wait is over hears the new time (hrc.clock/1), and
    // its request is in flight again until it answers or waits again.
    (void)host->AdvanceClock(target);
    return true;
  }
};

// ---------------------------------------------------------------------------
Core::Core(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) { impl_->self = this; }

Core::~Core() {
  if (impl_->server) impl_->server->Stop();
  impl_->host.reset();
}

Result<std::unique_ptr<Core>> Core::Open(const DaemonConfig& config, const CoreOptions& options) {
  auto impl = std::make_unique<Impl>();
  Impl& I = *impl;
  I.cfg = config;
  I.opts = options;
  auto m = model::LoadModelText(config.cell.model_text, config.cell.model_path,
                                std::filesystem::path(config.cell.model_path).parent_path());
  if (!m.ok()) return m.status();
  I.model = *m;
  for (const auto& in : model::ModelToJson(*I.model).value("inputs", json::array())) {
    if (in.value("kind", "") == "human_signal") I.human_signals.insert(in.value("name", ""));
  }
  // The model's own hash covers its tasks_file text: editing tasks.yaml is a new model.
  I.model_hash = model::SourceHash(*I.model);
  I.state = model::InitialState(*I.model);

  // Everything that can refuse the start is checked before the store creates anything on
  // disk (a refused start leaves no data dir behind): the model (above), the plugins — each
  // file, descriptor, ABI and route, without creating an instance — the world plugin and
  // the socket path.
  const host::HostOptions ho = HostOptionsOf(config);
  HRC_RETURN_IF_ERROR(ValidatePlugins(config).status());
  if (options.serve) {
    const std::filesystem::path sp(config.socket_path);
    std::error_code ec;
    if (config.socket_path.size() >= sizeof(sockaddr_un{}.sun_path)) {
      return InvalidArgument("socket.path " + config.socket_path + " is " +
                             std::to_string(config.socket_path.size()) +
                             " bytes; a Unix socket path must be under " +
                             std::to_string(sizeof(sockaddr_un{}.sun_path)) +
                             " bytes. Choose a shorter path");
    }
    // The default socket lives in the data dir, which the store creates.
    const bool in_data_dir = std::filesystem::absolute(sp.parent_path(), ec).lexically_normal() ==
                             std::filesystem::absolute(config.data_dir, ec).lexically_normal();
    if (sp.has_parent_path() && !in_data_dir &&
        !std::filesystem::is_directory(sp.parent_path(), ec)) {
      return InvalidArgument("socket.path " + config.socket_path + ": the directory " +
                             sp.parent_path().string() +
                             " does not exist; create it or choose another path");
    }
  }

  store::Options so;
  so.dir = config.data_dir;
  so.durability = config.durability == Durability::kAlways  ? store::Durability::kAlways
                  : config.durability == Durability::kBatch ? store::Durability::kBatch
                                                            : store::Durability::kNone;
  auto st = store::Store::Open(so);
  if (!st.ok()) return st.status().Prefixed("opening the log in " + config.data_dir);
  I.store = std::move(*st);
  if (!I.store->recovery().cut.empty()) spdlog::warn("store: {}", I.store->recovery().cut);

  std::unique_ptr<Core> core(new Core(std::move(impl)));
  Impl& C = *core->impl_;

  // The newest checkpoint (docs/events.md, "Checkpoint"): what the scan below learnt
  // from the log up to its seq, so that only the records after it are read.
  C.worlds = config.cell.world_plugins;
  std::optional<json> cp;
  {
    auto c = C.store->LatestSnapshot(CheckpointKey());
    if (c.ok() && c->has_value()) {
      json j = json::parse((*c)->bytes, nullptr, false);
      if (j.is_object() && j.value("version", 0) == 1 &&
          j.value("seq", uint64_t{0}) == (*c)->seq) {
        cp = std::move(j);
      } else {
        spdlog::warn("core: the checkpoint at seq {} does not decode; reading the whole log",
                     (*c)->seq);
      }
    }
  }

  // Scan the log (after the checkpoint): the last run start and the dedup table, O(1) per
  // record (a step record is decoded only when its input carried a request_id).
  std::optional<RunStart> last_rs;
  uint64_t scan_from = 1;
  if (cp) {
    try {
      const json& j = *cp;
      for (const auto& e : j.at("dedup")) {
        C.Remember(e.at(0).get<std::string>(),
                   {e.at(1).get<uint64_t>(), e.at(2).get<bool>(), e.at(3).get<std::string>(),
                    e.at(4).get<uint16_t>(), e.at(5).get<std::string>(),
                    e.at(6).get<std::string>()});
      }
      if (j.at("run").get<uint64_t>() > 0) {
        RunStart rs;
        rs.run = j.at("run").get<uint64_t>();
        rs.model_hash = j.at("run_model_hash").get<std::string>();
        rs.vtime = j.at("run_vtime").get<int64_t>();
        last_rs = rs;
        C.run_start_seq = j.at("run_start_seq").get<uint64_t>();
      }
      C.last_input_seq = j.at("last_input_seq").get<uint64_t>();
      C.last_vtime = j.at("last_vtime").get<int64_t>();
      scan_from = j.at("seq").get<uint64_t>() + 1;
    } catch (const json::exception& ex) {
      spdlog::warn("core: the checkpoint does not decode ({}); reading the whole log", ex.what());
      C.dedup.clear();
      C.dedup_order.clear();
      last_rs.reset();
      C.run_start_seq = C.last_input_seq = 0;
      C.last_vtime = 0;
      cp.reset();
    }
  }
  {
    auto rd = C.store->ReadFrom(scan_from);
    if (!rd.ok()) return rd.status();
    store::Record r;
    // The request_id of input last_input_seq when its outcome is its step record's.
    std::string outcome_of;
    while (true) {
      auto more = (*rd)->Next(&r);
      if (!more.ok()) return more.status();
      if (!*more) break;
      if (r.type == rt::kRunStart) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        auto rs = RunStartFromJson(*p, r.seq);
        if (!rs.ok()) return rs.status();
        last_rs = *rs;
        C.run_start_seq = r.seq;
        C.last_input_seq = r.seq;
        C.last_vtime = rs->vtime;
        outcome_of.clear();
      } else if (ClassOf(r.type) == RecordClass::kInput) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        auto e = InputFromJson(r.type, *p, r.seq);
        if (!e.ok()) return e.status();
        C.last_input_seq = r.seq;
        C.last_vtime = e->vtime;
        outcome_of.clear();
        if (!e->client_request_id.empty()) {
          // Controls carry their own outcome (args.ignored); other inputs take the
          // model's, from the step record that follows.
          const bool ctl = r.type == rt::kOperatorCommand;
          const bool ign = ctl && e->args.contains("ignored") && e->args["ignored"].is_string();
          C.Remember(e->client_request_id,
                     {r.seq, !ign, ign ? e->args["ignored"].get<std::string>() : "", r.type,
                      e->name, e->request_fingerprint});
          if (!ctl) outcome_of = e->client_request_id;
        }
      } else if (r.type == rt::kStep && r.seq == C.last_input_seq + 1 && !outcome_of.empty()) {
        auto p = Decode(r.payload, r.type, r.seq);
        auto d = C.dedup.find(outcome_of);
        if (p.ok() && p->value("ignored", false) && d != C.dedup.end() &&
            d->second.seq == C.last_input_seq) {
          d->second.accepted = false;
          d->second.reason = p->value("reason", "");
        }
        outcome_of.clear();
      }
    }
  }
  const int64_t last_vtime = C.last_vtime;
  core->now_.store(last_vtime);
  C.vtime_start = last_vtime;

  if (last_rs && last_rs->model_hash != C.model_hash && !options.new_run) {
    return FailedPrecondition(
        "the log in " + config.data_dir + " was recorded with model hash " +
        last_rs->model_hash + " (run " + std::to_string(last_rs->run) + ", seq " +
        std::to_string(C.run_start_seq) + ") but the cell configures " +
        config.cell.model_path + " with hash " + C.model_hash +
        "; to begin a new run with the configured model start `hrcd --new-run` (or "
        "call run.new / `hrcctl run new` on a daemon running the recorded model)");
  }
  if (last_rs) {
    C.run = last_rs->run;
    C.run_model_hash = last_rs->model_hash;
    C.run_vtime = last_rs->vtime;
  }

  // Fold the current run: from the checkpoint when it is in this run (with the snapshot of
  // its seq), else from the newest valid snapshot, else from its start.
  if (last_rs && !options.new_run) {
    uint64_t from = C.run_start_seq;       // the first record folded
    uint64_t read_from = C.run_start_seq;  // the first record read
    auto snap = C.store->LatestSnapshot(SnapshotKey(C.model_hash));
    const bool have_snap = snap.ok() && snap->has_value();
    if (cp && have_snap && (*snap)->seq + 1 == scan_from &&
        cp->value("run_start_seq", uint64_t{0}) == C.run_start_seq) {
      auto s = model::DecodeState(*C.model, (*snap)->bytes);
      if (s.ok()) {
        try {
          C.counters = (*cp).at("counters").get<std::map<std::string, uint64_t>>();
          C.paused = (*cp).at("paused").get<bool>();
          C.world_events = (*cp).at("world_events").get<std::vector<json>>();
          C.requests_by_id = (*cp).at("requests").get<std::map<std::string, json>>();
          C.state = *s;
          from = read_from = scan_from;
          spdlog::info("core: resuming from the checkpoint and snapshot at seq {}",
                       (*snap)->seq);
        } catch (const json::exception& ex) {
          spdlog::warn("core: the checkpoint's run state does not decode ({})", ex.what());
          C.counters.clear();
          C.paused = false;
          C.world_events.clear();
          C.requests_by_id.clear();
        }
      }
    }
    if (read_from == C.run_start_seq && have_snap && (*snap)->seq >= C.run_start_seq) {
      auto s = model::DecodeState(*C.model, (*snap)->bytes);
      if (s.ok()) {
        C.state = *s;
        from = (*snap)->seq + 1;
        spdlog::info("core: resuming from snapshot at seq {}", (*snap)->seq);
      }
    }
    auto rd = C.store->ReadFrom(read_from);
    if (!rd.ok()) return rd.status();
    store::Record r;
    std::optional<uint64_t> unstepped;  // an input whose step record was lost
    StepRecord last_step;
    while (true) {
      auto more = (*rd)->Next(&r);
      if (!more.ok()) return more.status();
      if (!*more) break;
      auto p = Decode(r.payload, r.type, r.seq);
      if (!p.ok()) return p.status();
      if (r.type == rt::kStep) {
        unstepped.reset();
        C.TrackStep(*p);
        continue;
      }
      const bool folds = r.type == rt::kRunStart || ClassOf(r.type) == RecordClass::kInput;
      if (!folds) continue;
      model::Input in;
      if (r.type == rt::kRunStart) {
        in = StartInput(r.seq, last_rs->vtime);
      } else {
        auto e = InputFromJson(r.type, *p, r.seq);
        if (!e.ok()) return e.status();
        in = ToModelInput(*e, r.seq);
        // Counters number a source's inputs within the run: continue after the log's.
        uint64_t& next_counter = C.counters[e->source];
        next_counter = std::max(next_counter, e->counter + 1);
        // The pause flag is the core's, not the model's: rebuilt from the log.
        if (r.type == rt::kOperatorCommand && (e->name == "pause" || e->name == "resume")) {
          C.paused = e->name == "pause";
        }
        C.TrackInput(*e, r.seq);
      }
      if (r.seq >= from) {
        last_step = Fold(*C.model, &C.state, in, &C.scratch);
        unstepped = r.seq;
      }
    }
    if (unstepped) {
      // The crash cut a batch between an input and its step record (a torn
      // tail): nothing of it was released, so write the step now and release
      // its effects below like any other.
      spdlog::warn("core: input {} has no step record (torn tail); writing it", *unstepped);
      C.TrackStep(last_step.body);
      auto first = C.AppendDurable({{rt::kStep, Encode(ToJson(last_step))}});
      if (!first.ok()) return first.status();
    }
  }

  // Plugins (checked above, before the store was opened).
  auto h = host::PluginHost::Create(ho, core.get());
  if (!h.ok()) return h.status().Prefixed("loading plugins");
  C.host = std::move(*h);
  C.worlds = config.cell.world_plugins;
  {
    auto ws = C.host->Worlds();
    for (const auto& w : C.worlds) {
      if (std::find(ws.begin(), ws.end(), w) == ws.end()) {
        return FailedPrecondition(config.cell.file + ": worlds: plugin '" + w +
                                  "' is not a loaded hrc.world/1 plugin (check plugin_dirs)");
      }
    }
  }

  {
    // No subscriber exists before the server starts (below): the first Publish need not
    // read the log to notify anyone (it read every record from seq 1 — the whole log again).
    std::lock_guard<std::mutex> lock(C.pmu);
    C.published_seq = C.store->last_seq();
  }
  if (!last_rs || options.new_run) {
    std::vector<std::pair<uint16_t, std::string>> recs;
    std::vector<Impl::Effects> effects;
    uint64_t next = C.store->last_seq() + 1;
    HRC_RETURN_IF_ERROR(C.NewRunRecords(&recs, &effects, &next));
    auto first = C.AppendDurable(recs);
    if (!first.ok()) return first.status();
    C.Publish(C.store->last_seq());
    for (auto& e : effects) C.Release(e);
  } else {
    C.Publish(C.store->last_seq());
    // Each world, in the cell's order, gets its own recorded events.
    for (const auto& w : C.worlds) (void)C.host->Resume(w, last_vtime, C.OwnEvents(w));
    // Re-issue what was in flight; the model's deadlines still hold.
    for (const auto& p : C.state.pending) {
      std::string id = model::ToString(p.id);
      auto q = C.requests_by_id.find(id);
      if (q == C.requests_by_id.end()) continue;
      StepRecord s;
      s.input_seq = p.id.seq;
      s.vtime = last_vtime;
      s.body = {{"requests", json::array({q->second})}};
      // The world learns the issue time from the original step record.
      auto rd = C.store->ReadFrom(p.id.seq + 1);
      if (rd.ok()) {
        store::Record r;
        auto more = (*rd)->Next(&r);
        if (more.ok() && *more && r.type == rt::kStep) {
          auto pj = Decode(r.payload, r.type, r.seq);
          if (pj.ok()) s.vtime = pj->value("vtime", last_vtime);
        }
      }
      Impl::Effects e = C.EffectsOf(s);
      e.say.clear();
      spdlog::info("core: re-issuing in-flight request {} {}", id, q->second.value("action", ""));
      C.Release(e);
    }
  }

  if (options.serve) {
    rpc::ServerOptions so2 = config.socket_options;  // every `socket:` limit and timeout
    so2.path = config.socket_path;
    so2.mode = config.socket_mode;
    for (auto u : config.control_uids) so2.allowed_uids.push_back(u);
    auto srv = rpc::Server::Start(so2, core.get());
    if (!srv.ok()) return srv.status().Prefixed("starting the socket server");
    C.server = std::move(*srv);
  }
  spdlog::info("core: run {} open at seq {}, vtime {} ns, model {}", C.run,
               C.store->last_seq(), core->now_.load(), C.model_hash.substr(0, 12));
  return core;
}

hrc::Status Core::Run() {
  Impl& C = *impl_;
  C.wall_start = Clock::now();
  C.vtime_start = now_.load();
  while (true) {
    {
      std::unique_lock<std::mutex> lock(C.qmu);
      if (C.stopping && C.queue.empty()) break;
    }
    C.Drain();
    if (C.ReadOnly()) {
      // Disk full: refuse what comes (settled or not: nothing is folded any more) and keep
      // serving reads until stopped.
      C.RefuseReadOnly();
      std::unique_lock<std::mutex> lock(C.qmu);
      C.qcv.wait_for(lock, std::chrono::milliseconds(200),
                     [&] { return !C.queue.empty() || C.stopping; });
      continue;
    }
    if (!C.ready.empty() && (C.worlds.empty() || C.Settled())) {
      HRC_RETURN_IF_ERROR(C.FoldReady());
      continue;
    }
    if (!C.ready.empty()) {
      // Not settled. Operator controls from the socket (pause, resume, abort, run.new) are
      // folded at once all the same: they come from outside the simulation, so their place
      // in the log is arbitrary anyway (replay folds the log as recorded), and an abort
      // must take effect while a plugin keeps a request unanswered (issue 9, defect 12).
      std::vector<Item> controls, rest;
      for (auto& it : C.ready) {
        (it.done && !it.control.empty() ? controls : rest).push_back(std::move(it));
      }
      if (!controls.empty()) {
        C.ready = std::move(controls);
        hrc::Status st = C.FoldReady();
        C.ready = std::move(rest);
        HRC_RETURN_IF_ERROR(st);
        continue;
      }
      C.ready = std::move(rest);
    }
    if (!C.ready.empty() || !C.Settled()) {
      std::unique_lock<std::mutex> lock(C.qmu);
      C.qcv.wait_for(lock, std::chrono::milliseconds(2), [&] { return !C.queue.empty(); });
      continue;
    }
    // Quiescent.
    bool stopping;
    {
      std::lock_guard<std::mutex> lock(C.qmu);
      stopping = C.stopping;
    }
    if (stopping) break;
    if (!C.paused && !C.worlds.empty() && C.Advance()) continue;
    if (!C.worlds.empty() && !C.idle_told) {
      C.idle_told = true;
      for (const auto& w : C.worlds) {
        (void)C.host->Deliver(w, {{"kind", "idle"}, {"vtime", now_.load()}});
      }
      continue;
    }
    std::unique_lock<std::mutex> lock(C.qmu);
    C.qcv.wait_for(lock, std::chrono::milliseconds(200),
                   [&] { return !C.queue.empty() || C.stopping; });
  }
  // Graceful shutdown: stop accepting, drain, sync, snapshot, close.
  if (C.server) C.server->Stop();
  C.Drain();
  if (!C.ready.empty()) HRC_RETURN_IF_ERROR(C.FoldReady());
  json sd = {{"reason", "signal"}, {"last_seq", C.store->last_seq()}, {"vtime", now_.load()},
             {"wall_ns", WallNs()}};
  auto first = C.AppendDurable({{rt::kShutdown, Encode(sd)}});
  if (!first.ok() && C.ReadOnly()) {
    spdlog::error("core: stopped read-only at seq {} without a shutdown record: {}",
                  C.store->durable_seq(), C.store->health().status.message());
    return hrc::Status::Ok();
  }
  if (!first.ok()) return first.status();
  C.Publish(C.store->last_seq());
  C.MaybeSnapshot(true);
  spdlog::info("core: stopped at seq {}", C.store->last_seq());
  return hrc::Status::Ok();
}

void Core::Stop() {
  std::lock_guard<std::mutex> lock(impl_->qmu);
  impl_->stopping = true;
  impl_->qcv.notify_all();
}

// --- HostSink -------------------------------------------------------------
void Core::OnProposal(host::Proposal p) {
  auto type = TypeFromName(p.event_type);
  if (!type || ClassOf(*type) != RecordClass::kInput || *type == rt::kActionResult ||
      *type == rt::kTimerFired) {
    host::Notice n;
    n.kind = host::NoticeKind::kRefused;
    n.plugin_id = p.source;
    n.message = "proposed '" + p.event_type +
                "', which is not a proposable input type (human_signal, observation, "
                "operator_command)";
    n.detail = {{"event_type", p.event_type}, {"payload", p.payload}};
    OnHostNotice(std::move(n));  // logged and recorded as a discard record
    return;
  }
  Item it;
  it.input.type = *type;
  it.input.source = p.source;
  it.input.vtime = p.vtime;
  it.input.name = p.payload.value("name", "");
  it.input.args = p.payload.contains("args") && p.payload["args"].is_object()
                      ? p.payload["args"]
                      : json::object();
  if (it.input.name.empty()) {
    host::Notice n;
    n.kind = host::NoticeKind::kMalformed;
    n.plugin_id = p.source;
    n.message = "proposed a " + p.event_type + " without a \"name\"";
    n.detail = {{"event_type", p.event_type}, {"payload", p.payload}};
    OnHostNotice(std::move(n));
    return;
  }
  if (const size_t bytes = InputBytes(it.input); bytes > kMaxPayload) {
    // Too big for the log once encoded: recorded as a discard record (the sizes and the
    // start of the payload), never appended (docs/events.md, "Limits").
    host::Notice n;
    n.kind = host::NoticeKind::kRefused;
    n.plugin_id = p.source;
    n.message = "proposed a " + p.event_type + " '" + it.input.name.substr(0, 256) +
                "' that encodes to " + std::to_string(bytes) + " bytes, above the log's " +
                std::to_string(kMaxPayload) + "-byte payload limit; it was not recorded";
    n.detail = {{"event_type", p.event_type},
                {"bytes", bytes},
                {"limit", kMaxPayload},
                {"payload", CutDetail(p.payload)}};
    OnHostNotice(std::move(n));
    return;
  }
  impl_->Enqueue(std::move(it), false);
}

void Core::OnCompletion(host::Completion c) {
  RequestId id{c.request.seq, c.request.index};
  const std::string error =
      c.result.is_object() && c.result.contains("error") && c.result["error"].is_string()
          ? c.result["error"].get<std::string>()
          : c.result.dump();
  // The request stops counting as in flight only once whatever it leaves to fold is queued:
  // in between, a world cell would look settled with its result not yet queued, and the
  // core would advance virtual time past it — fire its deadline, advance the worlds — so the
  // log would depend on thread timing (crusher_e2e_test saw it as a 100 s run instead of 91).
  auto done_in_flight = [this, id] {
    std::lock_guard<std::mutex> lock(impl_->qmu);
    impl_->nonworld_in_flight.erase(id);
    impl_->released_nonworld.erase(id);
    impl_->messages_in_flight.erase(id);
    impl_->released_messages.erase(id);
    impl_->qcv.notify_all();
  };
  bool message = false;
  {
    std::lock_guard<std::mutex> lock(impl_->qmu);
    message = impl_->messages_in_flight.count(id) + impl_->released_messages.count(id) > 0;
    if (c.deadline_expired) {
      // A streaming request past its deadline, ended by the host at this advance: the
      // model times it out by its own deadline timer (docs/plugins.md, "Streaming actions").
      impl_->nonworld_in_flight.erase(id);
      impl_->released_nonworld.erase(id);
      impl_->qcv.notify_all();
      return;
    }
    if (!message && impl_->expired.count(id) && c.by_host) {
      impl_->nonworld_in_flight.erase(id);
      impl_->released_nonworld.erase(id);
      impl_->qcv.notify_all();
      return;  // our own cancellation coming back
    }
    if (message && c.outcome == host::Outcome::kOk) {
      impl_->messages_in_flight.erase(id);
      impl_->released_messages.erase(id);
      impl_->nonworld_in_flight.erase(id);
      impl_->released_nonworld.erase(id);
      impl_->qcv.notify_all();
      return;  // a verbal message was said; the step record already has it
    }
  }
  if (message) {
    // A message that was not said: its result is not logged as an action_result (the model
    // ignores results for message ids), so the failure is a discard record of kind
    // "failed", and an error line (issue 9, defect 11).
    spdlog::error("plugin {}: {} for message {} failed: {}", c.source, c.action, id.ToString(),
                  error);
    Item it;
    it.kind = Item::kNotice;
    it.input.source = c.source;
    it.input.vtime = now_.load();
    it.notice = {{"kind", host::NoticeKindName(host::NoticeKind::kFailed)},
                 {"plugin", c.source},
                 {"request", id.ToString()},
                 {"message", "plugin '" + c.source + "' failed to say message " + id.ToString() +
                                 " (" + c.action + "): " + error},
                 {"detail", {{"action", c.action},
                             {"outcome", host::OutcomeName(c.outcome)},
                             {"result", c.result}}},
                 {"vtime", now_.load()}};
    impl_->Enqueue(std::move(it), false);
    done_in_flight();
    return;
  }
  if (c.outcome != host::Outcome::kOk) {
    // A world's failures are simulated answers (its script says so); any other is news.
    if (impl_->IsWorld(c.source) && !c.by_host) {
      spdlog::info("world {}: request {} {} answered {}: {}", c.source, id.ToString(), c.action,
                   host::OutcomeName(c.outcome), error);
    } else {
      spdlog::error("plugin {}: request {} {} {}: {}", c.source, id.ToString(), c.action,
                    c.outcome == host::Outcome::kTimeout ? "timed out" : "failed", error);
    }
  }
  Item it;
  it.input.type = rt::kActionResult;
  it.input.source = c.source;
  it.input.vtime = c.vtime;
  it.input.request = id;
  it.input.outcome = host::OutcomeName(c.outcome);
  it.input.result = c.result.is_object() ? c.result : json::object();
  if (const size_t bytes = InputBytes(it.input); bytes > kMaxPayload) {
    // Too big for the log once encoded: the request still ends, as a failure, and a discard
    // record keeps the sizes and the start of the result (docs/events.md, "Limits").
    const std::string why = "the result encodes to " + std::to_string(bytes) +
                            " bytes, above the log's " + std::to_string(kMaxPayload) +
                            "-byte payload limit";
    host::Notice n;
    n.kind = host::NoticeKind::kRefused;
    n.plugin_id = c.source;
    n.request = c.request;
    n.message = "plugin '" + c.source + "': request " + id.ToString() + " (" + c.action +
                "): " + why + "; recorded as a failure";
    n.detail = {{"action", c.action},
                {"outcome", host::OutcomeName(c.outcome)},
                {"bytes", bytes},
                {"limit", kMaxPayload},
                {"result", CutDetail(c.result)}};
    OnHostNotice(std::move(n));
    it.input.outcome = "failure";
    it.input.result = {{"error", why}, {"bytes", bytes}, {"limit", kMaxPayload}};
  }
  impl_->Enqueue(std::move(it), false);
  done_in_flight();
}

void Core::OnHostNotice(host::Notice n) {
  if (n.kind == host::NoticeKind::kLog) {
    // The host passes the ABI's numeric hrc_log_level (HRC_LOG_TRACE 0 .. HRC_LOG_ERROR 4).
    const json& lv = n.detail.contains("level") ? n.detail["level"] : json();
    const int64_t level = lv.is_number_integer() ? lv.get<int64_t>() : HRC_LOG_INFO;
    switch (level) {
      case HRC_LOG_TRACE: spdlog::trace("[{}] {}", n.plugin_id, n.message); break;
      case HRC_LOG_DEBUG: spdlog::debug("[{}] {}", n.plugin_id, n.message); break;
      case HRC_LOG_WARN: spdlog::warn("[{}] {}", n.plugin_id, n.message); break;
      case HRC_LOG_ERROR: spdlog::error("[{}] {}", n.plugin_id, n.message); break;
      default: spdlog::info("[{}] {}", n.plugin_id, n.message); break;
    }
    return;
  }
  if (n.kind == host::NoticeKind::kLoaded) return;  // in the run start
  if (n.kind == host::NoticeKind::kHang && n.request) {
    // The watchdog gave up on an accepted request: stop waiting for it when settling, so
    // virtual time moves and the model's deadline for it fires (issue 9, defect 12).
    RequestId id{n.request->seq, n.request->index};
    std::lock_guard<std::mutex> lock(impl_->qmu);
    if (impl_->nonworld_in_flight.erase(id)) impl_->released_nonworld.insert(id);
    if (impl_->messages_in_flight.erase(id)) impl_->released_messages.insert(id);
    impl_->qcv.notify_all();
  }
  spdlog::warn("host: {} {}", host::NoticeKindName(n.kind), n.message);
  Item it;
  it.kind = Item::kNotice;
  it.input.source = n.plugin_id;
  it.input.vtime = now_.load();
  it.notice = {{"kind", host::NoticeKindName(n.kind)}, {"plugin", n.plugin_id},
               {"message", n.message}, {"detail", n.detail}, {"vtime", now_.load()}};
  if (n.request) it.notice["request"] = n.request->ToString();
  impl_->Enqueue(std::move(it), false);
}

// --- Backend --------------------------------------------------------------
Result<json> Core::Status() {
  Impl& C = *impl_;
  json j;
  j["run"] = {{"id", C.store->log_id().Hex() + "/" + std::to_string(C.run)},
              {"number", C.run},
              {"started_seq", C.run_start_seq},
              {"model_hash", C.model_hash},
              {"cell", C.cfg.cell.name}};
  std::error_code ec;
  j["data_dir"] = std::filesystem::absolute(C.cfg.data_dir, ec).string();
  j["durable_seq"] = C.store->durable_seq();
  {
    std::lock_guard<std::mutex> lock(C.qmu);
    j["queue_depth"] = C.queue.size();
    // What the core waits for before it folds (a world cell), and what the watchdog let go
    // of (hangs: still unanswered, no longer waited for). Per plugin: plugins[].in_flight.
    j["in_flight"] = {{"requests", C.nonworld_in_flight.size()},
                      {"messages", C.messages_in_flight.size()},
                      {"released", C.released_nonworld.size() + C.released_messages.size()},
                      {"starts", C.host ? C.host->starts_in_flight() : 0}};
  }
  std::vector<double> v;
  {
    std::lock_guard<std::mutex> lock(C.pmu);
    v = C.sync_us;
  }
  std::sort(v.begin(), v.end());
  auto pct = [&](double q) { return v.empty() ? 0.0 : v[std::min(v.size() - 1, size_t(q * v.size()))]; };
  j["fsync_latency_us"] = {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", v.empty() ? 0.0 : v.back()}};
  json plugins = json::array();
  for (const auto& p : C.host->List()) plugins.push_back(p.ToJson());
  j["plugins"] = plugins;
  auto h = C.store->health();
  j["degraded"] = h.state == store::HealthState::kOk ? json(nullptr)
                  : h.state == store::HealthState::kReadOnly
                      ? json("read-only: " + h.status.message())
                      : json("failed: " + h.status.message());
  j["vtime_ns"] = now_.load();
  j["finished"] = finished_.load();
  j["paused"] = C.paused.load();
  return j;
}

Result<rpc::JsonText> Core::StateGet() {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  if (!impl_->published) return Unavailable("no state published yet");
  return impl_->published;
}

Result<rpc::JsonText> Core::StateAt(uint64_t seq) {
  uint64_t durable = impl_->store->durable_seq();
  if (seq > durable) {
    return NotFound("seq " + std::to_string(seq) + " is past the durable end " +
                    std::to_string(durable));
  }
  auto rd = impl_->store->ReadFrom(1);
  if (!rd.ok()) return rd.status();
  store::Reader* r = rd->get();
  if (seq == 0) {
    // Before any record: the initial state of the model the log's first run recorded
    // (docs/protocol.md, "state.at").
    store::Record first;
    auto more = r->Next(&first);
    if (!more.ok()) return more.status();
    if (!*more || first.type != rt::kRunStart) {
      return NotFound("state.at seq 0: the log does not begin with a run_start record, so it "
                      "names no model to take the initial state of");
    }
    auto p = Decode(first.payload, first.type, first.seq);
    if (!p.ok()) return p.status();
    auto rs = RunStartFromJson(*p, first.seq);
    if (!rs.ok()) return rs.status();
    std::shared_ptr<const model::Model> m = impl_->model;
    if (rs->model_hash != impl_->model_hash) {
      auto lm = model::LoadModelText(
          rs->model_text, "run_start@1", "",
          rs->tasks_text.empty() ? std::nullopt : std::optional<std::string>(rs->tasks_text));
      if (!lm.ok()) return lm.status().Prefixed("seq 1: the recorded model does not load");
      m = *lm;
    }
    return rpc::MakeJsonText(StateJson(*m, model::InitialState(*m), 0));
  }
  ReplayOptions o;
  o.until = seq;
  auto rep = Replay([r](store::Record* rec) { return r->Next(rec); }, o);
  if (!rep.ok()) return rep.status();
  if (rep->state.is_null()) {
    return NotFound("state.at seq " + std::to_string(seq) +
                    ": no run_start at or before it, so no model to fold with");
  }
  return rpc::MakeJsonText(rep->state);
}

Result<std::vector<rpc::Event>> Core::EventsRange(uint64_t from, uint64_t to, uint64_t limit) {
  std::vector<rpc::Event> out;
  uint64_t durable = impl_->store->durable_seq();
  if (from == 0) from = 1;
  if (from > durable) return out;
  auto rd = impl_->store->ReadFrom(from);
  if (!rd.ok()) return rd.status();
  store::Record r;
  while (out.size() < limit) {
    auto more = (*rd)->Next(&r);
    if (!more.ok()) return more.status();
    if (!*more || r.seq > to) break;
    out.push_back({r.seq, rpc::MakeJsonText(EventJson(r))});
  }
  return out;
}

Result<rpc::JsonText> Core::ModelGet(ModelFormat format) {
  const Impl& C = *impl_;
  json j;
  if (format == ModelFormat::kDot) {
    j = {{"format", "dot"}, {"text", model::ToDot(*C.model)}};
  } else {
    j = {{"format", "json"}, {"model", model::ModelToJson(*C.model)}};
  }
  j["hash"] = C.model_hash;
  j["name"] = model::Summarize(*C.model).name;
  return rpc::MakeJsonText(j);
}

Result<rpc::JsonText> Core::PluginsList() {
  json a = json::array();
  for (const auto& p : impl_->host->List()) a.push_back(p.ToJson());
  return rpc::MakeJsonText(json{{"plugins", a}});
}

Result<rpc::Subscription> Core::Subscribe(std::shared_ptr<rpc::EventSink> sink) {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  rpc::Subscription s;
  s.id = impl_->next_sub++;
  s.after_seq = impl_->published_seq;
  impl_->subs[s.id] = std::move(sink);
  return s;
}

void Core::Unsubscribe(rpc::SubscriptionId id) {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  impl_->subs.erase(id);
}

void Core::Control(rpc::ControlRequest req, rpc::ControlDone done) {
  Item it;
  it.input.source = "socket";
  it.input.vtime = now_.load();
  it.input.client_request_id = req.request_id.value_or("");
  if (!it.input.client_request_id.empty()) {
    // What the request_id is for, in the log itself (docs/events.md "request_fingerprint").
    json params = req.params.is_object() ? req.params : json::object();
    if (req.method == rpc::Method::kHumanSignal && !params.contains("args")) {
      params["args"] = json::object();
    }
    it.input.request_fingerprint = Fingerprint(std::string(rpc::MethodName(req.method)), params);
  }
  it.done = std::move(done);
  switch (req.method) {
    case rpc::Method::kHumanSignal:
      it.input.type = rt::kHumanSignal;
      it.input.name = req.params.value("name", "");
      if (!impl_->human_signals.count(it.input.name)) {
        std::string declared;
        for (const auto& n : impl_->human_signals) declared += (declared.empty() ? "" : ", ") + n;
        (*it.done)(InvalidArgument("human.signal: the model declares no human signal '" +
                                   it.input.name + "' (declared: " +
                                   (declared.empty() ? "none" : declared) +
                                   "); nothing was appended"));
        return;
      }
      it.input.args = req.params.contains("args") && req.params["args"].is_object()
                          ? req.params["args"]
                          : json::object();
      break;
    case rpc::Method::kCellPause: it.control = "pause"; break;
    case rpc::Method::kCellResume: it.control = "resume"; break;
    case rpc::Method::kCellAbort: it.control = "abort"; break;
    case rpc::Method::kRunNew: it.control = "run.new"; break;
    default:
      (*it.done)(InvalidArgument("not a control method"));
      return;
  }
  if (!it.control.empty()) {
    it.input.type = rt::kOperatorCommand;
    it.input.name = it.control;
    it.input.args = req.params.is_object() ? req.params : json::object();
    it.input.args["uid"] = static_cast<int64_t>(req.peer.uid);
  }
  if (const size_t bytes = InputBytes(it.input); bytes > kMaxPayload) {
    // Measured after canonical encoding: a line under the socket's limit can grow (1e15
    // is written 1000000000000000.0). Refused here, nothing appended (docs/protocol.md).
    (*it.done)(InvalidArgument(MethodOf(it.input.type, it.input.name) +
                               ": the input encodes to " + std::to_string(bytes) +
                               " bytes, above the log's " + std::to_string(kMaxPayload) +
                               "-byte payload limit (max_payload_bytes); nothing was appended. "
                               "Send smaller args"));
    return;
  }
  impl_->Enqueue(std::move(it), false);
}

}  // namespace hrc::core
