// daemon/host/plugin_host_services.cc — the host services each instance gets (hrc_host:
// propose, complete, log, config, now, cancellation, frames, extensions) and the ABI 1.1
// extensions the host drives (hrc.streaming/1 waits, hrc.clock/1 advances; docs/plugins.md,
// "ABI 1.1"). Contracts: plugin_host.h and hrc/plugin.h.
#include <algorithm>
#include <mutex>

#include "daemon/host/plugin_host.h"
#include "daemon/host/plugin_host_internal.h"

namespace hrc::host {

namespace {

// A JSON object from plugin bytes, or nullopt with the reason.
std::optional<nlohmann::json> ParseObject(const char* data, size_t len, std::string* why) {
  if (data == nullptr || len == 0) return nlohmann::json::object();
  nlohmann::json j = nlohmann::json::parse(data, data + len, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    *why = "not valid JSON (" + std::to_string(len) + " bytes)";
    return std::nullopt;
  }
  if (!j.is_object()) {
    *why = std::string("a JSON ") + j.type_name() + ", not an object";
    return std::nullopt;
  }
  return j;
}

}  // namespace

// --- Host services ----------------------------------------------------------------------

hrc_status PluginHost::Impl::SvcPropose(void* ctx, const char* type, const char* json, size_t len,
                                        hrc_vtime vtime) {
  auto* p = static_cast<Loaded*>(ctx);
  Impl* self = p->impl;
  if (self->closed_) return HRC_E_UNAVAILABLE;
  std::string t = type ? type : "";
  if (p->event_types.count(t) == 0) {
    self->Emit(Notice{NoticeKind::kRefused,
                      p->info.id,
                      std::nullopt,
                      "plugin '" + p->info.id + "' proposed event type '" + t +
                          "', which its descriptor does not declare (declared: " +
                          nlohmann::json(p->info.event_types).dump() + "); refused",
                      {{"event_type", t}}});
    return HRC_E_PERMISSION;
  }
  std::string why;
  std::optional<nlohmann::json> payload = ParseObject(json, len, &why);
  if (!payload) {
    self->Emit(Notice{NoticeKind::kMalformed,
                      p->info.id,
                      std::nullopt,
                      "plugin '" + p->info.id + "' proposed a '" + t + "' event whose payload is " +
                          why + "; refused",
                      {{"event_type", t}}});
    return HRC_E_INVALID_ARGUMENT;
  }
  self->sink_->OnProposal(Proposal{p->info.id, std::move(t), std::move(*payload), vtime});
  return HRC_OK;
}

hrc_status PluginHost::Impl::SvcComplete(void* ctx, hrc_request_id cid, hrc_outcome outcome,
                                         const char* json, size_t len, hrc_vtime vtime) {
  auto* p = static_cast<Loaded*>(ctx);
  Impl* self = p->impl;
  if (self->closed_) return HRC_E_UNAVAILABLE;
  const RequestId id = RequestId::FromC(cid);
  std::string why;
  std::optional<nlohmann::json> result = ParseObject(json, len, &why);
  if (result && outcome != HRC_OUTCOME_OK && outcome != HRC_OUTCOME_FAILURE) {
    why = "outcome " + std::to_string(outcome) +
          " is neither HRC_OUTCOME_OK nor "
          "HRC_OUTCOME_FAILURE";
    result.reset();
  }
  Completion c;
  c.request = id;
  c.source = p->info.id;
  c.vtime = vtime;
  std::optional<Notice> notice;
  hrc_status rc = HRC_OK;
  bool emit = false;
  const std::string who = "plugin '" + p->info.id + "'";
  {
    std::lock_guard<std::mutex> l(self->mu_);
    auto it = self->pending_.find(id);
    if (it == self->pending_.end()) {
      const bool expired = self->IsExpiredLocked(id);
      notice = Notice{NoticeKind::kDiscarded,
                      p->info.id,
                      id,
                      who + " sent a result for request " + id.ToString() + ", which is " +
                          (expired ? "expired (already answered, failed, or past its deadline)"
                                   : "unknown (never dispatched to it)") +
                          "; discarded",
                      {{"reason", expired ? "expired" : "unknown"},
                       {"outcome", outcome == HRC_OUTCOME_OK ? "ok" : "failure"},
                       {"vtime", vtime}}};
      rc = HRC_E_NOT_FOUND;
    } else if (it->second.plugin != p->index) {
      notice = Notice{NoticeKind::kRefused,
                      p->info.id,
                      id,
                      who + " sent a result for request " + id.ToString() +
                          ", which belongs to plugin '" +
                          self->plugins_[it->second.plugin]->info.id + "'; refused",
                      {{"owner", self->plugins_[it->second.plugin]->info.id}}};
      rc = HRC_E_PERMISSION;
    } else {
      c.action = it->second.action;
      self->ExpireLocked(id);
      emit = true;
      Loaded& owner = *p;  // it->second.plugin == p->index here
      if (result) {
        c.outcome = outcome == HRC_OUTCOME_OK ? Outcome::kOk : Outcome::kFailure;
        c.result = std::move(*result);
        if (c.outcome != Outcome::kOk) ++owner.failures;
      } else {
        ++owner.failures;
        ++owner.errors;
        std::string m = who + " sent a malformed result for request " + id.ToString() +
                        " (action '" + c.action + "'): " + why;
        c.outcome = Outcome::kFailure;
        c.result = {{"error", m}};
        c.by_host = true;
        notice = Notice{NoticeKind::kMalformed, p->info.id, id, m, nlohmann::json::object()};
        rc = HRC_E_INVALID_ARGUMENT;
      }
    }
  }
  if (notice) self->Emit(std::move(*notice));
  if (emit) self->sink_->OnCompletion(std::move(c));
  return rc;
}

void PluginHost::Impl::SvcLog(void* ctx, hrc_log_level level, const char* msg, size_t len) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return;
  if (t_start_capture != nullptr && t_start_capture->plugin == p && level >= HRC_LOG_ERROR) {
    t_start_capture->error.assign(msg ? msg : "", msg ? len : 0);
  }
  p->impl->Emit(Notice{NoticeKind::kLog,
                       p->info.id,
                       std::nullopt,
                       std::string(msg ? msg : "", msg ? len : 0),
                       {{"level", level}}});
}

