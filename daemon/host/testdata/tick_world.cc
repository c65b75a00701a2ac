// daemon/host/testdata/tick_world.cc — a toy world camera for the streaming test
// (tests/streaming_e2e_test.cc, docs/plugins.md "Streaming actions"): virtual time ticks
// every `period_ns` (config; default 33,333,333 ns, 30 Hz) from `period_ns` to
// `ticks` * period_ns (config; default 30), and at each tick it proposes an observation
// "frame" with args {"n": k}. Nothing else: it answers no action.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "hrc/plugin.hpp"

namespace {

class TickWorld final : public hrc::sdk::Plugin {
 public:
  explicit TickWorld(const hrc_host* h) : Plugin(h) {
    auto c = nlohmann::json::parse(host().Config());
    period_ = c.value("period_ns", int64_t{33333333});
    ticks_ = c.value("ticks", int64_t{30});
  }
  void StartAction(const hrc::sdk::Request& r) override {
    host().Fail(r.id, "the tick world answers no action", host().Now());
  }
  std::optional<hrc_vtime> NextTime() override {
    if (done_ >= ticks_) return std::nullopt;
    return (done_ + 1) * period_;
  }
  void Advance(hrc_vtime t) override {
    while (done_ < ticks_ && (done_ + 1) * period_ <= t) {
      ++done_;
      host().Propose("observation",
                     "{\"name\":\"frame\",\"args\":{\"n\":" + std::to_string(done_) + "}}",
                     done_ * period_);
    }
  }
  void Resume(hrc_vtime last, std::string_view) override {
    done_ = period_ > 0 ? last / period_ : 0;
  }

 private:
  int64_t period_ = 33333333;
  int64_t ticks_ = 30;
  int64_t done_ = 0;  // core thread only
};

constexpr const char* kEvents[] = {"observation", nullptr};

}  // namespace

HRC_PLUGIN(TickWorld, "test.ticker", "1.0.0", HRC_KIND_WORLD, kEvents, nullptr,
           "a 30 Hz virtual tick for the streaming test")
