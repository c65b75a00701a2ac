// daemon/host/plugin_host.cc — the names of outcomes and notices, PluginInfo, action
// routing, the list of loaded plugins and the public PluginHost over its Impl. The rest of
// the host: plugin_host_load.cc, plugin_host_dispatch.cc, plugin_host_services.cc.
// Contracts: plugin_host.h and hrc/plugin.h.
#include "daemon/host/plugin_host.h"

#include <algorithm>
#include <mutex>

#include "daemon/host/plugin_host_internal.h"

namespace hrc::host {

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kOk:
      return "ok";
    case Outcome::kFailure:
      return "failure";
    case Outcome::kTimeout:
      return "timeout";
  }
  return "unknown";
}

const char* NoticeKindName(NoticeKind k) {
  switch (k) {
    case NoticeKind::kLoaded:
      return "loaded";
    case NoticeKind::kDiscarded:
      return "discarded";
    case NoticeKind::kRefused:
      return "refused";
    case NoticeKind::kMalformed:
      return "malformed";
    case NoticeKind::kUnhealthy:
      return "unhealthy";
    case NoticeKind::kDisabled:
      return "disabled";
    case NoticeKind::kHang:
      return "hang";
    case NoticeKind::kFailed:
      return "failed";
    case NoticeKind::kLog:
      return "log";
    case NoticeKind::kFramesDropped:
      return "frames_dropped";
  }
  return "unknown";
}

nlohmann::json PluginInfo::ToJson() const {
  nlohmann::json j{{"id", id},
                   {"version", version},
                   {"kind", kind},
                   {"file", file},
                   {"sha256", sha256},
                   {"abi", std::to_string(abi_major) + "." + std::to_string(abi_minor)},
                   {"actions", actions},
                   {"event_types", event_types},
                   {"description", description},
                   {"health", health},
                   {"hangs", hangs},
                   {"failures", failures},
                   {"errors", errors},
                   {"routes", routes},
                   {"serves", serves},
                   {"in_flight",
                    {{"count", in_flight},
                     {"oldest", in_flight_oldest.empty() ? nlohmann::json(nullptr)
                                                         : nlohmann::json(in_flight_oldest)},
                     {"oldest_age_ms", in_flight_oldest_age_ms},
                     {"hung", in_flight_hung},
                     {"requests", in_flight_requests}}}};
  if (!instance_of.empty()) j["instance_of"] = instance_of;
  return j;
}

namespace {
// A routing rule: an exact action name, or a prefix ending in '.' or '*'
// ("perception." and "perception.*" both match "perception.track_hands").
bool RuleIsPrefix(const std::string& rule) {
  return !rule.empty() && (rule.back() == '.' || rule.back() == '*');
}
std::string RulePrefix(const std::string& rule) {
  return rule.back() == '*' ? rule.substr(0, rule.size() - 1) : rule;
}
bool RuleMatches(const std::string& rule, const std::string& action) {
  if (!RuleIsPrefix(rule)) return rule == action;
  return action.rfind(RulePrefix(rule), 0) == 0;
}

}  // namespace

Status PluginHost::Impl::CheckRoutes() const {
  for (const auto& route : options_.routes) {
    // Named references, not a structured binding: clang 14 cannot capture those in lambdas.
    const std::string& action = route.first;
    const std::string& id = route.second;
    auto it = std::find_if(plugins_.begin(), plugins_.end(),
                           [&](const auto& p) { return p->info.id == id; });
    if (it == plugins_.end()) {
      return NotFound("route '" + action + "' names plugin '" + id +
                      "', which is not loaded from the plugin directories");
    }
    const Loaded& p = **it;
    bool offers = std::any_of(p.actions.begin(), p.actions.end(),
                              [&](const std::string& a) { return RuleMatches(action, a); });
    if (!offers) {
      return InvalidArgument("route '" + action + "' names plugin '" + id + "' (" + p.info.file +
                             "), which offers no such action");
    }
  }
  std::map<std::string, std::vector<std::string>> offered;
  for (const auto& p : plugins_) {
    for (const auto& a : p->actions) offered[a].push_back(p->info.id);
  }
  for (const auto& [action, ids] : offered) {
    if (ids.size() < 2) continue;
    bool routed = false;
    for (const auto& [r, id] : options_.routes) {
      (void)id;
      if (RuleMatches(r, action)) routed = true;
    }
    if (!routed) {
      return FailedPrecondition("action '" + action + "' is offered by plugins '" + ids[0] +
                                "' and '" + ids[1] +
                                "'; name one for it in the cell config's routes");
    }
  }
  return Status::Ok();
}

