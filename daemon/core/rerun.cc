// daemon/core/rerun.cc — PluginRerunner: see rerun.h.
#include "daemon/core/rerun.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <set>
#include <utility>

#include "daemon/core/cell_record.h"
#include "daemon/core/config.h"
#include "daemon/host/plugin_host.h"

namespace hrc::core {

namespace {

// What the replay host reports back: completions and hang notices by request id.
// [thread-safe]
class RerunSink final : public host::HostSink {
 public:
  void OnProposal(host::Proposal) override {}  // a re-run's proposals are not inputs
  void OnCompletion(host::Completion c) override {
    std::lock_guard<std::mutex> l(mu_);
    done_[c.request.ToString()] = std::move(c);
    cv_.notify_all();
  }
  void OnHostNotice(host::Notice n) override {
    std::lock_guard<std::mutex> l(mu_);
    if (n.kind == host::NoticeKind::kHang || n.kind == host::NoticeKind::kUnhealthy) {
      if (n.request) hung_[n.request->ToString()] = n.message;
      cv_.notify_all();
    }
    // What the plugin logged at warn or error while answering: shown with a missing answer.
    if (n.kind == host::NoticeKind::kLog) {
      const std::string level = n.detail.value("level", std::string());
      if (level == "warn" || level == "error") last_log_ = n.message;
    }
  }
  host::VTime NowVtime() const override { return now_.load(); }

  void SetNow(host::VTime t) { now_.store(t); }

