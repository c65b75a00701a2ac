// tests/worlds_e2e_test.cc — issue 10, item 4: several worlds per cell, ordered
// deterministically (docs/architecture.md, "The world protocol"). hrcd runs the table cell
// with two worlds, `worlds: [test.ticker, sim.script]`: the ticker (tests/worlds/
// ticker_world.cc) proposes `ticker.tick` every 2.5 s of virtual time beside the script
// world, which answers every request of the model (so the requests go to the second world
// in the list).
//  - two runs of one seed give identical canonical logs; both worlds' events are in them,
//    in virtual-time order, and the run start records the worlds in the listed order;
//  - kill -9 (paced by --realtime: at set numbers of ticks, then at seeded moments) with
//    restarts ends with the same log: each world resumes from its own recorded events (a
//    ticker resumed from nothing would tick again from k = 1; one given the script's events
//    says so in the log), and the script world from its own.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using e2e::Env;
using e2e::Slurp;
using nlohmann::json;

constexpr int kTicks = 20;           // test.ticker's count
constexpr int64_t kPeriodMs = 2500;  // and period_ms

struct Log {
  std::vector<std::string> lines;  // canonical input and step records
  std::vector<int64_t> input_vtimes;
  std::vector<int64_t> ticks;  // k of each ticker.tick, in log order
  int script_inputs = 0;       // inputs whose source is sim.script
  int foreign = 0;             // ticker.foreign: the ticker was resumed with another world's events
  uint64_t last_tick_seq = 0, finished_seq = 0;
  bool finished = false, script_failed = false;
  int runs = 0;
  json worlds;  // the last run start's config.cell.worlds
};

Log Read(const fs::path& dir) {
  Log l;
  e2e::ForEachRecord(dir, [&l](const store::Record& r, const json& p) {
    if (ClassOf(r.type) == RecordClass::kInput || r.type == rt::kStep) {
      l.lines.push_back(e2e::TranscriptLine(r, p));
    }
    if (r.type == rt::kRunStart) {
      ++l.runs;
      l.worlds = p["config"]["cell"]["worlds"];
    }
    if (!p.is_object()) return;
    if (ClassOf(r.type) == RecordClass::kInput) {
      l.input_vtimes.push_back(p.value("vtime", int64_t{-1}));
      const std::string source = p.value("source", "");
      if (source == "sim.script") ++l.script_inputs;
      if (source == "test.ticker" && p.value("name", "") == "ticker.tick") {
        l.ticks.push_back(p["args"].value("k", int64_t{-1}));
        l.last_tick_seq = r.seq;
      }
      if (p.value("name", "") == "script.failed") l.script_failed = true;
      if (p.value("name", "") == "ticker.foreign") ++l.foreign;
    }
    if (r.type == rt::kStep && p.value("finished", false) && !l.finished) {
      l.finished = true;
      l.finished_seq = r.seq;
    }
  });
  return l;
}

class WorldsTest : public e2e::HrcdScenario {
 protected:
  WorldsTest() : HrcdScenario("hrcd_worlds") {}
  void SetUp() override {
    HrcdScenario::SetUp();
    if (IsSkipped()) return;
    const fs::path config = fs::path(src_) / "config";
    std::ofstream(dir_ / "cell.yaml")
        << "name: table\n"
        << "model: " << (config / "models/table_assembly.yaml").string() << "\n"
        << "worlds: [test.ticker, sim.script]\n"
        << "actions:\n  perception.: sim.script\n  motion.: sim.script\n"
        << "  speech.say: hrc.speech.console\n"
        << "plugins:\n"
        << "  sim.script:\n    script: " << (config / "scripts/table_seq1.yaml").string() << "\n"
        << "  test.ticker: {period_ms: " << kPeriodMs << ", count: " << kTicks << "}\n"
        << "seeds: {world: 1}\n";
    e2e::WriteHrcdYaml(dir_, {dir_ / "data",
                              {fs::path(bin_) / "hrc-plugins", HRC_TICKER_DIR},
                              dir_ / "cell.yaml",
                              "warn",
                              "snapshot: {every_events: 7, every_seconds: 0}\n"});
  }

