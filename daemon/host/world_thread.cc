// daemon/host/world_thread.cc — see world_thread.h.
#include "daemon/host/world_thread.h"

#include <pthread.h>

#include <utility>

namespace hrc::host {

WorldThread::WorldThread(const std::string& world) {
  thread_ = std::thread([this] { Loop(); });
  // Linux limits a thread name to 15 bytes.
  const std::string name = ("w:" + world).substr(0, 15);
  (void)pthread_setname_np(thread_.native_handle(), name.c_str());
}

WorldThread::~WorldThread() { Stop(); }

uint64_t WorldThread::Post(std::function<void()> fn) {
  {
    std::lock_guard<std::mutex> l(mu_);
    if (!stop_ && !OnThread()) {
      queue_.push_back(std::move(fn));
      const uint64_t ticket = ++posted_;
      cv_.notify_one();
      return ticket;
    }
  }
  // On the thread itself (a hook calling into its own world), or after Stop: run here.
  fn();
  return 0;
}

void WorldThread::Wait(uint64_t ticket) {
  if (ticket == 0) return;
  std::unique_lock<std::mutex> l(mu_);
  done_cv_.wait(l, [&] { return done_ >= ticket; });
}

void WorldThread::Stop() {
  {
    std::lock_guard<std::mutex> l(mu_);
    if (stop_) return;
    stop_ = true;
    cv_.notify_one();
  }
  if (thread_.joinable()) thread_.join();
}

void WorldThread::Loop() {
  std::unique_lock<std::mutex> l(mu_);
  for (;;) {
    cv_.wait(l, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and everything queued has run
    std::function<void()> fn = std::move(queue_.front());
    queue_.pop_front();
    l.unlock();
    fn();
    l.lock();
    ++done_;
    done_cv_.notify_all();
  }
}

}  // namespace hrc::host
