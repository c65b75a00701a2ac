// daemon/core/core.h — the core of hrcd: the one writer.
//
// Data flow (docs/architecture.md): plugins, the world, timers and socket clients propose
// inputs into one bounded queue; the core thread assigns seqs and timestamps,
// appends each input with its derived step record in one group commit, folds
// the task model at once, and releases effects (dispatches, world deliveries,
// socket replies, subscriber notifications, the published state) only after the
// store's durable watermark covers them. Virtual time (world protocol) advances
// only when the core is quiescent. Open() resumes from the newest valid
// snapshot and the log tail after any crash.
//
// Threads: Run() is the core thread. HostSink and rpc::Backend methods are
// [thread-safe] and never block on the core thread (Backend::Control answers
// through its callback). Stop() may be called from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "daemon/core/config.h"
#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "daemon/host/plugin_host.h"
#include "daemon/model/model.h"
#include "daemon/rpc/backend.h"
#include "daemon/rpc/server.h"
#include "store/store.h"

namespace hrc::core {

struct CoreOptions {
  bool new_run = false;   // --new-run: append a new run start even if the model differs
  bool serve = true;      // start the socket server (tests of the loop alone: false)
};

class Core final : public host::HostSink, public rpc::Backend {
 public:
  // Opens the store, loads the cell's model, folds the log (newest valid
  // snapshot + tail), loads the plugins, writes a run start when the log has
  // none (or options.new_run), resumes the world and in-flight actions, and
  // starts the socket server. kFailedPrecondition when the recorded model
  // differs from the configured one (the message says how to begin a new run).
  static Result<std::unique_ptr<Core>> Open(const DaemonConfig& config,
                                            const CoreOptions& options);
  ~Core() override;
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;
  Core(Core&&) = delete;
  Core& operator=(Core&&) = delete;

  // The core loop, on the calling thread, until Stop(): then stop accepting,
  // drain the queue, sync, snapshot, write shutdown, close. Ok on a clean stop;
  // the store's error if it failed (the daemon must then exit non-zero).
  ::hrc::Status Run();
  // Ask Run() to finish. [thread-safe]
  void Stop();

  // Whether the model reached a final state (published, durable). [thread-safe]
  bool finished() const { return finished_.load(); }

  // host::HostSink — [thread-safe], never blocks on the core thread.
  void OnProposal(host::Proposal p) override;
  void OnCompletion(host::Completion c) override;
  void OnHostNotice(host::Notice n) override;
  host::VTime NowVtime() const override { return now_.load(); }

  // rpc::Backend — [thread-safe].
  Result<nlohmann::json> Status() override;
  Result<rpc::JsonText> StateGet() override;
  Result<rpc::JsonText> StateAt(uint64_t seq) override;
  Result<std::vector<rpc::Event>> EventsRange(uint64_t from, uint64_t to,
                                              uint64_t limit) override;
  Result<rpc::JsonText> ModelGet(ModelFormat format) override;
  Result<rpc::JsonText> PluginsList() override;
  Result<rpc::Subscription> Subscribe(std::shared_ptr<rpc::EventSink> sink) override;
  void Unsubscribe(rpc::SubscriptionId id) override;
  void Control(rpc::ControlRequest request, rpc::ControlDone done) override;

  class Impl;

 private:
  explicit Core(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::atomic<int64_t> now_{0};
  std::atomic<bool> finished_{false};
  friend class Impl;
};

// The whole client-visible form of a record: {"seq","type","class","wall_ns","payload"}.
nlohmann::json EventJson(const store::Record& r);

// Snapshot key: model hash, state schema and daemon version.
std::string SnapshotKey(const std::string& model_hash);
// Key of the core's checkpoint written beside each snapshot (docs/events.md, "Checkpoint").
std::string CheckpointKey();

// The plugin host's options for `config`: plugin dirs, config sections, routes, watchdog.
host::HostOptions HostOptionsOf(const DaemonConfig& config);
// Loads and checks every plugin as a start would (file, descriptor, ABI major, kind, config
// section, routes) and that the cell's world is a loaded hrc.world/1 plugin, without
// creating an instance or anything on disk. Used by Core::Open before the store opens, and
// by `hrcd --check-config`.
Result<std::vector<host::PluginInfo>> ValidatePlugins(const DaemonConfig& config);

}  // namespace hrc::core