const char* PluginHost::Impl::SvcConfig(void* ctx, size_t* len) {
  auto* p = static_cast<Loaded*>(ctx);
  if (len) *len = p->config_json.size();
  return p->config_json.c_str();
}

hrc_vtime PluginHost::Impl::SvcNow(void* ctx) {
  return static_cast<Loaded*>(ctx)->impl->sink_->NowVtime();
}

int PluginHost::Impl::SvcIsCancelled(void* ctx, hrc_request_id cid) {
  auto* p = static_cast<Loaded*>(ctx);
  Impl* self = p->impl;
  std::lock_guard<std::mutex> l(self->mu_);
  auto it = self->pending_.find(RequestId::FromC(cid));
  if (it == self->pending_.end()) return 1;
  return it->second.cancelled ? 1 : 0;
}

// frame_get / frame_release: plugin_host_frames.cc.

const void* PluginHost::Impl::SvcGetExtension(void* ctx, const char* id) {
  auto* p = static_cast<Loaded*>(ctx);
  if (id == nullptr) return nullptr;
  const std::string_view e(id);
  if (e == HRC_EXT_HOST_INFO) return &p->host_info;
  if (e == HRC_EXT_STREAMING) {
    static const hrc_host_streaming kStreaming = {sizeof(hrc_host_streaming), &SvcWait};
    return &kStreaming;
  }
  if (e == HRC_EXT_FRAMES) return &kFramesExt;
  if (e == HRC_EXT_CELL && !p->impl->options_.cell_json.empty()) {
    static const hrc_host_cell kCell = {sizeof(hrc_host_cell), &SvcCellDescription,
                                        &SvcCellSha256};
    return &kCell;
  }
  return nullptr;  // unknown id or revision
}

const char* PluginHost::Impl::SvcCellDescription(void* ctx, size_t* len) {
  const std::string& j = static_cast<Loaded*>(ctx)->impl->options_.cell_json;
  if (len != nullptr) *len = j.size();
  return j.c_str();
}