  void Start() {
    pid_ = e2e::SpawnHrcd(bin_, dir_, extra_args_);
    ASSERT_GT(pid_, 0);
  }
  int Wait(int timeout_ms) {
    const int rc = e2e::WaitExit(pid_, timeout_ms);
    if (rc >= 0) pid_ = 0;
    return rc;
  }
  // Polls the log until `done(log)` or timeout_ms; the last log read.
  template <class F>
  Log WaitLog(int timeout_ms, F&& done) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    Log l = Read(dir_ / "data");
    while (!done(l) && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      l = Read(dir_ / "data");
    }
    return l;
  }
  bool WaitFinished(int timeout_ms) {
    return WaitLog(timeout_ms, [](const Log& l) { return l.finished; }).finished;
  }
  Log FullRun() {
    Start();
    EXPECT_TRUE(WaitFinished(30000)) << Slurp(dir_ / "hrcd.log");
    kill(pid_, SIGTERM);
    EXPECT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
    return Read(dir_ / "data");
  }

  std::vector<std::string> extra_args_;  // more hrcd arguments for every Start
};

TEST_F(WorldsTest, TwoWorldsOneSeedGiveOneLog) {
  Log a = FullRun();
  ASSERT_TRUE(a.finished) << Slurp(dir_ / "hrcd.log");
  EXPECT_FALSE(a.script_failed) << Slurp(dir_ / "hrcd.log");
  EXPECT_EQ(a.worlds, json::array({"test.ticker", "sim.script"}));
  // Both worlds' events are in the log: every tick once, in order, and the script's answers.
  ASSERT_EQ(a.ticks.size(), static_cast<size_t>(kTicks));
  for (int k = 0; k < kTicks; ++k) EXPECT_EQ(a.ticks[k], k + 1);
  EXPECT_GT(a.script_inputs, 10);
  // Every tick is folded before the run finishes, so what follows the finish does not
  // depend on when the daemon is stopped (a precondition of comparing logs).
  ASSERT_LT(a.last_tick_seq, a.finished_seq);
  // The two worlds' inputs are interleaved in virtual-time order.
  EXPECT_TRUE(std::is_sorted(a.input_vtimes.begin(), a.input_vtimes.end()));
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;

  fs::remove_all(dir_ / "data");
  Log b = FullRun();
  ASSERT_TRUE(b.finished);
  ASSERT_EQ(b.lines.size(), a.lines.size());
  for (size_t i = 0; i < a.lines.size(); ++i) ASSERT_EQ(b.lines[i], a.lines[i]) << "record " << i;
}

TEST_F(WorldsTest, KillNineResumesBothWorlds) {
  // Paced (25 virtual s per wall s: a tick every 100 ms of wall time), so that the kills
  // below land while the ticker is ticking even on a loaded machine (at 100x, 25 ms a
  // tick, a loaded run once saw every kill land after the last tick); the log does not
  // depend on the pace.
  extra_args_ = {"--realtime", "--time-scale", "25"};
  Log reference = FullRun();
  ASSERT_TRUE(reference.finished);
  ASSERT_EQ(reference.ticks.size(), static_cast<size_t>(kTicks));
  fs::remove_all(dir_ / "data");

  // kill -9 once the log holds at least n ticks, for each n; then at seeded random moments.
  int kills = 0, kills_mid_ticks = 0;
  for (size_t n : {1, 4, 9, 15}) {
    Start();
    Log now = WaitLog(20000, [n](const Log& l) { return l.ticks.size() >= n || l.finished; });
    kill(pid_, SIGKILL);
    Wait(5000);
    ++kills;
    if (now.ticks.size() < static_cast<size_t>(kTicks)) ++kills_mid_ticks;
  }
  std::mt19937 rng(20261216);  // seeded: the same kill moments every run
  std::uniform_int_distribution<int> delay_ms(0, 200);
  for (int round = 0; round < 10; ++round) {
    Start();
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    if (Read(dir_ / "data").finished) break;
    kill(pid_, SIGKILL);
    Wait(5000);
    ++kills;
  }
  if (pid_ == 0) Start();
  ASSERT_TRUE(WaitFinished(30000)) << Slurp(dir_ / "hrcd.log");
  kill(pid_, SIGTERM);
  ASSERT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
  EXPECT_GT(kills_mid_ticks, 0) << "no kill fell between the first and the last tick";
  Log t = Read(dir_ / "data");
  EXPECT_EQ(t.foreign, 0) << "the ticker was resumed with events that are not its own";
  EXPECT_EQ(t.ticks, reference.ticks);
  ASSERT_EQ(t.lines.size(), reference.lines.size());
  for (size_t i = 0; i < t.lines.size(); ++i) {
    ASSERT_EQ(t.lines[i], reference.lines[i]) << "record " << i << " after " << kills << " kills";
  }
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value());
}

}  // namespace
}  // namespace hrc::core
