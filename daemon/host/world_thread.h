// daemon/host/world_thread.h — the thread a world plugin's code runs on (docs/architecture.md,
// "Threads of hrcd"; docs/plugins.md, "Worlds").
//
// Every hook of a world ("hrc.world/1": deliver, next_time, advance, resume), its
// start_action and its destroy run on the world's own thread, one call at a time, in the
// order they were issued. The core thread only hands records and times to it and waits for
// the answer: a physics step or a rendered frame never runs on the log's single writer, and
// the worlds of one cell step in parallel (PluginHost::AdvanceWorlds) while the log stays a
// function of the seeds — the fold sorts what they propose (docs/architecture.md, "The world
// protocol").
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace hrc::host {

class WorldThread {
 public:
  // Starts the thread, named for `world` in top/gdb ("w:" and the id's first 13 bytes).
  explicit WorldThread(const std::string& world);
  // Stop().
  ~WorldThread();
  WorldThread(const WorldThread&) = delete;
  WorldThread& operator=(const WorldThread&) = delete;

  // Queues `fn` to run on the thread, after everything queued before it. [thread-safe]
  // Returns a ticket for Wait. From the thread itself `fn` runs at once (a hook that calls
  // back into its own world must not wait for itself).
  uint64_t Post(std::function<void()> fn);
  // Returns once the call with `ticket` (and all before it) has run. [thread-safe]
  void Wait(uint64_t ticket);
  // Post, then Wait. [thread-safe]
  void Call(std::function<void()> fn) { Wait(Post(std::move(fn))); }

  // Whether the caller is this thread.
  bool OnThread() const { return std::this_thread::get_id() == thread_.get_id(); }

  // Runs what is queued, then joins the thread. Later Posts run at once on the caller.
  void Stop();

 private:
  void Loop();

  std::mutex mu_;
  std::condition_variable cv_;               // work for the thread, or stop
  std::condition_variable done_cv_;          // a call finished
  std::deque<std::function<void()>> queue_;  // guarded by mu_
  uint64_t posted_ = 0;                      // tickets handed out, guarded by mu_
  uint64_t done_ = 0;                        // calls finished (in ticket order), guarded by mu_
  bool stop_ = false;                        // guarded by mu_
  std::thread thread_;
};

}  // namespace hrc::host
