// daemon/core/core_world.cc — what the plugin host brings the core (host::HostSink: proposals,
// completions, notices), when a world cell is settled, the advance of virtual time and the
// worlds' own events a restart gives back (docs/architecture.md, "The world protocol").
#include <spdlog/spdlog.h>

#include <algorithm>

#include "daemon/core/core.h"
#include "daemon/core/core_internal.h"

namespace hrc::core {

// Records an input folded at `seq` for a restart: its time, and for a world's own
// inputs (its proposals, and the results of the requests routed to it, which it answers
// itself) the event its Resume replays (an action result names its request).
void Core::Impl::TrackInput(const InputEvent& e, uint64_t seq) {
  last_input_seq = seq;
  last_vtime = e.vtime;
  if (!IsWorld(e.source)) return;
  json w = {{"type", std::string(TypeName(e.type))},
            {"vtime", e.vtime},
            {"name", e.name},
            {"args", e.args},
            {"source", e.source}};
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
void Core::Impl::TrackStep(const json& body) {
  auto r = body.find("requests");
  if (r == body.end() || !r->is_array()) return;
  for (const auto& q : *r) requests_by_id[q.value("id", "")] = q;
}

void Core::Impl::Track(const InputEvent& in, uint64_t seq, const StepRecord& s) {
  TrackInput(in, seq);
  TrackStep(s.body);
}

// The events of world `w` in world_events, as its Resume takes them (without "source"; an
// entry without one, from a checkpoint of a one-world core, is the first world's).
json Core::Impl::OwnEvents(const std::string& w) const {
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

// A request that waits on the world (hrc.streaming/1) is not waited for: it is answered
// at a later advance of virtual time (docs/plugins.md, "Streaming actions").
bool Core::Impl::Settled() {
  // In virtual time a camera frame holds the clock until every subscriber has taken and
  // released it (docs/plugins.md, "Frames"); under --realtime frames never hold it.
  if (host != nullptr && !cfg.realtime && host->frames().Outstanding() != 0) return false;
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

void Core::Impl::FlushFrameDrops(bool force) {
  if (host == nullptr) return;
  const auto now = Clock::now();
  if (!force && cfg.realtime && now - last_frames_flush < std::chrono::seconds(1)) return;
  last_frames_flush = now;
  (void)host->FlushFrameDrops();  // a kFramesDropped notice: OnHostNotice records it
}

// World protocol: when settled and nothing is ready, advance virtual time to the earliest
// of every world's next time and the model's timers and deadlines, then let every world,
// in the cell's order, propose what is due then (docs/architecture.md, "The world
// protocol"). Returns false when there is nothing scheduled anywhere (idle).
bool Core::Impl::Advance() {
  // Settled: in lockstep every frame published so far is written or left out by the frame
  // recorder, so a stop it reports is logged here, at the same place in every run.
  if (TakeFrameNotices(false)) return true;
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
  (void)host->AdvanceWorlds(worlds, target);
  // Subscribers offering hrc.frames-sink/1 hear of the frames the worlds just published.
  (void)host->NotifyFrames();
  // Then every plugin whose streaming wait is over hears the new time (hrc.clock/1), and
  // its request is in flight again until it answers or waits again.
  (void)host->AdvanceClock(target);
  return true;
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
  it.input.args = p.payload.contains("args") && p.payload["args"].is_object() ? p.payload["args"]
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
    it.notice = {
        {"kind", host::NoticeKindName(host::NoticeKind::kFailed)},
        {"plugin", c.source},
        {"request", id.ToString()},
        {"message", "plugin '" + c.source + "' failed to say message " + id.ToString() + " (" +
                        c.action + "): " + error},
        {"detail",
         {{"action", c.action}, {"outcome", host::OutcomeName(c.outcome)}, {"result", c.result}}},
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
      case HRC_LOG_TRACE:
        spdlog::trace("[{}] {}", n.plugin_id, n.message);
        break;
      case HRC_LOG_DEBUG:
        spdlog::debug("[{}] {}", n.plugin_id, n.message);
        break;
      case HRC_LOG_WARN:
        spdlog::warn("[{}] {}", n.plugin_id, n.message);
        break;
      case HRC_LOG_ERROR:
        spdlog::error("[{}] {}", n.plugin_id, n.message);
        break;
      default:
        spdlog::info("[{}] {}", n.plugin_id, n.message);
        break;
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
  it.notice = {{"kind", host::NoticeKindName(n.kind)},
               {"plugin", n.plugin_id},
               {"message", n.message},
               {"detail", n.detail},
               {"vtime", now_.load()}};
  if (n.request) it.notice["request"] = n.request->ToString();
  impl_->Enqueue(std::move(it), false);
}

}  // namespace hrc::core
