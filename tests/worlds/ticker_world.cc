// tests/worlds/ticker_world.cc — "test.ticker", a tiny hrc.world/1 plugin for the
// several-worlds scenario (tests/worlds_e2e_test.cc): beside another world it proposes the
// observation `ticker.tick {k}` at virtual time k * period_ms for k = 1..count, and nothing
// else. Config (the cell's `plugins: test.ticker:` section): period_ms (> 0), count.
// Unconfigured (no section), it schedules nothing.
//
// World protocol (docs/architecture.md, "The world protocol"): NextTime is the next tick's
// time; Advance(t) proposes every tick due at or before t; Resume counts this world's own
// recorded ticks and goes on after them (a tick lost with a torn tail is proposed again,
// never before the last virtual time; an event that is not its own tick is proposed back as
// `ticker.foreign {event}`). The action ticker.state answers {next}: the next k.
//
// Thread: the world hooks run on the core thread; a mutex guards the members because
// start_action is [thread-safe] by ABI.
#include <algorithm>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/plugin.hpp"

namespace {

using nlohmann::json;

class Ticker final : public hrc::sdk::Plugin {
 public:
  explicit Ticker(const hrc_host* h) : Plugin(h) {
    json cfg = json::parse(host().Config(), nullptr, false);
    if (!cfg.is_object() || !cfg.contains("period_ms")) return;  // not configured: idle
    if (!cfg["period_ms"].is_number_integer() || cfg["period_ms"].get<int64_t>() <= 0 ||
        !cfg.value("count", json(0)).is_number_integer() || cfg.value("count", 0) < 0) {
      throw std::runtime_error("test.ticker: config needs period_ms: N > 0 and count: K >= 0");
    }
    period_ns_ = cfg["period_ms"].get<int64_t>() * 1000000;
    count_ = cfg.value("count", 0);
  }

  void StartAction(const hrc::sdk::Request& r) override {
    std::lock_guard<std::mutex> l(mu_);
    json s = {{"next", next_}};
    host().Complete(r.id, HRC_OUTCOME_OK, s.dump(), host().Now());
  }
  std::optional<hrc_vtime> NextTime() override {
    std::lock_guard<std::mutex> l(mu_);
    if (period_ns_ == 0 || next_ > count_) return std::nullopt;
    return std::max<hrc_vtime>(next_ * period_ns_, not_before_);
  }
  void Advance(hrc_vtime t) override {
    std::unique_lock<std::mutex> l(mu_);
    while (period_ns_ != 0 && next_ <= count_ &&
           std::max<hrc_vtime>(next_ * period_ns_, not_before_) <= t) {
      const int64_t k = next_++;
      l.unlock();
      json p = {{"name", "ticker.tick"}, {"args", {{"k", k}}}};
      host().Propose("observation", p.dump(), t);
      l.lock();
    }
  }
  void Resume(hrc_vtime last_vtime, std::string_view own_events) override {
    json events = json::parse(own_events, nullptr, false);
    std::unique_lock<std::mutex> l(mu_);
    next_ = 1;
    not_before_ = last_vtime;
    if (!events.is_array()) return;
    std::vector<json> foreign;
    for (const auto& e : events) {
      if (e.is_object() && e.value("type", "") == "observation" &&
          e.value("name", "") == "ticker.tick") {
        ++next_;
      } else {
        foreign.push_back(e);
      }
    }
    l.unlock();
    // Only this world's own events may come back (docs/architecture.md, "The world
    // protocol"): anything else is said in the log, where the scenario looks for it.
    for (const auto& e : foreign) {
      json p = {{"name", "ticker.foreign"}, {"args", {{"event", e}}}};
      host().Propose("observation", p.dump(), last_vtime);
    }
  }

 private:
  std::mutex mu_;
  int64_t period_ns_ = 0;  // 0: not configured
  int64_t count_ = 0;
  int64_t next_ = 1;          // the next tick's k; mu_
  hrc_vtime not_before_ = 0;  // after a resume: the last virtual time; mu_
};

constexpr const char* kEvents[] = {"observation", nullptr};
constexpr const char* kActions[] = {"ticker.state", nullptr};

}  // namespace

HRC_PLUGIN(Ticker, "test.ticker", "0.0.1", HRC_KIND_WORLD, kEvents, kActions,
           "tests/worlds: proposes ticker.tick every period_ms of virtual time")
