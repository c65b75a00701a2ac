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

#include <algorithm>
#include <chrono>
#include <tuple>

#include "daemon/core/core_internal.h"
#include "store/scan.h"

namespace hrc::core {

void Core::Impl::Enqueue(Item it, bool from_core_thread) {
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
                    {"message",
                     "the core's queue stayed full past propose_deadline_ms; "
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

// Appends records; returns the seq of the first. Waits until durable.
Result<uint64_t> Core::Impl::AppendDurable(
    const std::vector<std::pair<uint16_t, std::string>>& recs) {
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
  if (sync_us.size() < 1024)
    sync_us.push_back(us);
  else
    sync_us[sync_pos++ % 1024] = us;
  return first;
}

void Core::Impl::Publish(uint64_t upto) {
  json sj = StateJson(*model, state, upto);
  auto text = rpc::MakeJsonText(sj);
  std::vector<rpc::Event> events;
  uint64_t from;
  {
    std::lock_guard<std::mutex> lock(pmu);
    from = published_seq + 1;
  }
  if (from <= upto) {
    // A read error ends the list: the subscribers are notified of what was read.
    (void)store::ForEachRecord(*store, from, [&](const store::Record& r) {
      if (r.seq > upto) return false;
      events.push_back({r.seq, rpc::MakeJsonText(EventJson(r))});
      return true;
    });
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

Core::Impl::Effects Core::Impl::EffectsOf(const StepRecord& s) {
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

void Core::Impl::Release(Effects& e) {
  // Every world hears the step before its requests are dispatched, in the cell's order.
  if (!worlds.empty()) (void)host->DeliverWorlds(worlds, e.step_record);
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
      spdlog::error("core: dispatch of {} {} failed: {}", id.ToString(), a.action, st.ToString());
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

void Core::Impl::Cancel(RequestId id, host::Outcome o, const std::string& why) {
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
bool Core::Impl::ReadOnly() const { return store->health().state == store::HealthState::kReadOnly; }

hrc::Status Core::Impl::ReadOnlyError() const {
  return Unavailable("the disk is full: the log is read-only and appends are refused (" +
                     store->health().status.message() +
                     "); nothing was appended; free space and restart hrcd");
}

void Core::Impl::RefuseReadOnly() {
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

hrc::Status Core::Impl::FoldReady() {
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
                           result ? i.input.request.seq : 0, result ? i.input.request.index : 0u,
                           i.arrival);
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
    const std::string why = std::string("the ") + what + " encodes to " + std::to_string(bytes) +
                            " bytes, above the log's " + std::to_string(kMaxPayload) +
                            "-byte payload limit";
    spdlog::error("core: refusing a {} from {}: {}", TypeName(it.input.type), it.input.source, why);
    if (it.done) {
      (*it.done)(InvalidArgument(MethodOf(it.input.type, it.input.name) + ": " + why +
                                 "; nothing was appended"));
      it.done.reset();
      return;
    }
    json n = {{"kind", "refused"},
              {"plugin", it.input.source},
              {"message", why + "; this input was not recorded"},
              {"bytes", bytes},
              {"limit", kMaxPayload},
              {"detail", CutDetail(ToJson(it.input))},
              {"vtime", it.input.vtime}};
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
      Remember(in.client_request_id, {seq, e.reply.outcome == rpc::ControlReply::Outcome::kAccepted,
                                      e.reply.reason, in.type, in.name, in.request_fingerprint});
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

// Moves queued items into `ready`. Speech completions only clear in-flight.
void Core::Impl::Drain() {
  std::lock_guard<std::mutex> lock(qmu);
  while (!queue.empty()) {
    ready.push_back(std::move(queue.front()));
    queue.pop_front();
  }
  qcv.notify_all();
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
    C.FlushFrameDrops(false);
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
      (void)C.host->DeliverWorlds(C.worlds, {{"kind", "idle"}, {"vtime", now_.load()}});
      continue;
    }
    std::unique_lock<std::mutex> lock(C.qmu);
    C.qcv.wait_for(lock, std::chrono::milliseconds(200),
                   [&] { return !C.queue.empty() || C.stopping; });
  }
  // Graceful shutdown: stop accepting, drain, sync, snapshot, close.
  if (C.server) C.server->Stop();
  C.FlushFrameDrops(true);
  (void)C.TakeFrameNotices(true);
  C.Drain();
  if (!C.ready.empty()) HRC_RETURN_IF_ERROR(C.FoldReady());
  json sd = {{"reason", "signal"},
             {"last_seq", C.store->last_seq()},
             {"vtime", now_.load()},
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

}  // namespace hrc::core
