// daemon/host/plugin_host.cc — loading plugins (dlopen, checks, hashes), the host
// services each instance gets, dispatch on a bounded worker pool, the request table,
// and the wall-clock watchdog. Contracts: plugin_host.h and hrc/plugin.h.
#include "daemon/host/plugin_host.h"

#include <dlfcn.h>
#include <openssl/evp.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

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

// The error line a plugin logs during its own failing start_action call (the SDK logs an
// exception's what() there): put into the failure the host records. Per thread, because
// start calls run on several workers at once.
struct StartCapture {
  const void* plugin = nullptr;
  std::string error;
};
thread_local StartCapture* t_start_capture = nullptr;

std::string ModeString(mode_t mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(mode & 07777));
  return buf;
}

const char* StatusName(hrc_status s) {
  switch (s) {
    case HRC_OK:
      return "HRC_OK";
    case HRC_E_INVALID_ARGUMENT:
      return "HRC_E_INVALID_ARGUMENT";
    case HRC_E_NOT_FOUND:
      return "HRC_E_NOT_FOUND";
    case HRC_E_PERMISSION:
      return "HRC_E_PERMISSION";
    case HRC_E_UNAVAILABLE:
      return "HRC_E_UNAVAILABLE";
    case HRC_E_UNSUPPORTED:
      return "HRC_E_UNSUPPORTED";
    case HRC_E_INTERNAL:
      return "HRC_E_INTERNAL";
  }
  return "unknown status";
}

// A C string list from a descriptor (NULL-terminated; NULL = empty). Bounded so that a
// missing terminator in a broken plugin cannot run away.
Result<std::vector<std::string>> ReadList(const char* const* list, const std::string& what,
                                          const std::string& file) {
  std::vector<std::string> out;
  if (list == nullptr) return out;
  for (size_t i = 0; list[i] != nullptr; ++i) {
    if (i >= 4096) {
      return InvalidArgument("plugin file " + file + ": descriptor " + what +
                             " list has no NULL terminator within 4096 entries");
    }
    if (list[i][0] == '\0') {
      return InvalidArgument("plugin file " + file + ": descriptor " + what + " entry " +
                             std::to_string(i) + " is empty");
    }
    out.emplace_back(list[i]);
  }
  return out;
}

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

bool KnownKind(std::string_view k) {
  return k == HRC_KIND_PERCEPTION || k == HRC_KIND_ALLOCATION || k == HRC_KIND_MOTION ||
         k == HRC_KIND_SPEECH || k == HRC_KIND_WORLD;
}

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

Status CheckPluginFile(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    return NotFound("plugin file " + file.string() + ": cannot stat: " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return InvalidArgument("plugin file " + file.string() + " is not a regular file");
  }
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
    return FailedPrecondition("plugin file " + file.string() + " has mode " +
                              ModeString(st.st_mode) +
                              ": writable by group or others, so another user could replace "
                              "the code hrcd runs; refusing it. Fix: chmod go-w " +
                              file.string());
  }
  return Status::Ok();
}

Result<std::string> FileSha256(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return NotFound("cannot open " + file.string() + " to hash it");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx);
    return Internal("OpenSSL SHA-256 init failed");
  }
  char buf[65536];
  while (in) {
    in.read(buf, sizeof buf);
    std::streamsize n = in.gcount();
    if (n > 0) EVP_DigestUpdate(ctx, buf, static_cast<size_t>(n));
  }
  if (in.bad()) {
    EVP_MD_CTX_free(ctx);
    return DataLoss("read error while hashing " + file.string());
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int md_len = 0;
  EVP_DigestFinal_ex(ctx, md, &md_len);
  EVP_MD_CTX_free(ctx);
  static const char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < md_len; ++i) {
    hex.push_back(kHex[md[i] >> 4]);
    hex.push_back(kHex[md[i] & 15]);
  }
  return hex;
}

class PluginHost::Impl {
 public:
  enum class Health { kOk, kUnhealthy, kDisabled };

  // One loaded library (dlopen handle, descriptor, init/deinit): ABI 1.1 lets it make
  // several instances.
  struct Library {
    std::string file;
    std::string id;  // the descriptor's id
    void* dl = nullptr;
    const hrc_plugin_descriptor* desc = nullptr;
    void (*deinit)(void) = nullptr;  // set once init succeeded (or there is none)
    bool inited = false;
  };

