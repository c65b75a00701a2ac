// daemon/host/plugin_host_internal.h — private to daemon/host: the state of PluginHost
// (PluginHost::Impl) and what its files share: plugin_host.cc (names, routing, the public
// PluginHost), plugin_host_load.cc (dlopen, descriptor checks, instances, threads, shutdown),
// plugin_host_dispatch.cc (dispatch, the worker pool, the request table, the watchdog),
// plugin_host_services.cc (the hrc_host services and the ABI 1.1 extensions).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cell/cell.h"
#include "daemon/host/plugin_host.h"
#include "daemon/host/world_thread.h"

namespace hrc::host {

// The error line a plugin logs during its own failing start_action call (the SDK logs an
// exception's what() there): put into the failure the host records. Per thread, because
// start calls run on several workers at once.
struct StartCapture {
  const void* plugin = nullptr;
  std::string error;
};
inline thread_local StartCapture* t_start_capture = nullptr;

inline const char* StatusName(hrc_status s) {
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
    const hrc_plugin_frames_sink* frames_sink = nullptr;  // hrc.frames-sink/1, or none
    std::string library_id;
    hrc_host_info host_info{};
    hrc_status (*start)(const hrc_plugin*, hrc_request_id, const char*, const char*, size_t,
                        hrc_vtime) = nullptr;
    void (*cancel)(const hrc_plugin*, hrc_request_id) = nullptr;
    const hrc_world* world = nullptr;
    // A world's own thread: its hooks, start_action and destroy run there (world_thread.h).
    std::unique_ptr<WorldThread> thread;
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
  FrameService& frames() { return frames_; }
  size_t NotifyFrames();
  uint64_t FlushFrameDrops();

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
  // hrc.cell/1: options_.cell_json and its SHA-256. ctx is a Loaded*.
  static const char* SvcCellDescription(void* ctx, size_t* len);
  static const char* SvcCellSha256(void* ctx);
  // hrc.frames/1 (plugin_host_frames.cc). ctx is a Loaded*.
  static hrc_status SvcAddCamera(void* ctx, const hrc_camera_desc* desc);
  static uint32_t SvcSubscribers(void* ctx, const char* camera);
  static hrc_status SvcAcquire(void* ctx, const char* camera, hrc_frame_buffer* out);
  static hrc_status SvcPublish(void* ctx, uint64_t slot, hrc_vtime vtime, const double* pose,
                               uint64_t* frame_id);
  static hrc_status SvcAbandon(void* ctx, uint64_t slot);
  static hrc_status SvcSubscribe(void* ctx, const char* camera);
  static hrc_status SvcUnsubscribe(void* ctx, const char* camera);
  static hrc_status SvcNext(void* ctx, const char* camera, uint64_t* frame_id);
  static hrc_status SvcCamera(void* ctx, const char* camera, hrc_camera_desc* out);
  static const char* SvcCameraAt(void* ctx, uint32_t index);
  static const hrc_host_frames kFramesExt;
  // A failed frames call logged for the plugin (a kLog notice at WARN), its status returned.
  hrc_status FramesError(const Loaded& p, const Status& s);

  const HostOptions options_;
  const std::string cell_sha256_ =
      options_.cell_json.empty() ? "" : cell::Sha256Hex(options_.cell_json);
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
  // The frame rings (daemon/host/frames.h). ~Impl destroys every instance (Shutdown) before
  // any member, so no plugin outlives the slots it may still read.
  FrameService frames_{options_.frames};
};

}  // namespace hrc::host
