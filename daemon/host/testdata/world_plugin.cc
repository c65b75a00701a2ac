// daemon/host/testdata/world_plugin.cc — a tiny "hrc.world/1" plugin for the host's
// world pass-through test. w.wait {delay} is answered `delay` ns after the virtual time
// it was started at; a delivered record {"tick_at": t} schedules a "test.tick" proposal
// at t; w.state answers at once with what it has seen (deliveries, resume data, the names
// of the threads each hook ran on). A delivered {"rendezvous": n} makes the next advance
// wait (up to 10 s of wall time) until n instances of this library are inside advance at
// once, and w.state says whether they met: worlds that step one after the other never do.
#include <pthread.h>

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hrc/plugin.hpp"

namespace {

std::string ThreadName() {
  char name[16] = {0};
  pthread_getname_np(pthread_self(), name, sizeof name);
  return name;
}

// Shared by every instance of the library.
std::mutex g_mu;
std::condition_variable g_cv;
int g_inside = 0;  // instances inside a rendezvous advance, guarded by g_mu

class World final : public hrc::sdk::Plugin {
 public:
  using Plugin::Plugin;
  static constexpr uint32_t kMaxInstances = 2;

  void StartAction(const hrc::sdk::Request& r) override {
    auto args = nlohmann::json::parse(r.args);
    std::lock_guard<std::mutex> l(mu_);
    threads_["start_action"] = ThreadName();
    if (r.action == "w.wait") {
      hrc_vtime at = host().Now() + args.value("delay", int64_t{0});
      answers_.emplace(at, r.id);
    } else {
      nlohmann::json s{{"delivered", delivered_},
                       {"resumed_last", resumed_last_},
                       {"resumed_events", resumed_events_},
                       {"threads", threads_},
                       {"met", met_}};
      host().Complete(r.id, HRC_OUTCOME_OK, s.dump(), host().Now());
    }
  }
  void Deliver(std::string_view record) override {
    auto j = nlohmann::json::parse(record);
    std::lock_guard<std::mutex> l(mu_);
    ++delivered_;
    threads_["deliver"] = ThreadName();
    if (j.contains("rendezvous")) rendezvous_ = j["rendezvous"].get<int>();
    if (j.contains("tick_at")) ticks_.push_back(j["tick_at"].get<hrc_vtime>());
  }
  std::optional<hrc_vtime> NextTime() override {
    std::lock_guard<std::mutex> l(mu_);
    threads_["next_time"] = ThreadName();
    std::optional<hrc_vtime> t;
    if (!answers_.empty()) t = answers_.begin()->first;
    for (hrc_vtime k : ticks_) {
      if (!t || k < *t) t = k;
    }
    return t;
  }
  void Advance(hrc_vtime t) override {
    std::lock_guard<std::mutex> l(mu_);
    threads_["advance"] = ThreadName();
    if (rendezvous_ > 0) {
      std::unique_lock<std::mutex> g(g_mu);
      ++g_inside;
      g_cv.notify_all();
      met_ = g_cv.wait_for(g, std::chrono::seconds(10), [&] { return g_inside >= rendezvous_; });
      rendezvous_ = 0;
    }
    for (auto it = answers_.begin(); it != answers_.end() && it->first == t;) {
      host().Complete(it->second, HRC_OUTCOME_OK, "{\"waited\":true}", t);
      it = answers_.erase(it);
    }
    for (auto it = ticks_.begin(); it != ticks_.end();) {
      if (*it == t) {
        host().Propose("test.tick", "{\"at\":" + std::to_string(t) + "}", t);
        it = ticks_.erase(it);
      } else {
        ++it;
      }
    }
  }
  void Resume(hrc_vtime last, std::string_view events) override {
    std::lock_guard<std::mutex> l(mu_);
    threads_["resume"] = ThreadName();
    resumed_last_ = last;
    resumed_events_ = static_cast<int>(nlohmann::json::parse(events).size());
  }

 private:
  std::mutex mu_;
  std::multimap<hrc_vtime, hrc_request_id> answers_;  // guarded by mu_
  std::vector<hrc_vtime> ticks_;                      // guarded by mu_
  int delivered_ = 0;                                 // guarded by mu_
  hrc_vtime resumed_last_ = -1;                       // guarded by mu_
  int resumed_events_ = -1;                           // guarded by mu_
  std::map<std::string, std::string> threads_;        // hook -> thread name, guarded by mu_
  int rendezvous_ = 0;                                // guarded by mu_
  bool met_ = false;                                  // guarded by mu_
};

constexpr const char* kEvents[] = {"test.tick", nullptr};
constexpr const char* kActions[] = {"w.wait", "w.state", nullptr};

}  // namespace

HRC_PLUGIN(World, "test.world", "0.0.1", HRC_KIND_WORLD, kEvents, kActions,
           "plugin_host_test's world")