Result<size_t> PluginHost::Impl::RouteIndex(const std::string& action) const {
  const std::string* best = nullptr;
  size_t best_len = 0;
  for (const auto& [r, id] : options_.routes) {
    // Longest match wins; an exact name beats any prefix of the same length.
    size_t len = RuleIsPrefix(r) ? RulePrefix(r).size() : r.size() + 1;
    if (RuleMatches(r, action) && (best == nullptr || len > best_len)) {
      best = &id;
      best_len = len;
    }
  }
  if (best != nullptr) {
    for (const auto& p : plugins_) {
      if (p->info.id != *best) continue;
      if (p->actions.count(action) == 0) {
        return NotFound(
            "action '" + action + "' routes to plugin '" + *best +
            "', which does not offer it (offers: " + nlohmann::json(p->info.actions).dump() + ")");
      }
      return p->index;
    }
  }
  for (const auto& p : plugins_) {
    if (p->actions.count(action) != 0) return p->index;
  }
  return NotFound("no loaded plugin offers action '" + action +
                  "'; load one that does or fix the model's action name");
}

Result<std::string> PluginHost::Impl::Route(const std::string& action) const {
  Result<size_t> i = RouteIndex(action);
  if (!i.ok()) return i.status();
  return plugins_[*i]->info.id;
}

std::vector<PluginInfo> PluginHost::Impl::List() const {
  std::lock_guard<std::mutex> l(mu_);
  std::vector<PluginInfo> out;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& p : plugins_) {
    PluginInfo i = p->info;
    i.hangs = p->hangs;
    i.failures = p->failures;
    i.errors = p->errors;
    i.health = p->health == Health::kDisabled    ? "disabled"
               : p->health == Health::kUnhealthy ? "unhealthy"
               : p->errors > 0                   ? "degraded"
                                                 : "ok";
    for (const auto& [rule, id] : options_.routes) {
      if (id == p->info.id) i.routes.push_back(rule);
    }
    for (const auto& a : p->info.actions) {
      Result<size_t> r = RouteIndex(a);
      if (r.ok() && *r == p->index) i.serves.push_back(a);
    }
    std::vector<std::pair<std::chrono::steady_clock::time_point, RequestId>> mine;
    for (const auto& [id, q] : pending_) {
      if (q.plugin != p->index) continue;
      ++i.in_flight;
      if (q.hang_reported) ++i.in_flight_hung;
      mine.emplace_back(q.dispatched, id);
    }
    std::sort(mine.begin(), mine.end());
    auto age_ms = [&](std::chrono::steady_clock::time_point t) {
      return static_cast<int64_t>(
          std::chrono::duration_cast<std::chrono::milliseconds>(now - t).count());
    };
    if (!mine.empty()) {
      i.in_flight_oldest = mine.front().second.ToString();
      i.in_flight_oldest_age_ms = age_ms(mine.front().first);
    }
    for (size_t k = 0; k < mine.size() && k < 16; ++k) {
      const Pending& q = pending_.at(mine[k].second);
      nlohmann::json r = {{"id", mine[k].second.ToString()},
                          {"action", q.action},
                          {"age_ms", age_ms(q.dispatched)},
                          {"hung", q.hang_reported}};
      if (q.deadline != kNoTime) r["deadline_vtime_ns"] = q.deadline;
      i.in_flight_requests.push_back(std::move(r));
    }
    out.push_back(std::move(i));
  }
  return out;
}

std::vector<std::string> PluginHost::Impl::Worlds() const {
  std::vector<std::string> out;
  for (const auto& p : plugins_) {
    if (p->is_world) out.push_back(p->info.id);
  }
  return out;
}

Result<PluginHost::Impl::Loaded*> PluginHost::Impl::World(const std::string& id) {
  for (auto& p : plugins_) {
    if (p->info.id == id) {
      if (!p->is_world) {
        return InvalidArgument("plugin '" + id + "' has kind " + p->info.kind +
                               ", not " HRC_KIND_WORLD);
      }
      return p.get();
    }
  }
  return NotFound("no world plugin '" + id + "' is loaded");
}

// --- PluginHost -------------------------------------------------------------------------

Result<std::unique_ptr<PluginHost>> PluginHost::Create(HostOptions options, HostSink* sink) {
  HRC_DEMAND(sink != nullptr);
  auto impl = std::make_unique<Impl>(std::move(options), sink);
  Status s = impl->Load();
  if (!s.ok()) return s;  // ~Impl destroys what was created and dlcloses
  impl->StartThreads();
  return std::unique_ptr<PluginHost>(new PluginHost(std::move(impl)));
}

Result<std::vector<PluginInfo>> PluginHost::Validate(const HostOptions& options) {
  struct NoSink final : HostSink {
    void OnProposal(Proposal) override {}
    void OnCompletion(Completion) override {}
    void OnHostNotice(Notice) override {}
    VTime NowVtime() const override { return 0; }
  } sink;
  auto impl = std::make_unique<Impl>(options, &sink);
  impl->validate_only_ = true;
  Status s = impl->Load();
  if (!s.ok()) return s;  // ~Impl dlcloses
  return impl->LoadedInfos();
}