  // The completion of `id`, or an error: hung, or nothing within `timeout`.
  Result<host::Completion> Wait(const std::string& id, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(mu_);
    const bool got = cv_.wait_for(l, timeout, [&] { return done_.count(id) || hung_.count(id); });
    auto it = done_.find(id);
    if (it != done_.end()) {
      host::Completion c = std::move(it->second);
      done_.erase(it);
      return c;
    }
    std::string why =
        got ? hung_[id]
            : "no completion within " + std::to_string(timeout.count()) + " ms of wall time";
    if (!last_log_.empty()) why += " (the plugin last logged: " + last_log_ + ")";
    return Status{Code::kDeadlineExceeded, std::move(why)};
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::string, host::Completion> done_;  // guarded by mu_
  std::map<std::string, std::string> hung_;       // guarded by mu_
  std::string last_log_;                          // guarded by mu_
  std::atomic<host::VTime> now_{0};
};

const nlohmann::json& Field(const nlohmann::json& j, const char* key) {
  static const nlohmann::json kNull;
  return j.is_object() && j.contains(key) ? j[key] : kNull;
}

std::string Str(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = Field(j, key);
  return v.is_string() ? v.get<std::string>() : std::string();
}

}  // namespace

std::vector<std::string> DeclaredRerunActions(const host::PluginHost& h,
                                              const host::PluginInfo& p) {
  std::vector<std::string> out;
  if (p.kind == HRC_KIND_WORLD) return out;
  const auto* ext = static_cast<const hrc_plugin_replay*>(h.PluginExtension(p.id, HRC_EXT_REPLAY));
  if (ext == nullptr || ext->size < offsetof(hrc_plugin_replay, actions) + sizeof(ext->actions) ||
      ext->actions == nullptr) {
    return out;
  }
  const std::set<std::string> offered(p.actions.begin(), p.actions.end());
  std::set<std::string> seen;
  for (size_t i = 0; i < 4096 && ext->actions[i] != nullptr; ++i) {
    std::string a = ext->actions[i];
    if (offered.count(a) && seen.insert(a).second) out.push_back(std::move(a));
  }
  return out;
}

std::vector<std::string> RecordedRerunActions(const nlohmann::json& plugin_entry) {
  std::vector<std::string> out;
  const nlohmann::json& r = Field(plugin_entry, "rerun");
  if (!r.is_array()) return out;
  for (const auto& a : r) {
    if (a.is_string()) out.push_back(a.get<std::string>());
  }
  return out;
}

class PluginRerunner::Impl {
 public:
  RerunSink sink;
  std::unique_ptr<host::PluginHost> host;
  CellConfig routes;  // the run's recorded `actions:` rules, for RouteFor
  std::map<std::string, std::set<std::string>> rerun;  // plugin id -> its re-runnable actions
  std::chrono::milliseconds timeout{5000};
  uint64_t run_seq = 0;
};

PluginRerunner::PluginRerunner(PluginRerunOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>()) {}

PluginRerunner::~PluginRerunner() = default;

Status PluginRerunner::BeginRun(const RunStart& rs, uint64_t seq) {
  impl_->host.reset();  // the last run's instances end with it
  impl_->rerun.clear();
  impl_->routes = CellConfig();
  impl_->run_seq = seq;
  plugins_.clear();
  const std::string run =
      "run " + std::to_string(rs.run) + " (run_start at seq " + std::to_string(seq) + ")";

  const nlohmann::json& cell = Field(rs.config, "cell");
  const nlohmann::json& rules = Field(cell, "actions");
  if (rules.is_array()) {
    for (const auto& r : rules) impl_->routes.routes.push_back({Str(r, "match"), Str(r, "plugin")});
  }
  const nlohmann::json& sections = Field(cell, "plugins");
  const nlohmann::json& watchdog = Field(rs.config, "watchdog");
  int64_t hang_ms = Field(watchdog, "hang_ms").is_number_integer()
                        ? Field(watchdog, "hang_ms").get<int64_t>()
                        : 5000;
  if (options_.answer_timeout_ms > 0) hang_ms = options_.answer_timeout_ms;
  impl_->timeout = std::chrono::milliseconds(std::max<int64_t>(hang_ms, 1));

  host::HostOptions ho;
  // hrc.cell/1: the description the run recorded, exactly the bytes its plugins got ("" for
  // a run start from before it was recorded: no hrc.cell/1, as that run's host).
  auto cell_json = RecordedCellJson(rs, seq);
  if (!cell_json.ok()) return cell_json.status();
  ho.cell_json = std::move(*cell_json);
  std::set<std::string> files;
  std::set<std::string> recorded_ids;
  for (const auto& p : rs.plugins) {
    const std::string id = Str(p, "id");
    recorded_ids.insert(id);
    std::vector<std::string> actions = RecordedRerunActions(p);
    if (actions.empty() || Str(p, "kind") == "hrc.world/1") continue;
    RerunPlugin rp;
    rp.id = id;
    rp.recorded_sha256 = Str(p, "sha256");
    rp.actions = actions;
    auto what_if = options_.plugin_files.find(id);
    rp.what_if = what_if != options_.plugin_files.end();
    rp.file = rp.what_if ? what_if->second : Str(p, "file");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(rp.file, ec)) {
      return NotFound(
          "plugin " + id + " of " + run + " declared " + nlohmann::json(actions).dump() +
          " re-runnable, but " + (rp.what_if ? "--plugin " + id + "=" : "its recorded file ") +
          rp.file + " is not there: " +
          (rp.what_if ? "give an existing file"
                      : "restore that build (recorded sha256 " + rp.recorded_sha256 +
                            "), or give --plugin " + id + "=PATH for a what-if with another"));
    }
    auto sha = host::FileSha256(rp.file);
    if (!sha.ok()) return sha.status().Prefixed("plugin " + id + ": " + rp.file);
    rp.sha256 = *sha;
    if (!rp.what_if && rp.sha256 != rp.recorded_sha256) {
      return FailedPrecondition(
          "plugin " + id + ": " + rp.file + " has sha256 " + rp.sha256 + ", but " + run +
          " recorded sha256 " + rp.recorded_sha256 +
          " for it: replay re-runs the recorded build only. Restore that build, or give "
          "--plugin " +
          id + "=" + rp.file + " to re-run this one as a what-if");
    }
    if (files.insert(rp.file).second) ho.plugin_files.emplace_back(rp.file);
    nlohmann::json section = Field(sections, id.c_str());
    ho.plugin_config[id] = section.is_object() ? section : nlohmann::json::object();
    impl_->rerun[id] = std::set<std::string>(actions.begin(), actions.end());
    plugins_.push_back(std::move(rp));
  }
  for (const auto& [id, file] : options_.plugin_files) {
    if (impl_->rerun.count(id)) continue;
    std::string known;
    for (const auto& p : plugins_) known += (known.empty() ? "" : ", ") + p.id;
    return InvalidArgument("--plugin " + id + "=" + file + ": " + run +
                           (recorded_ids.count(id)
                                ? " recorded plugin " + id + " with no re-runnable action"
                                : " has no plugin " + id) +
                           "; its re-runnable plugins: " + (known.empty() ? "none" : known));
  }
  if (plugins_.empty()) return Status::Ok();

