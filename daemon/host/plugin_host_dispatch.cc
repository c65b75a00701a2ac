// daemon/host/plugin_host_dispatch.cc — dispatch of action requests on the bounded worker
// pool, the request table (completions, cancellation, deadlines) and the wall-clock
// watchdog (docs/plugins.md, "The watchdog"). Contracts: plugin_host.h and hrc/plugin.h.
#include <algorithm>
#include <mutex>

#include "daemon/host/plugin_host.h"
#include "daemon/host/plugin_host_internal.h"

namespace hrc::host {

// --- Dispatch and the request table -----------------------------------------------------

void PluginHost::Impl::ExpireLocked(RequestId id) {
  pending_.erase(id);
  if (expired_.insert(id).second) {
    expired_order_.push_back(id);
    while (expired_order_.size() > options_.expired_memory) {
      expired_.erase(expired_order_.front());
      expired_order_.pop_front();
    }
  }
}

Status PluginHost::Impl::Dispatch(ActionRequest request) {
  Result<size_t> idx = RouteIndex(request.action);
  if (!idx.ok()) return idx.status().Prefixed("request " + request.id.ToString());
  Loaded& p = *plugins_[*idx];
  std::string args = request.args.is_null() ? "{}" : request.args.dump();
  std::optional<Completion> refused;
  {
    std::lock_guard<std::mutex> l(mu_);
    if (stopping_) return Unavailable("plugin host is shutting down");
    if (pending_.count(request.id) || IsExpiredLocked(request.id)) {
      return InvalidArgument("request id " + request.id.ToString() +
                             " was already dispatched; request ids are (input seq, index) and "
                             "must be unique");
    }
    if (p.health == Health::kDisabled) {
      ExpireLocked(request.id);
      Completion c;
      c.request = request.id;
      c.source = p.info.id;
      c.action = request.action;
      c.outcome = Outcome::kFailure;
      c.result = {{"error", "plugin '" + p.info.id + "' is disabled after " +
                                std::to_string(p.hangs) + " hangs"}};
      c.vtime = sink_->NowVtime();
      c.by_host = true;
      refused = std::move(c);
    } else if (!p.is_world && queue_.size() >= options_.queue_limit) {
      return ResourceExhausted("plugin start queue is full (" +
                               std::to_string(options_.queue_limit) + " waiting); request " +
                               request.id.ToString() + " not dispatched");
    } else {
      Pending q;
      q.plugin = p.index;
      q.action = request.action;
      q.deadline = request.deadline;
      pending_.emplace(request.id, std::move(q));
      if (!p.is_world) {
        queue_.push_back(
            Job{request.id, p.index, request.action, std::move(args), request.deadline});
        ++starts_in_flight_;
      }
    }
  }
  if (refused) {
    sink_->OnCompletion(std::move(*refused));
    return Status::Ok();
  }
  if (p.is_world) {
    // On the world's thread, and waited for: when Dispatch returns the world has
    // scheduled its answer (the quiescence rule of the world protocol).
    p.thread->Call([&] {
      RunStart(p.index, request.id, request.action, args, request.deadline, /*pooled=*/false);
    });
  } else {
    work_cv_.notify_one();
  }
  return Status::Ok();
}

void PluginHost::Impl::RunStart(size_t plugin, RequestId id, const std::string& action,
                                const std::string& args, VTime deadline, bool pooled) {
  Loaded& p = *plugins_[plugin];
  uint64_t token;
  {
    std::lock_guard<std::mutex> l(mu_);
    if (pending_.count(id) == 0) {  // failed (deadline, abort) while it waited for a worker
      if (pooled) --starts_in_flight_;
      return;
    }
    token = next_token_++;
    running_.emplace(token, Running{plugin, id, std::chrono::steady_clock::now(), false, pooled});
  }
  StartCapture capture{&p, {}};
  t_start_capture = &capture;
  hrc_status s = p.start(p.inst, id.ToC(), action.c_str(), args.data(), args.size(), deadline);
  t_start_capture = nullptr;
  bool fail = false;
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = running_.find(token);
    if (pooled && !it->second.hung) --starts_in_flight_;
    running_.erase(it);
    auto pend = pending_.find(id);
    fail = s != HRC_OK && pend != pending_.end();
    if (s != HRC_OK) {
      ++p.failures;
      ++p.errors;
    } else if (pend != pending_.end() && !p.is_world) {
      pend->second.accepted = std::chrono::steady_clock::now();
    }
  }
  if (fail) {
    std::string why = "plugin '" + p.info.id + "' failed to start action '" + action +
                      "' for request " + id.ToString() + ": start_action returned " + StatusName(s);
    if (!capture.error.empty()) why += ": " + capture.error;
    (void)FailRequest(id, Outcome::kFailure, std::move(why), sink_->NowVtime());
  }
}