const char* PluginHost::Impl::SvcCellSha256(void* ctx) {
  return static_cast<Loaded*>(ctx)->impl->cell_sha256_.c_str();
}

hrc_status PluginHost::Impl::SvcWait(void* ctx, hrc_request_id cid, hrc_vtime until) {
  auto* p = static_cast<Loaded*>(ctx);
  Impl* self = p->impl;
  if (self->closed_) return HRC_E_UNAVAILABLE;
  // Without hrc.clock/1 nobody could tell the plugin that its wait is over; a world's
  // requests never hold virtual time anyway.
  if (p->is_world || p->clock == nullptr) return HRC_E_UNSUPPORTED;
  const RequestId id = RequestId::FromC(cid);
  const VTime now = self->sink_->NowVtime();
  std::lock_guard<std::mutex> l(self->mu_);
  auto it = self->pending_.find(id);
  if (it == self->pending_.end()) return HRC_E_NOT_FOUND;
  if (it->second.plugin != p->index) return HRC_E_PERMISSION;
  if (until != kNoTime && until <= now) return HRC_E_INVALID_ARGUMENT;
  it->second.waiting = true;
  it->second.wait_until = until;
  return HRC_OK;
}

const void* PluginHost::Impl::PluginExtension(const std::string& plugin, const char* ext) const {
  for (const auto& p : plugins_) {
    if (p->info.id != plugin) continue;
    if (p->inst == nullptr || p->get_extension == nullptr || ext == nullptr) return nullptr;
    return p->get_extension(p->inst, ext);
  }
  return nullptr;
}

std::vector<RequestId> PluginHost::Impl::Waiting() const {
  std::lock_guard<std::mutex> l(mu_);
  std::vector<RequestId> out;
  for (const auto& [id, q] : pending_) {
    if (q.waiting) out.push_back(id);
  }
  return out;  // pending_ is ordered: sorted
}

VTime PluginHost::Impl::NextWake() const {
  std::lock_guard<std::mutex> l(mu_);
  VTime best = kNoTime;
  for (const auto& [id, q] : pending_) {
    if (q.waiting) best = std::min(best, q.wait_until);
  }
  return best;
}

size_t PluginHost::Impl::AdvanceClock(VTime t) {
  std::vector<std::pair<RequestId, VTime>> expired;
  std::set<size_t> due;  // instance indices: load order
  {
    std::lock_guard<std::mutex> l(mu_);
    const auto now = std::chrono::steady_clock::now();
    for (auto& [id, q] : pending_) {
      if (!q.waiting) continue;
      if (q.deadline != kNoTime && q.deadline <= t) {
        expired.emplace_back(id, q.deadline);
        continue;
      }
      if (q.wait_until != kNoTime && q.wait_until > t) continue;
      q.waiting = false;  // in flight again: the core waits for its answer or next wait
      q.wait_until = kNoTime;
      q.accepted = now;
      due.insert(q.plugin);
    }
  }
  // A waiting request past its virtual deadline: the model times it out by its own timer
  // (the core fires it at this advance); the host ends it here so the plugin is told.
  for (const auto& [id, deadline] : expired) {
    Completion c;
    const Loaded* p = nullptr;
    {
      std::lock_guard<std::mutex> l(mu_);
      auto it = pending_.find(id);
      if (it == pending_.end()) continue;
      p = plugins_[it->second.plugin].get();
      c.action = it->second.action;
      ExpireLocked(id);
    }
    c.request = id;
    c.source = p->info.id;
    c.outcome = Outcome::kTimeout;
    c.result = {{"error", "request " + id.ToString() + " missed its virtual deadline " +
                              std::to_string(deadline) + " ns while waiting on the world"}};
    c.vtime = deadline;
    c.by_host = true;
    c.deadline_expired = true;
    if (p->cancel) p->cancel(p->inst, id.ToC());
    sink_->OnCompletion(std::move(c));
  }
  size_t called = 0;
  for (size_t i : due) {
    const Loaded& p = *plugins_[i];
    if (p.clock == nullptr || p.inst == nullptr) continue;
    p.clock->advanced(p.inst, t);
    ++called;
  }
  return called;
}

}  // namespace hrc::host