  // Only the recorded rules naming a loaded instance: every request re-run here was routed
  // by one of them (the longest match named a re-runnable instance) or by no rule at all.
  for (const auto& r : impl_->routes.routes) {
    if (impl_->rerun.count(r.plugin)) ho.routes[r.match] = r.plugin;
  }
  ho.workers = 1;
  ho.hang_timeout = impl_->timeout;
  ho.answer_timeout = impl_->timeout;
  ho.max_hangs = 1 << 30;  // every request is answered or reported, never skipped
  auto h = host::PluginHost::Create(std::move(ho), &impl_->sink);
  if (!h.ok()) {
    return h.status().Prefixed("loading the re-runnable plugins of " + run +
                               " through the plugin host");
  }
  impl_->host = std::move(*h);
  const auto listed = impl_->host->List();
  for (const auto& p : plugins_) {
    const bool there = std::any_of(listed.begin(), listed.end(),
                                   [&](const host::PluginInfo& i) { return i.id == p.id; });
    if (!there) {
      std::string ids;
      for (const auto& i : listed) ids += (ids.empty() ? "" : ", ") + i.id;
      impl_->host.reset();
      return InvalidArgument("plugin " + p.id + ": " + p.file + " makes no instance " + p.id +
                             " (it made: " + ids + "): " +
                             (p.what_if ? "a what-if build must keep the recorded plugin id"
                                        : "the recorded file no longer matches the run"));
    }
  }
  loaded_.insert(loaded_.end(), plugins_.begin(), plugins_.end());
  return Status::Ok();
}

std::optional<std::string> PluginRerunner::PluginFor(const std::string& action) const {
  if (impl_->rerun.empty()) return std::nullopt;
  if (auto routed = impl_->routes.RouteFor(action)) {
    auto it = impl_->rerun.find(*routed);
    if (it != impl_->rerun.end() && it->second.count(action)) return *routed;
    return std::nullopt;
  }
  // No rule: the action went to the only plugin offering it, which declared it if any did.
  for (const auto& [id, actions] : impl_->rerun) {
    if (actions.count(action)) return id;
  }
  return std::nullopt;
}

Result<RerunAnswer> PluginRerunner::Rerun(const std::string& plugin, const RerunRequest& r) {
  if (!impl_->host || !impl_->rerun.count(plugin)) {
    return FailedPrecondition("plugin " + plugin + " is not loaded for re-runs");
  }
  auto id = RequestId::Parse(r.id);
  if (!id.ok()) return id.status();
  host::ActionRequest a;
  a.id = {id->seq, id->index};
  a.action = r.action;
  a.args = r.args.is_object() ? r.args : nlohmann::json::object();
  a.deadline = r.deadline;
  impl_->sink.SetNow(r.vtime);  // no world, no clock: the request's own time
  auto routed = impl_->host->Route(r.action);
  if (!routed.ok()) return routed.status();
  if (*routed != plugin) {
    return FailedPrecondition("action " + r.action + " routes to " + *routed + ", not " + plugin +
                              ", in the replay host");
  }
  Status st = impl_->host->Dispatch(std::move(a));
  if (!st.ok()) return st;
  auto c = impl_->sink.Wait(r.id, impl_->timeout);
  if (!c.ok()) return c.status();
  RerunAnswer ans;
  ans.outcome = host::OutcomeName(c->outcome);
  ans.result = std::move(c->result);
  return ans;
}

}  // namespace hrc::core
