// tests/streaming_e2e_test.cc — streaming actions in virtual time (issue 10, item 3;
// docs/plugins.md "Streaming actions"): a real Core in process, a toy world camera ticking
// at 30 Hz virtual (test.ticker, daemon/host/testdata/tick_world.cc) and a toy perception
// plugin (test.ext, daemon/host/testdata/ext_plugin.cc) whose perception.watch_ticks waits
// on the world through hrc.streaming/1 and answers at its 10th tick (hrc.clock/1).
// The model (tests/streaming/streaming.yaml) starts two such requests: one with a 1 s
// deadline, answered ok at tick 10 (333,333,330 ns), and one with 200 ms, whose deadline
// fires in virtual time (timer_fired) while it waits. Before hrc.streaming/1 the core never
// advanced time while either was in flight, so neither ended. The log of one seed is the
// same over 20 runs.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace {
namespace fs = std::filesystem;
namespace core = hrc::core;
using nlohmann::json;

constexpr int64_t kTick = 33333333;  // 30 Hz

class StreamingE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = hrc::e2e::TestDir("hrc_streaming");
    fs::create_directories(dir_ / "plugins");
    for (const auto& [from, name] : {std::pair<const char*, const char*>{HRC_TP_EXT, "ext.so"},
                                     {HRC_TP_TICKER, "ticker.so"}}) {
      fs::copy_file(from, dir_ / "plugins" / name, fs::copy_options::overwrite_existing);
      fs::permissions(dir_ / "plugins" / name, fs::perms(0755));
    }
    fs::copy_file(HRC_STREAMING_MODEL, dir_ / "streaming.yaml");
    std::ofstream(dir_ / "cell.yaml") << "name: streaming\n"
                                      << "model: streaming.yaml\n"
                                      << "world: test.ticker\n"
                                      << "plugins:\n"
                                      << "  test.ticker: {ticks: 30, period_ns: " << kTick << "}\n"
                                      << "  test.ext: {period_ns: " << kTick << "}\n"
                                      << "seeds: {world: 7}\n";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // One run of the cell on data dir n, to the end of the world's 30 ticks (or, with
  // stop_at_ns >= 0, stopped once virtual time reaches it; a later call on the same n
  // restarts the daemon on that log); returns the canonical transcript of its log
  // (tests/e2e_log.h).
  std::vector<std::string> RunOnce(int n, int64_t stop_at_ns = -1) {
    const fs::path data = dir_ / ("data" + std::to_string(n));
    const fs::path yaml = dir_ / ("hrcd" + std::to_string(n) + ".yaml");
    std::ofstream(yaml) << "data_dir: " << data.string() << "\n"
                        << "socket: {path: " << (dir_ / "s.sock").string() << "}\n"
                        << "plugin_dirs: [" << (dir_ / "plugins").string() << "]\n"
                        << "durability: none\n"
                        << "log_level: warn\n"
                        << "cell: " << (dir_ / "cell.yaml").string() << "\n";
    core::Overrides o;
    o.config_file = yaml.string();
    auto cfg = core::LoadConfig(o);
    EXPECT_TRUE(cfg.ok()) << cfg.status().ToString();
    if (!cfg.ok()) return {};
    core::CoreOptions co;
    co.serve = false;
    auto c = core::Core::Open(*cfg, co);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    if (!c.ok()) return {};
    std::unique_ptr<core::Core> cr = std::move(*c);
    std::promise<hrc::Status> done;
    auto result = done.get_future();
    std::thread loop([&] { done.set_value(cr->Run()); });
    // The end: the model finished and the world's last tick is folded (the world schedules
    // nothing after it, so the core goes idle). A bound, not a timed assertion.
    bool ended = false;
    for (int i = 0; i < 3000 && !ended; ++i) {
      auto st = cr->Status();
      if (stop_at_ns >= 0) {
        ended = st.ok() && (*st)["vtime_ns"].get<int64_t>() >= stop_at_ns;
        if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      if (st.ok() && (*st)["finished"].get<bool>() &&
          (*st)["vtime_ns"].get<int64_t>() == 30 * kTick) {
        bool last_tick = false;
        hrc::e2e::ForEachRecord(data, [&](const hrc::store::Record& r, const json& p) {
          if (r.type == core::rt::kObservation && p.is_object() &&
              p.dump().find("\"n\":30") != std::string::npos) {
            last_tick = true;
          }
        });
        ended = last_tick;
      }
      if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(ended) << "run " << n << " did not reach its last tick";
    cr->Stop();
    loop.join();
    EXPECT_TRUE(result.get().ok());
    cr.reset();
    std::vector<std::string> lines;
    hrc::e2e::ForEachRecord(data, [&](const hrc::store::Record& r, const json& p) {
      lines.push_back(hrc::e2e::TranscriptLine(r, p));
    });
    return lines;
  }

  fs::path dir_;
};

TEST_F(StreamingE2e, StreamingRequestCompletesAndShortDeadlineFiresInVirtualTime) {
  std::vector<std::string> log = RunOnce(0);
  ASSERT_FALSE(log.empty());
  std::string all;
  for (const auto& l : log) all += l + "\n";
  // The long request: answered ok by test.ext at its 10th tick.
  size_t ok = 0, timer = 0;
  for (const auto& l : log) {
    if (l.find(" action_result ") != std::string::npos && l.find("\"ok\"") != std::string::npos &&
        l.find("\"ticks\":10") != std::string::npos &&
        l.find(std::to_string(10 * kTick)) != std::string::npos) {
      ++ok;
    }
    if (l.find(" timer_fired ") != std::string::npos) ++timer;
  }
  EXPECT_EQ(ok, 1u) << all;
  // The short one: its 200 ms deadline fired as a timer, in virtual time (at tick 6).
  EXPECT_EQ(timer, 1u) << all;
  EXPECT_NE(all.find("short_timed_out"), std::string::npos) << all;
  EXPECT_NE(all.find("watch_done"), std::string::npos) << all;
  // Two timers only: none for the short request's answer (the host ended it at its
  // deadline, the plugin was cancelled), and nothing after the run finished but the ticks.
  EXPECT_EQ(all.find("\"request\":\"1.1\""), std::string::npos) << all;
}

TEST_F(StreamingE2e, ARestartWhileRequestsWaitReissuesThemAndTheRunEnds) {
  // Stopped at the 3rd tick (100 ms), both requests waiting on the world; restarted on
  // the same log: the core re-issues both, the plugin waits again, the long one is answered
  // ok (10 ticks after its re-issue, inside its 1 s) and the short one's 200 ms deadline
  // fires from the restored timer.
  std::vector<std::string> first = RunOnce(0, 3 * kTick);
  ASSERT_FALSE(first.empty());
  for (const auto& l : first) {
    ASSERT_EQ(l.find(" action_result "), std::string::npos)
        << "the first run went past its stop before it was stopped: " << l;
  }
  std::vector<std::string> log = RunOnce(0);
  ASSERT_GT(log.size(), first.size());
  std::string all;
  for (const auto& l : log) all += l + "\n";
  EXPECT_NE(all.find("watch_done"), std::string::npos) << all;
  EXPECT_NE(all.find("short_timed_out"), std::string::npos) << all;
  size_t ok = 0;
  for (const auto& l : log) {
    ok += l.find(" action_result ") != std::string::npos && l.find("\"ok\"") != std::string::npos;
  }
  EXPECT_EQ(ok, 1u) << all;
  auto rep = core::ReplayDir((dir_ / "data0").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;
}

TEST_F(StreamingE2e, SameSeedSameLogTwentyTimes) {
  const std::vector<std::string> first = RunOnce(0);
  ASSERT_FALSE(first.empty());
  for (int n = 1; n < 20; ++n) {
    const std::vector<std::string> again = RunOnce(n);
    ASSERT_EQ(again.size(), first.size()) << "run " << n;
    for (size_t i = 0; i < first.size(); ++i) {
      ASSERT_EQ(again[i], first[i]) << "run " << n << ", record " << i;
    }
  }
}

}  // namespace
