// tests/daemon_ctl_test.cc — every socket method of hrcd round-trips through the real hrcctl
// (issue 4): hrcd runs sequence 1 of the table cell with the script world in a temporary
// directory (its own data dir and socket), and the built hrcctl is run against it with
// `--socket S --json` for status, state, state --at, events, plugins, model, signal (twice,
// one request id), pause, resume and abort; then SIGTERM must end hrcd with exit 0 and
// `hrcctl replay DATA --verify` must pass. Answers are checked on their parsed JSON fields
// (docs/protocol.md), exit codes against daemon/ctl/commands.h.
//
// The script world runs in virtual time, so sequence 1 is finished before the first request
// arrives; the control requests therefore meet a finished run (which is what the daemon
// answers for them is part of what is checked).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/e2e_util.h"

namespace {
namespace fs = std::filesystem;
using hrc::e2e::Env;
using hrc::e2e::Slurp;
using nlohmann::json;

// One hrcctl run: its exit code, stdout and stderr.
struct CtlRun {
  int rc = -1;
  std::string out, err;
  // stdout parsed as one JSON value (discarded when it is not JSON).
  json Json() const { return json::parse(out, nullptr, false); }
  // stdout parsed as one JSON value per line (an empty list when a line is not JSON).
  std::vector<json> Lines() const {
    std::vector<json> v;
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
      json j = json::parse(line, nullptr, false);
      if (j.is_discarded()) return {};
      v.push_back(std::move(j));
    }
    return v;
  }
};

std::ostream& operator<<(std::ostream& os, const CtlRun& r) {
  return os << "exit " << r.rc << "\nstdout: " << r.out << "\nstderr: " << r.err;
}

class DaemonCtlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    src_ = Env("HRC_SOURCE_DIR");
    bin_ = Env("HRC_BINARY_DIR");
    if (src_.empty() || bin_.empty()) GTEST_SKIP() << "run through ctest";
    dir_ = hrc::e2e::TestDir("hrcd_ctl");
    sock_ = (dir_ / "s.sock").string();
    data_ = dir_ / "data";
    hrc::e2e::WriteHrcdYaml(dir_, {data_,
                                   {fs::path(bin_) / "hrc-plugins"},
                                   fs::path(src_) / "config/cells/table_script.yaml"});
  }

  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }

  void StartDaemon() {
    pid_ = hrc::e2e::SpawnHrcd(bin_, dir_);
    ASSERT_GT(pid_, 0) << "spawn hrcd in " << bin_;
  }

  // Waits for hrcd to exit; its exit status (128+signal if killed), or -1 after timeout_ms.
  int WaitExit(int timeout_ms) {
    const int rc = hrc::e2e::WaitExit(pid_, timeout_ms);
    if (rc >= 0) pid_ = 0;
    return rc;
  }

  // Runs the built hrcctl with `args` (already shell-safe: temp paths and fixed words).
  CtlRun Ctl(const std::string& args) {
    const fs::path out = dir_ / "ctl.out", err = dir_ / "ctl.err";
    const std::string cmd = (fs::path(bin_) / "daemon/ctl/hrcctl").string() + " " + args + " >" +
                            out.string() + " 2>" + err.string();
    const int st = std::system(cmd.c_str());
    CtlRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.out = Slurp(out);
    r.err = Slurp(err);
    return r;
  }

  // hrcctl CMD against this daemon, machine output.
  CtlRun Sock(const std::string& cmd) { return Ctl(cmd + " --socket " + sock_ + " --json"); }

  // `status` until it answers with `pred` true, or timeout_ms; the last answer.
  json StatusUntil(int timeout_ms, bool (*pred)(const json&)) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    json last;
    while (std::chrono::steady_clock::now() < end) {
      CtlRun r = Sock("status");
      if (r.rc == 0) {
        last = r.Json();
        if (!last.is_discarded() && pred(last)) return last;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return last;
  }

  std::string src_, bin_, sock_;
  fs::path dir_, data_;
  pid_t pid_ = 0;
};

