// tests/plugin_faults_e2e_test.cc — hrcd with a plugin that misbehaves as a new plugin
// author's might (test.faulty, daemon/host/testdata/faulty_plugin.cc), on the table cell
// with the script world (issue 9):
//  - defect 11: a speech plugin that throws from StartAction: every failed message is a
//    `failed` discard record and an error line naming plugin, action, request and the
//    exception; the plugin shows "degraded" with its error count in plugins.list and
//    `hrcctl status`;
//  - defect 12: a speech plugin that accepts and never answers: the watchdog records a
//    `hang` per message (then disables the plugin), the run still finishes; an action
//    (motion.hold_tabletop, model deadline 30 s) that is never answered: its timer_fired is
//    recorded; an abort while a message is unanswered and the watchdog has not given up is
//    answered at once, and `hrcctl state` lists the unanswered message.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <tuple>

#include "daemon/core/events.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using e2e::Env;
using e2e::Slurp;
using nlohmann::json;

struct Log {
  bool finished = false;
  std::vector<json> discards;                 // discard payloads
  std::map<std::string, std::string> action;  // request id -> action (from step records)
  std::vector<std::tuple<uint64_t, int64_t, std::string>> timer_vtimes;  // seq, vtime, id
  std::vector<std::string> timers;  // timer_fired ids ("timer": the request id)
  std::vector<std::pair<uint64_t, std::string>> commands;  // operator_command seq, name
  uint64_t shutdown_seq = 0;
  size_t messages = 0;
};

Log Read(const fs::path& dir) {
  Log l;
  e2e::ForEachRecord(dir, [&l](const store::Record& r, const json& p) {
    if (!p.is_object()) return;
    if (r.type == rt::kStep) {
      l.finished = p.value("finished", false);
      for (const auto& q : p.value("requests", json::array())) {
        l.action[q.value("id", "")] = q.value("action", "");
      }
      l.messages += p.value("messages", json::array()).size();
    } else if (r.type == rt::kDiscard) {
      l.discards.push_back(p);
    } else if (r.type == rt::kTimerFired) {
      l.timers.push_back(p.value("timer", ""));
      l.timer_vtimes.emplace_back(r.seq, p.value("vtime", int64_t{0}), p.value("timer", ""));
    } else if (r.type == rt::kOperatorCommand) {
      l.commands.emplace_back(r.seq, p.value("name", ""));
    } else if (r.type == rt::kShutdown && l.shutdown_seq == 0) {
      l.shutdown_seq = r.seq;
    }
  });
  return l;
}

size_t CountKind(const Log& l, const std::string& kind) {
  size_t n = 0;
  for (const auto& d : l.discards)
    n += d.value("kind", "") == kind && d.value("plugin", "") == "test.faulty";
  return n;
}

class PluginFaultsTest : public e2e::HrcdScenario {
 protected:
  PluginFaultsTest() : HrcdScenario("hrcd_faults") {}

  // The table cell with `routes` (YAML lines under actions:) and test.faulty's mode.
  void Configure(const std::string& routes, const std::string& mode, int hang_ms, int max_hangs,
                 std::string script = "") {
    if (script.empty()) script = (fs::path(src_) / "config/scripts/table_seq1.yaml").string();
    const fs::path cell = dir_ / "cell.yaml";
    std::ofstream(cell) << "name: table\n"
                        << "model: "
                        << (fs::path(src_) / "config/models/table_assembly.yaml").string()
                        << "\nworld: sim.script\nactions:\n"
                        << "  perception.: sim.script\n  motion.: sim.script\n"
                        << routes << "plugins:\n  sim.script:\n    script: " << script << "\n"
                        << "  test.faulty: {mode: " << mode << "}\n"
                        << "seeds: {world: 1}\n";
    e2e::WriteHrcdYaml(dir_, {dir_ / "data",
                              {fs::path(bin_) / "hrc-plugins", HRC_FAULTY_DIR},
                              cell,
                              "info",
                              "watchdog: {hang_ms: " + std::to_string(hang_ms) +
                                  ", max_hangs: " + std::to_string(max_hangs) + "}\n"});
  }