void PluginHost::Impl::WorkerLoop() {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> l(mu_);
      work_cv_.wait(l, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    RunStart(job.plugin, job.id, job.action, job.args, job.deadline, /*pooled=*/true);
  }
}

Status PluginHost::Impl::FailRequest(RequestId id, Outcome outcome, std::string reason,
                                     VTime vtime) {
  Completion c;
  const Loaded* p;
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = pending_.find(id);
    if (it == pending_.end()) {
      return NotFound("request " + id.ToString() +
                      " is not pending (answered, failed or never "
                      "dispatched)");
    }
    p = plugins_[it->second.plugin].get();
    c.request = id;
    c.source = p->info.id;
    c.action = it->second.action;
    ExpireLocked(id);
    // Drop it from the start queue too, if a worker has not taken it yet.
    for (auto q = queue_.begin(); q != queue_.end(); ++q) {
      if (q->id == id) {
        queue_.erase(q);
        --starts_in_flight_;
        break;
      }
    }
  }
  c.outcome = outcome;
  c.result = {{"error", reason}};
  c.vtime = vtime;
  c.by_host = true;
  if (p->cancel) p->cancel(p->inst, id.ToC());
  sink_->OnCompletion(std::move(c));
  return Status::Ok();
}

size_t PluginHost::Impl::ExpireDeadlines(VTime now) {
  std::vector<std::pair<RequestId, VTime>> due;
  {
    std::lock_guard<std::mutex> l(mu_);
    for (const auto& [id, p] : pending_) {
      if (p.deadline != kNoTime && p.deadline <= now) due.emplace_back(id, p.deadline);
    }
  }
  size_t n = 0;
  for (const auto& [id, deadline] : due) {
    Status s =
        FailRequest(id, Outcome::kTimeout,
                    "request " + id.ToString() + " missed its virtual deadline " +
                        std::to_string(deadline) + " ns (now " + std::to_string(now) + " ns)",
                    deadline);
    if (s.ok()) ++n;
  }
  return n;
}

VTime PluginHost::Impl::NextDeadline() const {
  std::lock_guard<std::mutex> l(mu_);
  VTime best = kNoTime;
  for (const auto& [id, p] : pending_) best = std::min(best, p.deadline);
  return best;
}

// --- The watchdog -----------------------------------------------------------------------