  // One instance of a library. Address-stable (held by unique_ptr); its `services.ctx`
  // points at it.
  struct Loaded {
    Impl* impl = nullptr;
    size_t index = 0;
    size_t lib = 0;   // index into libs_
    PluginInfo info;  // health/hangs fields are filled by List()
    std::set<std::string> event_types;
    std::set<std::string> actions;
    bool is_world = false;
    const hrc_plugin_descriptor* desc = nullptr;
    const hrc_plugin* inst = nullptr;
    // ABI 1.1: what the instance offers (hrc_plugin.get_extension; NULL for 1.0) and its
    // clock extension, and what the host tells it about itself.
    const void* (*get_extension)(const hrc_plugin*, const char*) = nullptr;
    const hrc_plugin_clock* clock = nullptr;
    std::string library_id;
    hrc_host_info host_info{};
    hrc_status (*start)(const hrc_plugin*, hrc_request_id, const char*, const char*, size_t,
                        hrc_vtime) = nullptr;
    void (*cancel)(const hrc_plugin*, hrc_request_id) = nullptr;
    const hrc_world* world = nullptr;
    std::string config_json;
    hrc_host services{};
    Health health = Health::kOk;  // guarded by Impl::mu_
    int hangs = 0;                // guarded by Impl::mu_
    int failures = 0;             // guarded by Impl::mu_
    int errors = 0;               // guarded by Impl::mu_
  };

  struct Pending {
    size_t plugin = 0;
    std::string action;
    VTime deadline = kNoTime;
    bool cancelled = false;
    std::chrono::steady_clock::time_point dispatched = std::chrono::steady_clock::now();
    // Set when start_action returned HRC_OK (ordinary plugins only): from then on the
    // watchdog waits answer_timeout for the completion.
    std::optional<std::chrono::steady_clock::time_point> accepted;
    bool hang_reported = false;
    // hrc.streaming/1: the plugin declared it waits on the world (until = kNoTime: the
    // next advance) — not in flight for the core, nor for the watchdog.
    bool waiting = false;
    VTime wait_until = kNoTime;
  };
  struct Job {
    RequestId id;
    size_t plugin;
    std::string action;
    std::string args;
    VTime deadline;
  };
  // A start_action call in progress, watched by the watchdog.
  struct Running {
    size_t plugin;
    RequestId id;
    std::chrono::steady_clock::time_point since;
    bool hung = false;  // counted by the watchdog; no longer "in flight"
    bool pooled = false;
  };