  void Start(const std::vector<std::string>& extra = {}) {
    pid_ = e2e::SpawnHrcd(bin_, dir_, extra);
    ASSERT_GT(pid_, 0);
    for (int i = 0; i < 2000 && !e2e::Connectable(dir_ / "s.sock"); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  // Polls the log (wall clock, bounded) until pred holds.
  bool WaitLog(const std::function<bool(const Log&)>& pred, int timeout_ms = 60000) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      if (pred(Read(dir_ / "data"))) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return pred(Read(dir_ / "data"));
  }

  int Stop() {
    kill(pid_, SIGTERM);
    const int rc = e2e::WaitExit(pid_, 30000);
    if (rc >= 0) pid_ = 0;
    return rc;
  }

  // hrcctl ARGS on this daemon's socket; with `bound_s`, killed after that many seconds (exit
  // 124), so that a call the daemon never answers fails the test instead of hanging it.
  int Ctl(const std::string& args, std::string* out, int bound_s = 0) {
    const std::string cmd = (bound_s > 0 ? "timeout " + std::to_string(bound_s) + " " : "") +
                            (fs::path(bin_) / "daemon/ctl/hrcctl").string() + " " + args +
                            " --socket " + (dir_ / "s.sock").string() + " > " +
                            (dir_ / "ctl.out").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    if (out) *out = Slurp(dir_ / "ctl.out");
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }

  json Plugin(const std::string& id) {
    std::string out;
    EXPECT_EQ(Ctl("plugins --json", &out), 0) << out;
    json r = json::parse(out, nullptr, false);
    for (const auto& p : r.value("plugins", json::array())) {
      if (p.value("id", "") == id) return p;
    }
    ADD_FAILURE() << "no plugin " << id << " in " << out;
    return json::object();
  }

};

TEST_F(PluginFaultsTest, AThrowingSpeechPluginIsLoggedRecordedAndCounted) {
  Configure("  speech.say: test.faulty\n", "throw", 5000, 3);
  Start();
  ASSERT_TRUE(WaitLog([](const Log& l) { return l.finished; })) << Slurp(dir_ / "hrcd.log");
  Log l = Read(dir_ / "data");
  ASSERT_GT(l.messages, 0u);
  // Every message the model said is a failed record naming the plugin, request, exception.
  EXPECT_EQ(CountKind(l, "failed"), l.messages);
  json first;
  for (const auto& d : l.discards) {
    if (d.value("kind", "") == "failed") {
      first = d;
      break;
    }
  }
  ASSERT_TRUE(first.is_object());
  const std::string m = first.value("message", "");
  EXPECT_NE(m.find("test.faulty"), std::string::npos) << m;
  EXPECT_NE(m.find("speech.say"), std::string::npos) << m;
  EXPECT_NE(m.find("faulty plugin threw on speech.say"), std::string::npos) << m;
  ASSERT_TRUE(first.contains("request"));
  const std::string log = Slurp(dir_ / "hrcd.log");
  EXPECT_NE(log.find("error plugin test.faulty: speech.say for message " +
                     first["request"].get<std::string>() + " failed"),
            std::string::npos)
      << log;

  json p = Plugin("test.faulty");
  EXPECT_EQ(p.value("health", ""), "degraded");
  EXPECT_EQ(p.value("errors", 0), static_cast<int>(l.messages));
  EXPECT_EQ(p.value("serves", json::array()), json::array({"speech.say"}));
  std::string status;
  EXPECT_EQ(Ctl("status", &status), 0) << status;
  EXPECT_NE(status.find("test.faulty: degraded"), std::string::npos) << status;
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
}

TEST_F(PluginFaultsTest, AMessageNeverAnsweredDoesNotFreezeTheCell) {
  Configure("  speech.say: test.faulty\n", "never", 200, 2);
  Start();
  ASSERT_TRUE(WaitLog([](const Log& l) { return l.finished; })) << Slurp(dir_ / "hrcd.log");
  Log l = Read(dir_ / "data");
  EXPECT_EQ(CountKind(l, "hang"), 2u);
  EXPECT_EQ(CountKind(l, "disabled"), 1u);
  ASSERT_GT(l.messages, 2u);
  EXPECT_EQ(CountKind(l, "failed"), l.messages - 2);  // said while disabled: failed at once
  json p = Plugin("test.faulty");
  EXPECT_EQ(p.value("health", ""), "disabled");
  EXPECT_EQ(p.value("hangs", 0), 2);
  EXPECT_EQ(p["in_flight"].value("count", 0), 2);
  EXPECT_EQ(p["in_flight"].value("hung", 0), 2);
  std::string state;
  EXPECT_EQ(Ctl("state", &state), 0) << state;
  EXPECT_NE(state.find("unanswered at plugins:"), std::string::npos) << state;
  EXPECT_NE(state.find("  test.faulty:\n"), std::string::npos) << state;
  EXPECT_NE(state.find("speech.say  waiting"), std::string::npos) << state;
  EXPECT_NE(state.find("hung (the core no longer waits for it)"), std::string::npos) << state;
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
}

class PluginFaultsClock : public PluginFaultsTest, public ::testing::WithParamInterface<bool> {};

// Virtual time, and --realtime (20 virtual s per wall s: the 40 s deadline is 2 s of wall
// time), where Advance paces each step to the wall clock.
TEST_P(PluginFaultsClock, AnActionNeverAnsweredTimesOutAtItsDeadline) {
  Configure("  motion.hold_tabletop: test.faulty\n  speech.say: hrc.speech.console\n", "never", 200,
            3);
  Start(GetParam() ? std::vector<std::string>{"--realtime", "--time-scale", "20"}
                   : std::vector<std::string>{});
  // The model's 30 s deadline for motion.hold_tabletop fires once the watchdog let go.
  std::string hold;
  ASSERT_TRUE(WaitLog([&](const Log& l) {
    for (const auto& t : l.timers) {
      auto a = l.action.find(t);
      if (a != l.action.end() && a->second == "motion.hold_tabletop") {
        hold = t;
        return true;
      }
    }
    return false;
  })) << Slurp(dir_ / "hrcd.log");
  Log l = Read(dir_ / "data");
  bool hang = false;
  for (const auto& d : l.discards) {
    hang |= d.value("kind", "") == "hang" && d.value("request", "") == hold;
  }
  EXPECT_TRUE(hang) << "no hang record for " << hold;
  for (const auto& [seq, vtime, timer] : l.timer_vtimes) {
    if (timer == hold) {
      EXPECT_EQ(vtime, int64_t{40} * 1000000000) << "seq " << seq;  // 10 s + 30 s
    }
  }
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
}
INSTANTIATE_TEST_SUITE_P(VirtualAndRealtime, PluginFaultsClock, ::testing::Bool(),
                         [](const auto& i) { return i.param ? "Realtime" : "Virtual"; });

// Issue 10 (same area): a request routed to the WORLD, answered after its deadline (the
// script holds the tabletop after 35 s; the model's deadline is 30 s), times out at the
// deadline: a timer_fired at 40 s, and the world's late ok is never recorded.
TEST_F(PluginFaultsTest, AWorldAnswerAfterTheDeadlineIsATimeout) {
  std::ofstream(dir_ / "late.yaml")
      << "name: late hold\nordered: true\nsteps:\n"
      << "  - expect: perception.track_hands\n    args: {\"activity\": \"rotating\"}\n"
      << "    after: 8.0\n"
      << "  - expect: perception.estimate_tabletop\n    after: 2.0\n"
      << "    result: {\"grasp\": true, \"user_side\": \"A\"}\n"
      << "  - expect: motion.hold_tabletop\n    args: {\"hold\": \"far_side\", \"user_side\": "
         "\"A\"}\n"
      << "    after: 35.0\n";
  Configure("  speech.say: hrc.speech.console\n", "ok", 5000, 3, (dir_ / "late.yaml").string());
  Start();
  std::string hold;
  ASSERT_TRUE(WaitLog([&](const Log& l) {
    for (const auto& t : l.timers) {
      auto a = l.action.find(t);
      if (a != l.action.end() && a->second == "motion.hold_tabletop") {
        hold = t;
        return true;
      }
    }
    return false;
  })) << Slurp(dir_ / "hrcd.log");
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
  bool late_ok = false;
  e2e::ForEachRecord(dir_ / "data", [&](const store::Record& r, const json& p) {
    if (r.type == rt::kActionResult && p.is_object() && p.value("request", "") == hold) {
      late_ok |= p.value("outcome", "") == "ok";
    }
    if (r.type == rt::kTimerFired && p.is_object() && p.value("timer", "") == hold) {
      EXPECT_EQ(p.value("vtime", int64_t{0}), int64_t{40} * 1000000000);  // 10 s + 30 s
    }
  });
  EXPECT_FALSE(late_ok) << "the world's answer after the deadline was recorded as ok";
}

TEST_F(PluginFaultsTest, AbortIsFoldedAtOnceWhileAMessageIsUnanswered) {
  // A watchdog that does not give up within the test: the cell waits for the message.
  Configure("  speech.say: test.faulty\n", "never", 600000, 3);
  Start();
  ASSERT_TRUE(WaitLog([](const Log& l) { return l.messages > 0; })) << Slurp(dir_ / "hrcd.log");
  std::string state;
  EXPECT_EQ(Ctl("state", &state), 0) << state;
  EXPECT_NE(state.find("unanswered at plugins:\n"), std::string::npos) << state;
  EXPECT_NE(state.find("  test.faulty:\n    3.0  speech.say  waiting"), std::string::npos) << state;
  // Bounded so that the old behaviour (the abort waits for the message) fails, not hangs.
  std::string out;
  EXPECT_EQ(Ctl("abort --reason test", &out, 60), 0) << out;
  EXPECT_NE(out.find("accepted at seq"), std::string::npos) << out;
  Log l = Read(dir_ / "data");
  ASSERT_FALSE(l.commands.empty());
  EXPECT_EQ(l.commands.back().second, "abort");
  EXPECT_EQ(l.shutdown_seq, 0u);  // recorded while running, not at shutdown
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
}

// Issue 9, defect 14: --check-config loads and validates the plugins as a start would (a
// route naming a plugin that no plugin directory holds is refused), and creates nothing.
TEST_F(PluginFaultsTest, CheckConfigLoadsThePluginsAndCreatesNothing) {
  const std::string hrcd = (fs::path(bin_) / "daemon/core/hrcd").string();
  const std::string check = hrcd + " --config " + (dir_ / "hrcd.yaml").string() +
                            " --check-config > " + (dir_ / "check.out").string() + " 2>&1";
  Configure("  speech.say: no.such.plugin\n", "ok", 5000, 3);
  int rc = std::system(check.c_str());
  std::string out = Slurp(dir_ / "check.out");
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << rc << ": " << out;
  EXPECT_NE(out.find("no.such.plugin"), std::string::npos) << out;
  EXPECT_NE(out.find("not loaded"), std::string::npos) << out;
  EXPECT_EQ(out.find("config ok"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "data"));

  Configure("  speech.say: test.faulty\n", "ok", 5000, 3);
  rc = std::system(check.c_str());
  out = Slurp(dir_ / "check.out");
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << rc << ": " << out;
  EXPECT_NE(out.find("config ok"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "data"));
}

// Issue 9, defect 14: `hrcctl signal` with a name the model does not declare is refused
// with the declared names; `hrcctl plugins` shows which plugin serves which action.
TEST_F(PluginFaultsTest, SignalNamesTheDeclaredSignalsAndPluginsShowTheirRoutes) {
  Configure("  speech.say: test.faulty\n", "ok", 5000, 3);
  Start();
  std::string out;
  EXPECT_NE(Ctl("signal no_such_signal", &out), 0) << out;
  EXPECT_NE(out.find("no human signal 'no_such_signal' (declared: "), std::string::npos) << out;
  EXPECT_NE(out.find("nothing was appended"), std::string::npos) << out;
  EXPECT_EQ(Ctl("plugins", &out), 0) << out;
  EXPECT_NE(out.find("test.faulty  0.1.0  hrc.speech/1  ok\n  serves: speech.say  (route "
                     "rules: speech.say)"),
            std::string::npos)
      << out;
  const size_t world = out.find("sim.script");
  ASSERT_NE(world, std::string::npos) << out;
  EXPECT_NE(out.find("perception.track_hands", world), std::string::npos) << out;
  EXPECT_EQ(Stop(), 0) << Slurp(dir_ / "hrcd.log");
}

}  // namespace
}  // namespace hrc::core