TEST_F(DaemonCtlTest, EverySocketMethodRoundTripsThroughHrcctl) {
  ASSERT_NO_FATAL_FAILURE(StartDaemon());

  // status: served, protocol version 1, something durable.
  json status = StatusUntil(20000, [](const json& s) { return s.is_object(); });
  ASSERT_TRUE(status.is_object()) << "hrcd never answered status\n" << Slurp(dir_ / "hrcd.log");
  EXPECT_EQ(status.value("protocol_version", 0), 1) << status;
  ASSERT_TRUE(status["durable_seq"].is_number_unsigned()) << status;
  EXPECT_GT(status["durable_seq"].get<uint64_t>(), 0u) << status;
  ASSERT_TRUE(status["run"].is_object()) << status;
  EXPECT_EQ(status["run"].value("started_seq", uint64_t{0}), 1u) << status;

  // Let sequence 1 finish (virtual time: at once) so every later answer is deterministic.
  status = StatusUntil(20000, [](const json& s) { return s.value("finished", false); });
  ASSERT_TRUE(status.value("finished", false)) << status << Slurp(dir_ / "hrcd.log");
  // A plugin's log line reaches hrcd's log with its id and level (the script world notes
  // each step of sequence 1 at info).
  EXPECT_NE(Slurp(dir_ / "hrcd.log").find("info [sim.script] script: "), std::string::npos)
      << Slurp(dir_ / "hrcd.log");
  const uint64_t finished_seq = status["durable_seq"].get<uint64_t>();
  const std::string model_hash = status["run"].value("model_hash", "");
  EXPECT_EQ(model_hash.size(), 64u) << status;

  // state: the final state of sequence 1.
  CtlRun r = Sock("state");
  ASSERT_EQ(r.rc, 0) << r;
  json st = r.Json();
  ASSERT_TRUE(st.is_object()) << r;
  EXPECT_EQ(st.value("seq", uint64_t{0}), finished_seq) << r;
  EXPECT_EQ(st.value("hash", "").size(), 64u) << r;
  ASSERT_TRUE(st["state"].is_object()) << r;
  EXPECT_EQ(st["state"]["active"], json::array({"done"})) << r;
  EXPECT_TRUE(st["state"].value("finished", false)) << r;
  EXPECT_EQ(st["state"]["pending"], json::array()) << r;
  const std::string final_hash = st.value("hash", "");
  // Without --json: the readable form, the same facts.
  r = Ctl("state --socket " + sock_);
  ASSERT_EQ(r.rc, 0) << r;
  EXPECT_NE(r.out.find("state hash " + final_hash), std::string::npos) << r;
  EXPECT_NE(r.out.find("finished: yes"), std::string::npos) << r;
  EXPECT_NE(r.out.find("active states:\n  done\n"), std::string::npos) << r;
  EXPECT_NE(r.out.find("pending requests: none"), std::string::npos) << r;
  EXPECT_EQ(r.out.find('{'), std::string::npos) << "JSON in the readable form: " << r;

  // state --at 2: the state after the first step record, before anything was attached.
  r = Sock("state --at 2");
  ASSERT_EQ(r.rc, 0) << r;
  json at2 = r.Json();
  ASSERT_TRUE(at2.is_object()) << r;
  EXPECT_EQ(at2.value("seq", uint64_t{0}), 2u) << r;
  ASSERT_TRUE(at2["state"]["active"].is_array()) << r;
  EXPECT_FALSE(at2["state"]["active"].empty()) << r;
  EXPECT_FALSE(at2["state"].value("finished", true)) << r;
  EXPECT_NE(at2.value("hash", ""), final_hash) << r;

  // state --at past the durable end: the daemon answers -32002, hrcctl exits 1.
  r = Sock("state --at " + std::to_string(finished_seq + 1000));
  EXPECT_EQ(r.rc, 1) << r;

  // events --from 1 --to 5 --limit 5: exactly seqs 1..5, ascending, each with class and type.
  r = Sock("events --from 1 --to 5 --limit 5");
  ASSERT_EQ(r.rc, 0) << r;
  std::vector<json> ev = r.Lines();
  ASSERT_EQ(ev.size(), 5u) << r;
  for (size_t i = 0; i < ev.size(); ++i) {
    EXPECT_EQ(ev[i].value("seq", uint64_t{0}), i + 1) << ev[i];
    EXPECT_TRUE(ev[i]["class"].is_string()) << ev[i];
    EXPECT_TRUE(ev[i]["type"].is_string()) << ev[i];
  }
  EXPECT_EQ(ev[0].value("type", ""), "run_start") << ev[0];

  // events --from 1 --limit 5 (--limit is the page size): every durable event, paged by 5,
  // consecutive, no gap or duplicate at a page boundary.
  r = Sock("events --from 1 --limit 5");
  ASSERT_EQ(r.rc, 0) << r;
  ev = r.Lines();
  ASSERT_EQ(ev.size(), finished_seq) << r;
  for (size_t i = 0; i < ev.size(); ++i) EXPECT_EQ(ev[i].value("seq", uint64_t{0}), i + 1);

  // plugins: the script world and the console speech plugin (the cell's two) are loaded
  // and healthy. Every plugin in the plugin directory loads, so a full build also lists
  // the allocation plugin; only the cell's are required here.
  r = Sock("plugins");
  ASSERT_EQ(r.rc, 0) << r;
  json pl = r.Json();
  ASSERT_TRUE(pl["plugins"].is_array()) << r;
  std::vector<std::string> ids;
  for (const json& p : pl["plugins"]) {
    ids.push_back(p.value("id", ""));
    EXPECT_EQ(p.value("health", ""), "ok") << p;
    EXPECT_TRUE(p["actions"].is_array()) << p;
  }
  for (const char* want : {"hrc.speech.console", "sim.script"}) {
    EXPECT_NE(std::find(ids.begin(), ids.end(), want), ids.end()) << want << " missing: " << r;
  }

  // model (no FILE: the daemon's model.get): JSON with states, and the run's model hash.
  r = Sock("model");
  ASSERT_EQ(r.rc, 0) << r;
  json mo = r.Json();
  ASSERT_TRUE(mo.is_object()) << r;
  EXPECT_EQ(mo.value("format", ""), "json") << r;
  EXPECT_EQ(mo.value("hash", ""), model_hash) << r;
  ASSERT_TRUE(mo["model"]["states"].is_array()) << r;
  EXPECT_FALSE(mo["model"]["states"].empty()) << r;

  // A signal the model does not declare: refused (-32602, exit 2) with a message naming it,
  // and nothing is appended.
  json before = StatusUntil(5000, [](const json& s) { return s.is_object(); });
  r = Sock("signal no_such_signal --request-id ctl-test-0");
  EXPECT_EQ(r.rc, 2) << r;
  EXPECT_NE(r.err.find("no_such_signal"), std::string::npos) << r;
  EXPECT_NE(r.err.find("nothing was appended"), std::string::npos) << r;
  json after = StatusUntil(5000, [](const json& s) { return s.is_object(); });
  EXPECT_EQ(after["durable_seq"], before["durable_seq"]) << before << "\n" << after;

  // A control the finished state does not take: recorded, answered ignored with a reason,
  // exit 1. The same request id again returns the first answer and appends nothing.
  r = Sock("resume --request-id ctl-test-1");
  EXPECT_EQ(r.rc, 1) << r;
  json sig = r.Json();
  ASSERT_TRUE(sig.is_object()) << r;
  EXPECT_EQ(sig.value("outcome", ""), "ignored") << r;
  EXPECT_FALSE(sig.value("reason", "").empty()) << r;
  const uint64_t sig_seq = sig.value("seq", uint64_t{0});
  EXPECT_GT(sig_seq, finished_seq) << r;
  before = StatusUntil(5000, [](const json& s) { return s.is_object(); });
  r = Sock("resume --request-id ctl-test-1");
  EXPECT_EQ(r.rc, 1) << r;
  json again = r.Json();
  ASSERT_TRUE(again.is_object()) << r;
  EXPECT_EQ(again.value("seq", uint64_t{0}), sig_seq) << r;
  EXPECT_EQ(again.value("outcome", ""), "ignored") << r;
  after = StatusUntil(5000, [](const json& s) { return s.is_object(); });
  EXPECT_EQ(after["durable_seq"], before["durable_seq"]) << before << "\n" << after;

  // pause then resume: accepted, and status shows the flag.
  r = Sock("pause --reason ctl-test");
  EXPECT_EQ(r.rc, 0) << r;
  EXPECT_EQ(r.Json().value("outcome", ""), "accepted") << r;
  EXPECT_TRUE(Sock("status").Json().value("paused", false));
  r = Sock("resume");
  EXPECT_EQ(r.rc, 0) << r;
  EXPECT_EQ(r.Json().value("outcome", ""), "accepted") << r;
  EXPECT_FALSE(Sock("status").Json().value("paused", true));

  // abort: docs/protocol.md allows accepted, or ignored with a reason (exit 1 then).
  r = Sock("abort --reason ctl-test");
  json ab = r.Json();
  ASSERT_TRUE(ab.is_object()) << r;
  const std::string outcome = ab.value("outcome", "");
  ASSERT_TRUE(outcome == "accepted" || outcome == "ignored") << r;
  EXPECT_EQ(r.rc, outcome == "accepted" ? 0 : 1) << r;
  if (outcome == "ignored") {
    EXPECT_FALSE(ab.value("reason", "").empty()) << r;
  }
  EXPECT_GT(ab.value("seq", uint64_t{0}), sig_seq) << r;

  // The run stays finished in its final state through all of that.
  r = Sock("state");
  ASSERT_EQ(r.rc, 0) << r;
  st = r.Json();
  EXPECT_EQ(st["state"]["active"], json::array({"done"})) << r;
  EXPECT_EQ(st.value("hash", ""), final_hash) << r;

  // events --follow against the daemon: the history from seq 1, then live events as they
  // become durable (here the run_start of `run new`), with no gap and no duplicate.
  const fs::path follow = dir_ / "follow.out";
  const std::string hrcctl = (fs::path(bin_) / "daemon/ctl/hrcctl").string();
  ASSERT_EQ(std::system(("timeout 20 " + hrcctl + " events --follow --from 1 --socket " + sock_ +
                         " --json >" + follow.string() + " 2>&1 &")
                            .c_str()),
            0);
  const uint64_t before_new = Sock("status").Json().value("durable_seq", uint64_t{0});
  auto follow_lines = [&] {
    std::vector<json> v;
    std::istringstream in(Slurp(follow));
    for (std::string line; std::getline(in, line);) v.push_back(json::parse(line, nullptr, false));
    return v;
  };
  for (int i = 0; i < 200 && follow_lines().size() < before_new; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ASSERT_GE(follow_lines().size(), before_new) << Slurp(follow);
  r = Sock("run new --reason ctl-test");
  EXPECT_EQ(r.rc, 0) << r;
  EXPECT_EQ(r.Json().value("outcome", ""), "accepted") << r;
  json st2 = StatusUntil(5000, [](const json& s) { return s["run"].value("number", 0) == 2; });
  EXPECT_EQ(st2["run"].value("number", 0), 2) << st2;
  const uint64_t run2 = st2["run"].value("started_seq", uint64_t{0});
  EXPECT_GT(run2, before_new) << st2;
  for (int i = 0; i < 200 && follow_lines().size() < run2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  std::vector<json> lines = follow_lines();
  ASSERT_GE(lines.size(), run2) << Slurp(follow);
  for (size_t i = 0; i < run2; ++i) {
    ASSERT_TRUE(lines[i].is_object()) << "line " << i << ": " << Slurp(follow);
    EXPECT_EQ(lines[i].value("seq", uint64_t{0}), i + 1) << lines[i];
  }
  EXPECT_EQ(lines[run2 - 1].value("type", ""), "run_start") << lines[run2 - 1];

  // SIGTERM: graceful shutdown, exit 0; the log it leaves replays and verifies.
  ASSERT_EQ(kill(pid_, SIGTERM), 0);
  EXPECT_EQ(WaitExit(20000), 0) << Slurp(dir_ / "hrcd.log");
  r = Ctl("replay " + data_.string() + " --verify");
  EXPECT_EQ(r.rc, 0) << r;
  EXPECT_NE(r.out.find("replay ok"), std::string::npos) << r;

  // With the daemon gone, the socket is unreachable: exit 3.
  r = Sock("status");
  EXPECT_EQ(r.rc, 3) << r;
}

TEST_F(DaemonCtlTest, NoDaemonAtTheSocketIsExitThree) {
  CtlRun r = Ctl("status --socket /nonexistent/x.sock");
  EXPECT_EQ(r.rc, 3) << r;
  EXPECT_NE(r.err.find("/nonexistent/x.sock"), std::string::npos) << r;
}

}  // namespace
