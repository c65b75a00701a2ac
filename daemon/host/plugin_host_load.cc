// daemon/host/plugin_host_load.cc — loading plugins: the file checks and hash, dlopen, the
// descriptor checks, init, instances and their config, routes; the worker and watchdog
// threads; shutdown. Contracts: plugin_host.h and hrc/plugin.h (docs/plugins.md).
#include <dlfcn.h>
#include <openssl/evp.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "daemon/host/plugin_host.h"
#include "daemon/host/plugin_host_internal.h"

namespace hrc::host {

namespace {

std::string ModeString(mode_t mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(mode & 07777));
  return buf;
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

bool KnownKind(std::string_view k) {
  return k == HRC_KIND_PERCEPTION || k == HRC_KIND_ALLOCATION || k == HRC_KIND_MOTION ||
         k == HRC_KIND_SPEECH || k == HRC_KIND_WORLD;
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
    const auto* sinkx =
        static_cast<const hrc_plugin_frames_sink*>(lp->get_extension(inst, HRC_EXT_FRAMES_SINK));
    constexpr size_t kSinkEnd = offsetof(hrc_plugin_frames_sink, frames_ready) + sizeof(void*);
    if (sinkx != nullptr && sinkx->size >= kSinkEnd && sinkx->frames_ready != nullptr) {
      lp->frames_sink = sinkx;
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
    lp->thread = std::make_unique<WorldThread>(lp->info.id);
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
    if (p.inst != nullptr) {
      // A world is destroyed on its own thread (resources bound to the thread its hooks
      // ran on, such as a rendering context, are released there), then the thread ends.
      if (p.thread) {
        p.thread->Call([&p] { p.inst->destroy(p.inst); });
      } else {
        p.inst->destroy(p.inst);
      }
    }
    if (p.thread) p.thread->Stop();
    p.inst = nullptr;
    frames_.RemoveSubscriber(p.info.id);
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

}  // namespace hrc::host
