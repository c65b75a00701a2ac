// daemon/core/core.cc — the core loop: see core.h and DESIGN.md "The core loop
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

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <tuple>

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
  std::string world;  // world plugin id, "" if none
  uint64_t run = 0;
  uint64_t run_start_seq = 0;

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

  // core-thread only
  std::vector<Item> ready;
  std::map<std::string, json> dedup;  // client_request_id -> {seq, outcome, reason}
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

  bool Settled() {
    std::lock_guard<std::mutex> lock(qmu);
    return messages_in_flight.empty() && nonworld_in_flight.empty() &&
           (host == nullptr || host->starts_in_flight() == 0);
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
    json step_record;  // delivered to the world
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
    if (!world.empty()) (void)host->Deliver(world, e.step_record);
    for (const auto& id : e.cancel) Cancel(id, host::Outcome::kFailure, "cancelled by the model");
    for (auto& a : e.dispatch) {
      bool to_world = false;
      auto route = host->Route(a.action);
      if (route.ok()) to_world = *route == world;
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
  hrc::Status FoldReady() {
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
    std::vector<std::pair<rpc::ControlDone, json>> dup_answers;
    uint64_t next_seq = store->last_seq() + 1;
    for (auto& it : ready) {
      if (it.kind == Item::kNotice) {
        recs.emplace_back(rt::kDiscard, Encode(it.notice));
        ++next_seq;
        continue;
      }
      InputEvent& in = it.input;
      if (!in.client_request_id.empty()) {
        auto d = dedup.find(in.client_request_id);
        if (d != dedup.end()) {
          if (it.done) dup_answers.emplace_back(std::move(*it.done), d->second);
          continue;
        }
      }
      if (it.control == "run.new") {
        hrc::Status st = NewRunRecords(&recs, &effects, &next_seq);
        if (!st.ok()) {
          if (it.done) (*it.done)(st);
          continue;
        }
      }
      const uint64_t seq = next_seq;
      std::string control_ignored;  // a pause of a paused cell, a resume of a running one
      if (it.control == "pause" || it.control == "resume") {
        const bool want = it.control == "pause";
        if (paused == want) {
          control_ignored = want ? "the cell is already paused" : "the cell is not paused";
          in.args["ignored"] = control_ignored;  // so a restart answers a retry the same
        }
        paused = want;
      }
      recs.emplace_back(in.type, Encode(ToJson(in)));
      StepRecord s = Fold(*model, &state, ToModelInput(in, seq), &scratch);
      recs.emplace_back(rt::kStep, Encode(ToJson(s)));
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
        dedup[in.client_request_id] = {
            {"seq", seq},
            {"outcome", e.reply.outcome == rpc::ControlReply::Outcome::kAccepted ? "accepted"
                                                                               : "ignored"},
            {"reason", e.reply.reason}};
      }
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
      if (!first.ok()) return first.status();
      Publish(store->last_seq());
    }
    for (auto& e : effects) Release(e);
    for (auto& [done, ans] : dup_answers) {
      rpc::ControlReply r;
      r.seq = ans["seq"].get<uint64_t>();
      r.outcome = ans["outcome"] == "accepted" ? rpc::ControlReply::Outcome::kAccepted
                                               : rpc::ControlReply::Outcome::kIgnored;
      r.reason = ans["reason"].get<std::string>();
      done(r);
    }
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
    recs->emplace_back(rt::kRunStart, Encode(ToJson(rs)));
    state = model::InitialState(*model);
    StepRecord s = Fold(*model, &state, StartInput(*next_seq, rs.vtime), &scratch);
    recs->emplace_back(rt::kStep, Encode(ToJson(s)));
    *next_seq += 2;
    effects->push_back(EffectsOf(s));
    return hrc::Status::Ok();
  }

  void MaybeSnapshot(bool force) {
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

  // World protocol: when settled and nothing is ready, advance virtual time.
  // Returns false when there is nothing scheduled anywhere (idle).
  bool Advance() {
    std::optional<int64_t> t;
    if (!world.empty()) {
      auto wt = host->NextTime(world);
      if (wt.ok() && wt->has_value()) t = **wt;
    }
    for (const auto& tm : state.timers) {
      if (!t || tm.fire_at_vtime_ns < *t) t = tm.fire_at_vtime_ns;
    }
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
    for (const auto& tm : state.timers) {
      if (tm.fire_at_vtime_ns <= target) {
        Item it;
        it.input.type = rt::kTimerFired;
        it.input.source = "core";
        it.input.vtime = target;
        it.input.request = {tm.id.seq, tm.id.index};
        Enqueue(std::move(it), true);
      }
    }
    if (!world.empty()) (void)host->Advance(world, target);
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

  // Scan the log: the last run start, dedup table, this run's world events.
  std::optional<RunStart> last_rs;
  uint64_t last_input_seq = 0;
  int64_t last_vtime = 0;
  {
    auto rd = C.store->ReadFrom(1);
    if (!rd.ok()) return rd.status();
    store::Record r;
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
        last_input_seq = r.seq;
        last_vtime = rs->vtime;
      } else if (ClassOf(r.type) == RecordClass::kInput) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        auto e = InputFromJson(r.type, *p, r.seq);
        if (!e.ok()) return e.status();
        last_input_seq = r.seq;
        last_vtime = e->vtime;
        if (!e->client_request_id.empty()) {
          // Controls carry their own outcome (args.ignored); other inputs take the
          // model's, from the step record below.
          const bool ctl = r.type == rt::kOperatorCommand;
          const bool ign = ctl && e->args.contains("ignored") && e->args["ignored"].is_string();
          C.dedup[e->client_request_id] = {
              {"seq", r.seq}, {"outcome", ign ? "ignored" : "accepted"},
              {"reason", ign ? e->args["ignored"].get<std::string>() : ""}, {"control", ctl}};
        }
      } else if (r.type == rt::kStep && r.seq == last_input_seq + 1 && last_input_seq > 0) {
        // the outcome of the dedup entry, if the input had a client id
        auto p = Decode(r.payload, r.type, r.seq);
        if (p.ok() && p->value("ignored", false)) {
          for (auto& [k, v] : C.dedup) {
            if (v["seq"] == last_input_seq && !v.value("control", false)) {
              v["outcome"] = "ignored";
              v["reason"] = p->value("reason", "");
            }
          }
        }
      }
    }
  }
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
  if (last_rs) C.run = last_rs->run;

  // Fold the current run: from the newest valid snapshot, else its start.
  std::vector<json> world_events;
  std::map<std::string, json> requests_by_id;  // "seq.index" -> request json (this run)
  if (last_rs && !options.new_run) {
    uint64_t from = C.run_start_seq;
    auto snap = C.store->LatestSnapshot(SnapshotKey(C.model_hash));
    if (snap.ok() && snap->has_value() && (*snap)->seq >= C.run_start_seq) {
      auto s = model::DecodeState(*C.model, (*snap)->bytes);
      if (s.ok()) {
        C.state = *s;
        from = (*snap)->seq + 1;
        spdlog::info("core: resuming from snapshot at seq {}", (*snap)->seq);
      }
    }
    auto rd = C.store->ReadFrom(C.run_start_seq);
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
        if (p->contains("requests")) {
          for (const auto& q : (*p)["requests"]) requests_by_id[q.value("id", "")] = q;
        }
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
        if (e->source == C.cfg.cell.world_plugin && !C.cfg.cell.world_plugin.empty()) {
          json w = {{"type", std::string(TypeName(r.type))}, {"vtime", e->vtime},
                    {"name", e->name}, {"args", e->args}};
          if (r.type == rt::kActionResult) {
            std::string id = e->request.ToString();
            w["request"] = id;
            w["outcome"] = e->outcome;
            auto q = requests_by_id.find(id);
            if (q != requests_by_id.end()) {
              w["action"] = q->second.value("action", "");
              w["args"] = q->second.contains("args") ? q->second["args"] : json::object();
            }
          }
          world_events.push_back(w);
        }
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
      if (last_step.body.contains("requests")) {
        for (const auto& q : last_step.body["requests"]) requests_by_id[q.value("id", "")] = q;
      }
      auto first = C.AppendDurable({{rt::kStep, Encode(ToJson(last_step))}});
      if (!first.ok()) return first.status();
    }
  }

  // Plugins.
  host::HostOptions ho;
  for (const auto& d : config.plugin_dirs) ho.plugin_dirs.emplace_back(d);
  ho.plugin_config = config.cell.plugin_config;
  for (const auto& r : config.cell.routes) {
    std::string m2 = r.match;
    if (!m2.empty() && m2.back() == '*') m2.pop_back();
    ho.routes[m2] = r.plugin;
  }
  ho.hang_timeout = std::chrono::milliseconds(config.watchdog_hang_ms);
  ho.max_hangs = static_cast<int>(config.watchdog_max_hangs);
  auto h = host::PluginHost::Create(ho, core.get());
  if (!h.ok()) return h.status().Prefixed("loading plugins");
  C.host = std::move(*h);
  C.world = config.cell.world_plugin;
  if (!C.world.empty()) {
    auto ws = C.host->Worlds();
    if (std::find(ws.begin(), ws.end(), C.world) == ws.end()) {
      return FailedPrecondition(config.cell.file + ": world: plugin '" + C.world +
                                "' is not a loaded hrc.world/1 plugin (check plugin_dirs)");
    }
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
    if (!C.world.empty()) (void)C.host->Resume(C.world, last_vtime, json(world_events));
    // Re-issue what was in flight; the model's deadlines still hold.
    for (const auto& p : C.state.pending) {
      std::string id = model::ToString(p.id);
      auto q = requests_by_id.find(id);
      if (q == requests_by_id.end()) continue;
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
    rpc::ServerOptions so2;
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
    if (!C.ready.empty() && (C.world.empty() || C.Settled())) {
      HRC_RETURN_IF_ERROR(C.FoldReady());
      continue;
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
    if (!C.paused && !C.world.empty() && C.Advance()) continue;
    if (!C.world.empty() && !C.idle_told) {
      C.idle_told = true;
      (void)C.host->Deliver(C.world, {{"kind", "idle"}, {"vtime", now_.load()}});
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
  impl_->Enqueue(std::move(it), false);
}

void Core::OnCompletion(host::Completion c) {
  RequestId id{c.request.seq, c.request.index};
  {
    std::lock_guard<std::mutex> lock(impl_->qmu);
    impl_->nonworld_in_flight.erase(id);
    if (impl_->messages_in_flight.erase(id) > 0) {
      impl_->qcv.notify_all();
      return;  // a verbal message was said; the step record already has it
    }
    if (impl_->expired.count(id) && c.by_host) {
      impl_->qcv.notify_all();
      return;  // our own cancellation coming back
    }
  }
  Item it;
  it.input.type = rt::kActionResult;
  it.input.source = c.source;
  it.input.vtime = c.vtime;
  it.input.request = id;
  it.input.outcome = host::OutcomeName(c.outcome);
  it.input.result = c.result.is_object() ? c.result : json::object();
  impl_->Enqueue(std::move(it), false);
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
  ReplayOptions o;
  o.until = seq;
  auto rep = Replay([r](store::Record* rec) { return r->Next(rec); }, o);
  if (!rep.ok()) return rep.status();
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
  impl_->Enqueue(std::move(it), false);
}

}  // namespace hrc::core