  Impl(HostOptions options, HostSink* sink) : options_(std::move(options)), sink_(sink) {}
  ~Impl() { Shutdown(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  Impl(Impl&&) = delete;
  Impl& operator=(Impl&&) = delete;

  Status Load();
  void StartThreads();
  // Validate(): Load checks every file and descriptor but creates no instance.
  bool validate_only_ = false;
  std::vector<PluginInfo> LoadedInfos() const {
    std::vector<PluginInfo> v;
    for (const auto& p : plugins_) v.push_back(p->info);
    return v;
  }
  void Shutdown();

  Status Dispatch(ActionRequest request);
  Status FailRequest(RequestId id, Outcome outcome, std::string reason, VTime vtime);
  size_t ExpireDeadlines(VTime now);
  VTime NextDeadline() const;
  size_t pending() const {
    std::lock_guard<std::mutex> l(mu_);
    return pending_.size();
  }
  size_t starts_in_flight() const {
    std::lock_guard<std::mutex> l(mu_);
    return starts_in_flight_;
  }
  Result<std::string> Route(const std::string& action) const;
  std::vector<PluginInfo> List() const;
  std::vector<std::string> Worlds() const;
  Result<Loaded*> World(const std::string& id);
  const void* PluginExtension(const std::string& plugin, const char* ext) const;
  std::vector<RequestId> Waiting() const;
  VTime NextWake() const;
  size_t AdvanceClock(VTime t);

 private:
  Status LoadFile(const std::filesystem::path& file);
  // Creates instance `id` of library `lib` (ABI 1.1: one of several), the last entry of
  // plugins_ (its config already set).
  Status CreateInstance(size_t lib, const std::string& id);
  Status CheckRoutes() const;
  Result<size_t> RouteIndex(const std::string& action) const;
  void RunStart(size_t plugin, RequestId id, const std::string& action, const std::string& args,
                VTime deadline, bool pooled);
  void WorkerLoop();
  void WatchdogLoop();
  // Removes `id` from pending_ and remembers it as expired. REQUIRES: mu_ held.
  void ExpireLocked(RequestId id);
  bool IsExpiredLocked(RequestId id) const { return expired_.count(id) != 0; }
  void Emit(Notice n) { sink_->OnHostNotice(std::move(n)); }

  // Host services (hrc_host function pointers). ctx is a Loaded*.
  static hrc_status SvcPropose(void* ctx, const char* type, const char* json, size_t len,
                               hrc_vtime vtime);
  static hrc_status SvcComplete(void* ctx, hrc_request_id id, hrc_outcome outcome, const char* json,
                                size_t len, hrc_vtime vtime);
  static void SvcLog(void* ctx, hrc_log_level level, const char* msg, size_t len);
  static const char* SvcConfig(void* ctx, size_t* len);
  static hrc_vtime SvcNow(void* ctx);
  static int SvcIsCancelled(void* ctx, hrc_request_id id);
  static hrc_status SvcFrameGet(void* ctx, uint64_t frame_id, hrc_frame* out);
  static void SvcFrameRelease(void* ctx, uint64_t frame_id);
  static const void* SvcGetExtension(void* ctx, const char* id);
  static hrc_status SvcWait(void* ctx, hrc_request_id id, hrc_vtime until);

  const HostOptions options_;
  HostSink* const sink_;  // not owned; outlives the host
  // Written only during Load (before threads start) and Shutdown (after they stop).
  std::vector<std::unique_ptr<Library>> libs_;
  std::vector<std::unique_ptr<Loaded>> plugins_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_;       // workers wait on it; guarded by mu_
  std::condition_variable watchdog_cv_;   // the watchdog sleeps on it
  std::map<RequestId, Pending> pending_;  // guarded by mu_
  std::set<RequestId> expired_;           // guarded by mu_
  std::deque<RequestId> expired_order_;   // guarded by mu_; oldest first
  std::deque<Job> queue_;                 // guarded by mu_
  std::map<uint64_t, Running> running_;   // guarded by mu_; by call token
  uint64_t next_token_ = 0;               // guarded by mu_
  size_t starts_in_flight_ = 0;           // guarded by mu_
  bool stopping_ = false;                 // guarded by mu_
  std::atomic<bool> closed_{false};       // plugin calls refused once set
  std::vector<std::thread> workers_;
  std::thread watchdog_;
};

// --- Loading ----------------------------------------------------------------------------

Status PluginHost::Impl::Load() {
  std::vector<std::filesystem::path> files;
  for (const auto& dir : options_.plugin_dirs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
      return NotFound("plugin directory " + dir.string() +
                      " (from the config's plugin directories) does not exist or is not a "
                      "directory");
    }
    struct stat st {};
    if (::stat(dir.c_str(), &st) == 0 && (st.st_mode & S_IWOTH) && !(st.st_mode & S_ISVTX)) {
      return FailedPrecondition("plugin directory " + dir.string() + " has mode " +
                                ModeString(st.st_mode) +
                                ": writable by others, so anyone could add a plugin; refusing "
                                "it. Fix: chmod o-w " +
                                dir.string());
    }
    std::vector<std::filesystem::path> here;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      if (e.path().extension() == ".so" && e.is_regular_file(ec)) here.push_back(e.path());
    }
    if (ec) return Unavailable("listing plugin directory " + dir.string() + ": " + ec.message());
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  files.insert(files.end(), options_.plugin_files.begin(), options_.plugin_files.end());
  for (const auto& f : files) HRC_RETURN_IF_ERROR(LoadFile(std::filesystem::absolute(f)));
  // Config for a plugin that is not loaded is allowed (optional plugins); an instance of a
  // library that is not loaded is a mistake.
  for (const auto& [id, section] : options_.plugin_config) {
    if (!section.is_object() || !section.contains("instance_of")) continue;
    const nlohmann::json& of = section["instance_of"];
    const bool known = of.is_string() &&
                       std::any_of(libs_.begin(), libs_.end(),
                                   [&](const auto& l) { return l->id == of.get<std::string>(); });
    if (!known) {
      return NotFound("config section of plugin '" + id + "': instance_of " + of.dump() +
                      " names no loaded plugin library; name the id of a library in the plugin "
                      "directories (docs/plugins.md, \"Instances\")");
    }
  }
  return CheckRoutes();
}

Status PluginHost::Impl::LoadFile(const std::filesystem::path& file) {
  const std::string f = file.string();
  HRC_RETURN_IF_ERROR(CheckPluginFile(file));
  Result<std::string> hash = FileSha256(file);
  if (!hash.ok()) return hash.status();

  auto lib = std::make_unique<Library>();
  lib->file = f;
  lib->dl = ::dlopen(f.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (lib->dl == nullptr) {
    const char* e = ::dlerror();
    return InvalidArgument("plugin file " + f + ": dlopen failed: " + (e ? e : "unknown error"));
  }
  // From here on libs_ owns the handle, so Shutdown closes it on failure.
  Library* lp = lib.get();
  const size_t lib_index = libs_.size();
  libs_.push_back(std::move(lib));

  void* sym = ::dlsym(lp->dl, HRC_PLUGIN_ENTRY_SYMBOL);
  if (sym == nullptr) {
    return InvalidArgument("plugin file " + f +
                           " exports no symbol " HRC_PLUGIN_ENTRY_SYMBOL
                           ": not an hrcd plugin (build it with hrc_add_plugin, "
                           "docs/plugins.md)");
  }
  auto entry = reinterpret_cast<hrc_plugin_entry_fn>(sym);
  const hrc_plugin_descriptor* d = entry();
  if (d == nullptr)
    return InvalidArgument("plugin file " + f + ": hrc_plugin_entry() returned NULL");
  constexpr size_t kVersionEnd = offsetof(hrc_plugin_descriptor, abi_minor) + sizeof(uint32_t);
  if (d->size < kVersionEnd) {
    return InvalidArgument("plugin file " + f + ": descriptor size " + std::to_string(d->size) +
                           " is too small to hold an ABI version");
  }
  PluginInfo info;
  info.file = f;
  info.sha256 = *hash;
  info.abi_major = d->abi_major;
  info.abi_minor = d->abi_minor;
  if (d->abi_major != HRC_ABI_MAJOR) {
    return FailedPrecondition(
        "plugin file " + f + " was built for plugin ABI " + std::to_string(d->abi_major) + "." +
        std::to_string(d->abi_minor) + ", but this hrcd speaks plugin ABI " +
        std::to_string(HRC_ABI_MAJOR) + "." + std::to_string(HRC_ABI_MINOR) +
        "; major versions must match. Rebuild the plugin against the hrc " +
        std::to_string(HRC_ABI_MAJOR) + ".x SDK, or remove it from the plugin directory");
  }
  constexpr size_t kV10End = offsetof(hrc_plugin_descriptor, create) + sizeof(void*);
  if (d->size < kV10End) {
    return InvalidArgument("plugin file " + f + ": descriptor size " + std::to_string(d->size) +
                           " is smaller than ABI 1.0's " + std::to_string(kV10End));
  }
  if (d->id == nullptr || d->id[0] == '\0' || d->version == nullptr || d->kind == nullptr ||
      d->create == nullptr) {
    return InvalidArgument("plugin file " + f + ": descriptor lacks id, version, kind or create");
  }
  lp->desc = d;
  lp->id = d->id;
  info.id = d->id;
  info.version = d->version;
  info.kind = d->kind;
  info.description = d->description ? d->description : "";
  if (!KnownKind(info.kind)) {
    return InvalidArgument("plugin file " + f + " (" + info.id + ") has kind '" + info.kind +
                           "'; this hrcd knows " HRC_KIND_PERCEPTION ", " HRC_KIND_ALLOCATION
                           ", " HRC_KIND_MOTION ", " HRC_KIND_SPEECH ", " HRC_KIND_WORLD);
  }
  for (size_t i = 0; i < lib_index; ++i) {
    if (libs_[i]->id == lp->id) {
      return FailedPrecondition("plugin id '" + lp->id + "' is declared by both " + libs_[i]->file +
                                " and " + f + "; remove one from the plugin directories");
    }
  }
  Result<std::vector<std::string>> ev = ReadList(d->event_types, "event_types", f);
  if (!ev.ok()) return ev.status();
  Result<std::vector<std::string>> ac = ReadList(d->actions, "actions", f);
  if (!ac.ok()) return ac.status();
  info.event_types = *ev;
  info.actions = *ac;

  // ABI 1.1 fields, read only when the descriptor's size covers them (a 1.0 descriptor is
  // 72 bytes: one instance, no init/deinit).
  constexpr size_t kV11End = offsetof(hrc_plugin_descriptor, reserved) + sizeof(uint32_t);
  const bool v11 = d->size >= kV11End;
  const uint32_t max_instances = v11 ? std::max<uint32_t>(1, d->max_instances) : 1;
  // The instances: every config section naming this library in instance_of (by id, in
  // the config's order), or else one with the library's own id.
  std::vector<std::pair<std::string, const nlohmann::json*>> instances;
  for (const auto& [id, section] : options_.plugin_config) {
    if (section.is_object() && section.contains("instance_of") &&
        section["instance_of"] == lp->id) {
      instances.emplace_back(id, &section);
    }
  }
  if (instances.empty()) {
    auto cfg = options_.plugin_config.find(lp->id);
    instances.emplace_back(lp->id, cfg == options_.plugin_config.end() ? nullptr : &cfg->second);
  } else if (instances.size() > max_instances) {
    std::string names;
    for (const auto& [id, c] : instances) names += (names.empty() ? "" : ", ") + id;
    return FailedPrecondition(
        "plugin file " + f + " (" + lp->id + ", ABI " + std::to_string(d->abi_major) + "." +
        std::to_string(d->abi_minor) + ") makes at most " + std::to_string(max_instances) +
        " instance(s), but the cell configures " + std::to_string(instances.size()) + " (" + names +
        "); remove some, or raise the library's max_instances (docs/plugins.md, " +
        "\"Instances\")");
  }
  for (const auto& [id, c] : instances) {
    for (const auto& other : plugins_) {
      if (other->info.id == id) {
        return FailedPrecondition("plugin instance id '" + id + "' (of " + lp->id + ", " + f +
                                  ") is also the id of " + other->info.file +
                                  "; give the instance another id in the cell's plugins:");
      }
    }
    if (c != nullptr && !c->is_object()) {
      return InvalidArgument("config section of plugin '" + id +
                             "' must be a mapping (JSON object), got a " + c->type_name());
    }
  }
  // init once per load, before any create (not for Validate: nothing is created).
  if (!validate_only_) {
    if (v11 && d->init != nullptr) {
      hrc_status s = d->init(f.c_str());
      if (s != HRC_OK) {
        return FailedPrecondition("plugin file " + f + " (" + lp->id + "): init returned " +
                                  StatusName(s) + "; it refuses to load");
      }
    }
    lp->inited = true;
    lp->deinit = v11 ? d->deinit : nullptr;
  }
  for (const auto& [id, c] : instances) {
    auto p = std::make_unique<Loaded>();
    p->impl = this;
    p->index = plugins_.size();
    p->lib = lib_index;
    p->desc = d;
    p->info = info;
    p->info.id = id;
    if (id != lp->id) p->info.instance_of = lp->id;
    p->library_id = lp->id;
    p->event_types.insert(ev->begin(), ev->end());
    p->actions.insert(ac->begin(), ac->end());
    p->is_world = p->info.kind == HRC_KIND_WORLD;
    if (c != nullptr) {
      nlohmann::json section = *c;
      section.erase("instance_of");
      p->config_json = section.dump();
    } else {
      p->config_json = "{}";
    }
    plugins_.push_back(std::move(p));
    if (validate_only_) continue;  // PluginHost::Validate: nothing is created
    HRC_RETURN_IF_ERROR(CreateInstance(lib_index, id));
  }
  return Status::Ok();
}

Status PluginHost::Impl::CreateInstance(size_t lib, const std::string& id) {
  Loaded* lp = plugins_.back().get();
  const Library& L = *libs_[lib];
  const hrc_plugin_descriptor* d = L.desc;
  const std::string& f = L.file;
  lp->host_info.size = sizeof(hrc_host_info);
  lp->host_info.instance_id = lp->info.id.c_str();
  lp->host_info.library_id = lp->library_id.c_str();
  lp->host_info.plugin_path = lp->info.file.c_str();
  lp->host_info.host_abi_major = HRC_ABI_MAJOR;
  lp->host_info.host_abi_minor = HRC_ABI_MINOR;

  lp->services.size = sizeof(hrc_host);
  lp->services.ctx = lp;
  lp->services.propose = &SvcPropose;
  lp->services.complete = &SvcComplete;
  lp->services.log = &SvcLog;
  lp->services.config = &SvcConfig;
  lp->services.now_vtime = &SvcNow;
  lp->services.is_cancelled = &SvcIsCancelled;
  lp->services.frame_get = &SvcFrameGet;
  lp->services.frame_release = &SvcFrameRelease;
  lp->services.get_extension = &SvcGetExtension;

  const std::string who =
      id == L.id ? "plugin '" + id + "'" : "plugin instance '" + id + "' of '" + L.id + "'";
  const hrc_plugin* inst = d->create(&lp->services);
  if (inst == nullptr) {
    return Internal(who + " (" + f + "): create() returned NULL; its log messages above say why");
  }
  lp->inst = inst;
  constexpr size_t kInstV10 = offsetof(hrc_plugin, world) + sizeof(void*);
  constexpr size_t kInstMin = offsetof(hrc_plugin, destroy) + sizeof(void*);
  constexpr size_t kInstV11 = offsetof(hrc_plugin, get_extension) + sizeof(void*);
  if (inst->size < kInstMin || inst->start_action == nullptr || inst->destroy == nullptr) {
    return InvalidArgument(who + " (" + f + "): instance lacks start_action or destroy");
  }
  lp->start = inst->start_action;
  lp->cancel = inst->cancel;
  if (inst->size >= kInstV10) lp->world = inst->world;
  // A 1.0 instance is 48 bytes: get_extension is not there to read.
  if (inst->size >= kInstV11) lp->get_extension = inst->get_extension;
  if (lp->get_extension != nullptr) {
    const auto* clock =
        static_cast<const hrc_plugin_clock*>(lp->get_extension(inst, HRC_EXT_CLOCK));
    constexpr size_t kClockEnd = offsetof(hrc_plugin_clock, advanced) + sizeof(void*);
    if (clock != nullptr && clock->size >= kClockEnd && clock->advanced != nullptr) {
      lp->clock = clock;
    }
  }
  if (lp->is_world) {
    constexpr size_t kWorldV10 = offsetof(hrc_world, resume) + sizeof(void*);
    const hrc_world* w = lp->world;
    if (w == nullptr || w->size < kWorldV10 || !w->deliver || !w->next_time || !w->advance ||
        !w->resume) {
      return InvalidArgument(who + " (" + f +
                             ") has kind " HRC_KIND_WORLD
                             " but its instance lacks the world hooks (deliver, next_time, "
                             "advance, resume)");
    }
  } else {
    lp->world = nullptr;
  }
  nlohmann::json detail = lp->info.ToJson();
  for (const char* k : {"health", "hangs", "failures", "errors", "routes", "serves", "in_flight"}) {
    detail.erase(k);
  }
  Emit(
      Notice{NoticeKind::kLoaded, lp->info.id, std::nullopt,
             (id == L.id ? "loaded plugin " + id : "loaded plugin instance " + id + " of " + L.id) +
                 " " + lp->info.version + " (" + lp->info.kind + ") from " + f,
             std::move(detail)});
  return Status::Ok();
}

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

void PluginHost::Impl::StartThreads() {
  int n = std::max(1, options_.workers);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { WorkerLoop(); });
  watchdog_ = std::thread([this] { WatchdogLoop(); });
}

void PluginHost::Impl::Shutdown() {
  std::vector<std::pair<size_t, RequestId>> to_cancel;
  {
    std::lock_guard<std::mutex> l(mu_);
    if (stopping_ && workers_.empty() && !watchdog_.joinable() && plugins_.empty() &&
        libs_.empty()) {
      return;
    }
    stopping_ = true;
    for (const Job& j : queue_) pending_.erase(j.id);
    queue_.clear();
    for (auto& [id, p] : pending_) {
      p.cancelled = true;
      to_cancel.emplace_back(p.plugin, id);
    }
    pending_.clear();
  }
  closed_ = true;
  work_cv_.notify_all();
  watchdog_cv_.notify_all();
  for (const auto& [plugin, id] : to_cancel) {
    const Loaded& p = *plugins_[plugin];
    if (p.cancel) p.cancel(p.inst, id.ToC());
  }
  for (auto& t : workers_) t.join();
  workers_.clear();
  if (watchdog_.joinable()) watchdog_.join();
  // Destroy in reverse load order, then unload.
  for (auto it = plugins_.rbegin(); it != plugins_.rend(); ++it) {
    Loaded& p = **it;
    if (p.inst != nullptr) p.inst->destroy(p.inst);
    p.inst = nullptr;
  }
  plugins_.clear();
  // deinit after the last instance of a library is destroyed, then unload (ABI 1.1).
  for (auto it = libs_.rbegin(); it != libs_.rend(); ++it) {
    Library& L = **it;
    if (L.inited && L.deinit != nullptr) L.deinit();
    L.inited = false;
    if (L.dl != nullptr) ::dlclose(L.dl);
    L.dl = nullptr;
  }
  libs_.clear();
}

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
    RunStart(p.index, request.id, request.action, args, request.deadline, /*pooled=*/false);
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
      hangs.push_back(Hang{plugin, id, p.hangs, disable, unanswered, std::move(action)});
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
    if (hangs.empty()) continue;
    l.unlock();
    for (const Hang& h : hangs) {
      const Loaded& p = *plugins_[h.plugin];
      std::string ms = std::to_string(options_.hang_timeout.count());
      if (h.unanswered) {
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
                    h.id,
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

hrc_status PluginHost::Impl::SvcFrameGet(void* ctx, uint64_t frame_id, hrc_frame* out) {
  (void)ctx;
  (void)frame_id;
  (void)out;
  return HRC_E_UNSUPPORTED;
}

void PluginHost::Impl::SvcFrameRelease(void* ctx, uint64_t frame_id) {
  (void)ctx;
  (void)frame_id;
}

const void* PluginHost::Impl::SvcGetExtension(void* ctx, const char* id) {
  auto* p = static_cast<Loaded*>(ctx);
  if (id == nullptr) return nullptr;
  const std::string_view e(id);
  if (e == HRC_EXT_HOST_INFO) return &p->host_info;
  if (e == HRC_EXT_STREAMING) {
    static const hrc_host_streaming kStreaming = {sizeof(hrc_host_streaming), &SvcWait};
    return &kStreaming;
  }
  return nullptr;  // unknown id or revision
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
std::vector<RequestId> PluginHost::Waiting() const { return impl_->Waiting(); }
VTime PluginHost::NextWake() const { return impl_->NextWake(); }
size_t PluginHost::AdvanceClock(VTime t) { return impl_->AdvanceClock(t); }

Status PluginHost::Deliver(const std::string& world, const nlohmann::json& record) {
  auto w = impl_->World(world);
  if (!w.ok()) return w.status();
  std::string s = record.dump();
  (*w)->world->deliver((*w)->inst, s.data(), s.size());
  return Status::Ok();
}

Result<std::optional<VTime>> PluginHost::NextTime(const std::string& world) {
  auto w = impl_->World(world);
  if (!w.ok()) return w.status();
  hrc_vtime t = 0;
  if ((*w)->world->next_time((*w)->inst, &t) == 0) return std::optional<VTime>();
  return std::optional<VTime>(t);
}

Status PluginHost::Advance(const std::string& world, VTime t) {
  auto w = impl_->World(world);
  if (!w.ok()) return w.status();
  (*w)->world->advance((*w)->inst, t);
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
  std::string s = own_events.dump();
  (*w)->world->resume((*w)->inst, last_vtime, s.data(), s.size());
  return Status::Ok();
}

}  // namespace hrc::host