void PluginHost::Impl::WatchdogLoop() {
  std::unique_lock<std::mutex> l(mu_);
  while (!stopping_) {
    watchdog_cv_.wait_for(l, options_.watchdog_period);
    if (stopping_) break;
    auto now = std::chrono::steady_clock::now();
    struct Hang {
      size_t plugin;
      RequestId id;
      int hangs;
      bool disabled;
      bool unanswered;  // start_action returned; the completion never came
      std::string action;
      FrameHang frames;  // hrc.frames/1: frames kept past answer_timeout (no request)
    };
    std::vector<Hang> hangs;
    auto count_hang = [&](size_t plugin, RequestId id, bool unanswered, std::string action) {
      Loaded& p = *plugins_[plugin];
      ++p.hangs;
      if (!unanswered) ++p.failures;
      bool disable = p.hangs >= options_.max_hangs && p.health != Health::kDisabled;
      if (disable) {
        p.health = Health::kDisabled;
      } else if (p.health == Health::kOk) {
        p.health = Health::kUnhealthy;
      }
      hangs.push_back(Hang{plugin, id, p.hangs, disable, unanswered, std::move(action), {}});
    };
    for (auto& [token, r] : running_) {
      (void)token;
      if (r.hung || now - r.since < options_.hang_timeout) continue;
      r.hung = true;
      if (r.pooled) --starts_in_flight_;
      count_hang(r.plugin, r.id, false, "");
    }
    // Accepted requests of ordinary plugins that were never answered (issue 9, defect 12):
    // the core must not wait for them for ever. They stay pending.
    const auto answer_timeout =
        options_.answer_timeout.count() > 0 ? options_.answer_timeout : options_.hang_timeout;
    for (auto& [id, q] : pending_) {
      // A request waiting on the world (hrc.streaming/1) is not late: the core is not
      // waiting for it. Its clock restarts when its wait is over (AdvanceClock).
      if (q.hang_reported || q.waiting || !q.accepted || now - *q.accepted < answer_timeout) {
        continue;
      }
      q.hang_reported = true;
      count_hang(q.plugin, id, true, q.action);
    }
    // Frames a plugin has kept queued or held past the same timeout (docs/plugins.md,
    // "Frames"): taken back so the clock moves on, and counted like an unanswered request.
    for (FrameHang& f : frames_.Expire(now, answer_timeout)) {
      for (size_t i = 0; i < plugins_.size(); ++i) {
        if (plugins_[i]->info.id != f.subscriber) continue;
        count_hang(i, RequestId{}, true, "");
        hangs.back().frames = std::move(f);
        break;
      }
    }
    if (hangs.empty()) continue;
    l.unlock();
    for (const Hang& h : hangs) {
      const Loaded& p = *plugins_[h.plugin];
      std::string ms = std::to_string(options_.hang_timeout.count());
      if (!h.frames.frame_ids.empty()) {
        nlohmann::json ids = h.frames.frame_ids;
        Emit(Notice{NoticeKind::kHang,
                    p.info.id,
                    std::nullopt,
                    "plugin '" + p.info.id + "' kept " + std::to_string(h.frames.frame_ids.size()) +
                        " frame(s) of camera '" + h.frames.camera + "' untaken or unreleased for " +
                        std::to_string(answer_timeout.count()) + " ms (wall clock; hang " +
                        std::to_string(h.hangs) + " of " + std::to_string(options_.max_hangs) +
                        " allowed); the host took them back so virtual time moves on",
                    {{"hangs", h.hangs},
                     {"max_hangs", options_.max_hangs},
                     {"camera", h.frames.camera},
                     {"frames", ids},
                     {"waited_ms", answer_timeout.count()}}});
      } else if (h.unanswered) {
        std::string ams = std::to_string(answer_timeout.count());
        Emit(Notice{NoticeKind::kHang,
                    p.info.id,
                    h.id,
                    "plugin '" + p.info.id + "' accepted request " + h.id.ToString() +
                        " (action '" + h.action + "') and has not answered it within " + ams +
                        " ms (wall clock; hang " + std::to_string(h.hangs) + " of " +
                        std::to_string(options_.max_hangs) +
                        " allowed); the core no longer waits for it, its virtual deadline "
                        "still applies",
                    {{"hangs", h.hangs},
                     {"max_hangs", options_.max_hangs},
                     {"action", h.action},
                     {"waited_ms", answer_timeout.count()}}});
      } else {
        Emit(Notice{NoticeKind::kUnhealthy,
                    p.info.id,
                    h.id,
                    "plugin '" + p.info.id + "': start_action for request " + h.id.ToString() +
                        " has not returned within " + ms + " ms (hang " + std::to_string(h.hangs) +
                        " of " + std::to_string(options_.max_hangs) + " allowed)",
                    {{"hangs", h.hangs}, {"max_hangs", options_.max_hangs}}});
      }
      if (h.disabled) {
        Emit(Notice{NoticeKind::kDisabled,
                    p.info.id,
                    h.frames.frame_ids.empty() ? std::optional<RequestId>(h.id) : std::nullopt,
                    "plugin '" + p.info.id + "' disabled after " + std::to_string(h.hangs) +
                        " hangs; its actions now fail at once",
                    {{"hangs", h.hangs}}});
      }
      if (h.unanswered) continue;
      (void)FailRequest(h.id, Outcome::kFailure,
                        "plugin '" + p.info.id + "' hung in start_action for more than " + ms +
                            " ms (wall clock)",
                        sink_->NowVtime());
    }
    l.lock();
  }
}

}  // namespace hrc::host