PluginHost::PluginHost(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PluginHost::~PluginHost() = default;

Status PluginHost::Dispatch(ActionRequest request) { return impl_->Dispatch(std::move(request)); }
Status PluginHost::FailRequest(RequestId id, Outcome outcome, std::string reason, VTime vtime) {
  return impl_->FailRequest(id, outcome, std::move(reason), vtime);
}
size_t PluginHost::ExpireDeadlines(VTime now) { return impl_->ExpireDeadlines(now); }
VTime PluginHost::NextDeadline() const { return impl_->NextDeadline(); }
size_t PluginHost::pending() const { return impl_->pending(); }
size_t PluginHost::starts_in_flight() const { return impl_->starts_in_flight(); }
Result<std::string> PluginHost::Route(const std::string& action) const {
  return impl_->Route(action);
}
std::vector<PluginInfo> PluginHost::List() const { return impl_->List(); }
std::vector<std::string> PluginHost::Worlds() const { return impl_->Worlds(); }
const void* PluginHost::PluginExtension(const std::string& plugin, const char* ext) const {
  return impl_->PluginExtension(plugin, ext);
}
FrameService& PluginHost::frames() { return impl_->frames(); }
size_t PluginHost::NotifyFrames() { return impl_->NotifyFrames(); }
uint64_t PluginHost::FlushFrameDrops() { return impl_->FlushFrameDrops(); }
std::vector<RequestId> PluginHost::Waiting() const { return impl_->Waiting(); }
VTime PluginHost::NextWake() const { return impl_->NextWake(); }
size_t PluginHost::AdvanceClock(VTime t) { return impl_->AdvanceClock(t); }

// World hooks run on each world's own thread (world_thread.h); the caller waits for them.
Status PluginHost::Deliver(const std::string& world, const nlohmann::json& record) {
  return DeliverWorlds({world}, record);
}

Status PluginHost::DeliverWorlds(const std::vector<std::string>& worlds,
                                 const nlohmann::json& record) {
  std::vector<Impl::Loaded*> ws;
  for (const auto& id : worlds) {
    auto w = impl_->World(id);
    if (!w.ok()) return w.status();
    ws.push_back(*w);
  }
  const std::string s = record.dump();
  std::vector<uint64_t> tickets;
  for (Impl::Loaded* w : ws) {
    tickets.push_back(w->thread->Post([w, &s] { w->world->deliver(w->inst, s.data(), s.size()); }));
  }
  for (size_t i = 0; i < ws.size(); ++i) ws[i]->thread->Wait(tickets[i]);
  return Status::Ok();
}

Result<std::optional<VTime>> PluginHost::NextTime(const std::string& world) {
  auto w = impl_->World(world);
  if (!w.ok()) return w.status();
  Impl::Loaded* p = *w;
  hrc_vtime t = 0;
  int has = 0;
  p->thread->Call([&] { has = p->world->next_time(p->inst, &t); });
  if (has == 0) return std::optional<VTime>();
  return std::optional<VTime>(t);
}

Status PluginHost::Advance(const std::string& world, VTime t) { return AdvanceWorlds({world}, t); }

Status PluginHost::AdvanceWorlds(const std::vector<std::string>& worlds, VTime t) {
  std::vector<Impl::Loaded*> ws;
  for (const auto& id : worlds) {
    auto w = impl_->World(id);
    if (!w.ok()) return w.status();
    ws.push_back(*w);
  }
  // Every world steps at once, each on its own thread; what they propose is sorted by the
  // fold, so the order in which they finish never reaches the log.
  std::vector<uint64_t> tickets;
  for (Impl::Loaded* w : ws) {
    tickets.push_back(w->thread->Post([w, t] { w->world->advance(w->inst, t); }));
  }
  for (size_t i = 0; i < ws.size(); ++i) ws[i]->thread->Wait(tickets[i]);
  return Status::Ok();
}

Status PluginHost::Resume(const std::string& world, VTime last_vtime,
                          const nlohmann::json& own_events) {
  auto w = impl_->World(world);
  if (!w.ok()) return w.status();
  if (!own_events.is_array()) {
    return InvalidArgument("Resume: own_events must be a JSON array, got a " +
                           std::string(own_events.type_name()));
  }
  Impl::Loaded* p = *w;
  const std::string s = own_events.dump();
  p->thread->Call([&] { p->world->resume(p->inst, last_vtime, s.data(), s.size()); });
  return Status::Ok();
}

}  // namespace hrc::host
