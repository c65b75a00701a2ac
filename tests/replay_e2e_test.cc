// tests/replay_e2e_test.cc — replay re-runs pure plugins through the ABI, end to end
// (issue 10, item 6; docs/architecture.md "Restart and replay"): hrcd records one crusher
// run (config/cells/crusher.yaml, greedy) with the build's plugins copied into the test's
// own plugin directory, then
//  - the run start records the allocation plugin's re-runnable actions (hrc.replay/1), and
//    `hrcctl replay DIR --verify` re-runs every allocate and energy result through the
//    recorded hrc_allocation.so: all "same", the count equal to the log's results, exit 0;
//  - a what-if with another build (`--plugin hrc.allocation.hfsm=<what-if .so>`,
//    tests/replay/whatif_plugin.cc) reports every re-run as different, the first at the
//    first allocation result's seq and at the path its answers must differ in, exit 1;
//  - the recorded .so replaced by other bytes is refused (exit 2), naming both hashes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "daemon/core/events.h"
#include "daemon/host/plugin_host.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kAlloc = "hrc.allocation.hfsm";

// What the recorded log says about the allocation plugin's results.
struct Recorded {
  bool finished = false;
  json entry;                              // the run start's plugins entry of hrc.allocation.hfsm
  std::vector<uint64_t> seqs;              // action_results of its requests, from it, not timeouts
  std::map<uint64_t, std::string> action;  // seq -> allocation.allocate | allocation.energy
};

Recorded ReadLog(const fs::path& data) {
  Recorded out;
  std::map<std::string, std::string> issued;  // request id -> action
  e2e::ForEachRecord(data, [&](const store::Record& r, const json& p) {
    if (!p.is_object()) return;
    if (r.type == rt::kRunStart) {
      for (const auto& e : p.value("plugins", json::array())) {
        if (e.value("id", "") == kAlloc) out.entry = e;
      }
    }
    if (r.type == rt::kStep) {
      out.finished = p.value("finished", false);
      for (const auto& q : p.value("requests", json::array())) {
        const std::string a = q.value("action", "");
        if (a == "allocation.allocate" || a == "allocation.energy") issued[q.value("id", "")] = a;
      }
    }
    if (r.type == rt::kActionResult) {
      auto it = issued.find(p.value("request", ""));
      if (it != issued.end() && p.value("source", "") == kAlloc &&
          p.value("outcome", "") != "timeout") {
        out.seqs.push_back(r.seq);
        out.action[r.seq] = it->second;
      }
    }
  });
  return out;
}

class ReplayE2E : public ::testing::Test {
 protected:
  // One recorded crusher run for the whole suite (a run takes seconds of wall time).
  static void SetUpTestSuite() {
    src_ = e2e::Env("HRC_SOURCE_DIR");
    bin_ = e2e::Env("HRC_BINARY_DIR");
    if (src_.empty() || bin_.empty()) return;
    dir_ = fs::temp_directory_path() / ("hrcd_replay_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "plugins");
    // The build's plugins in a directory of the test's own: the refusal test replaces one.
    for (const auto& f : fs::directory_iterator(fs::path(bin_) / "hrc-plugins")) {
      if (f.path().extension() != ".so") continue;
      fs::copy_file(f.path(), dir_ / "plugins" / f.path().filename());
      fs::permissions(dir_ / "plugins" / f.path().filename(), fs::perms(0755));
    }
    if (!e2e::WriteCrusherCell(src_, dir_, "greedy")) return;
    e2e::WriteHrcdYaml(dir_, {dir_ / "data", {dir_ / "plugins"}, dir_ / "crusher.yaml"});
    const pid_t pid = e2e::SpawnHrcd(bin_, dir_);
    if (pid <= 0) return;
    const auto end = std::chrono::steady_clock::now() + std::chrono::minutes(5);
    while (std::chrono::steady_clock::now() < end && !ReadLog(dir_ / "data").finished) {
      if (waitpid(pid, nullptr, WNOHANG) == pid) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    kill(pid, SIGTERM);
    if (e2e::WaitExit(pid, 20000) < 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    recorded_ = ReadLog(dir_ / "data");
  }
  static void TearDownTestSuite() {
    if (!dir_.empty() && !failed_) fs::remove_all(dir_);
  }
  void SetUp() override {
    if (src_.empty() || bin_.empty()) GTEST_SKIP() << "run through ctest";
    ASSERT_TRUE(recorded_.finished)
        << "the crusher run did not finish; see " << (dir_ / "hrcd.log");
    ASSERT_FALSE(recorded_.seqs.empty());
  }
  void TearDown() override {
    if (HasFailure()) failed_ = true;
  }

  // hrcctl replay <data> ARGS; its exit code, the output in *out.
  int Replay(const std::string& args, std::string* out) {
    return e2e::RunHrcctl(bin_, "replay " + (dir_ / "data").string() + " " + args, dir_ / "ctl.out",
                          out);
  }

  static inline std::string src_, bin_;
  static inline fs::path dir_;
  static inline Recorded recorded_;
  static inline bool failed_ = false;
};

TEST_F(ReplayE2E, VerifyReRunsEveryAllocationResultThroughTheRecordedSo) {
  // The run start records what the plugin declared through hrc.replay/1.
  EXPECT_EQ(recorded_.entry.value("rerun", json()),
            (json{"allocation.allocate", "allocation.energy"}))
      << recorded_.entry.dump();
  const std::string so = (dir_ / "plugins" / "hrc_allocation.so").string();
  EXPECT_EQ(recorded_.entry.value("file", ""), so);

  std::string out;
  ASSERT_EQ(Replay("--verify --json", &out), 0) << out;
  const json rep = json::parse(out, nullptr, false);
  ASSERT_TRUE(rep.is_object()) << out;
  EXPECT_FALSE(rep.contains("divergence")) << out.substr(0, 2000);
  EXPECT_EQ(rep.value("rerun_differences", -1), 0);
  EXPECT_EQ(rep.value("reruns_checked", size_t{0}), recorded_.seqs.size());
  ASSERT_EQ(rep["reruns"].size(), recorded_.seqs.size());
  for (size_t i = 0; i < recorded_.seqs.size(); ++i) {
    const json& c = rep["reruns"][i];
    EXPECT_EQ(c.value("seq", uint64_t{0}), recorded_.seqs[i]);
    EXPECT_EQ(c.value("action", ""), recorded_.action[recorded_.seqs[i]]);
    EXPECT_TRUE(c.value("same", false)) << c.dump();
  }
  ASSERT_EQ(rep["rerun_plugins"].size(), 1u) << rep["rerun_plugins"].dump();
  const json& p = rep["rerun_plugins"][0];
  EXPECT_EQ(p.value("id", ""), kAlloc);
  EXPECT_EQ(p.value("file", ""), so);
  EXPECT_EQ(p.value("sha256", ""), recorded_.entry.value("sha256", "?"));
  EXPECT_FALSE(p.value("what_if", true));

  // The same for people: which build answered and every seq "same".
  ASSERT_EQ(Replay("--verify", &out), 0) << out;
  EXPECT_NE(out.find("re-run hrc.allocation.hfsm from " + so), std::string::npos) << out;
  EXPECT_NE(out.find("same (" + std::to_string(recorded_.seqs.size()) + "): seq " +
                     std::to_string(recorded_.seqs[0]) + ", "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("replay ok:"), std::string::npos) << out;
  std::printf("%s", out.substr(0, 600).c_str());
}

TEST_F(ReplayE2E, AWhatIfBuildReportsTheDifferingSeqAndPathAndExitsNonZero) {
  std::string out;
  const std::string flag = std::string("--plugin ") + kAlloc + "=" + HRC_WHATIF_SO;
  ASSERT_EQ(Replay("--verify --json " + flag, &out), 1) << out.substr(0, 2000);
  const json rep = json::parse(out, nullptr, false);
  ASSERT_TRUE(rep.is_object()) << out;
  EXPECT_FALSE(rep.contains("divergence"));  // the fold folds what was recorded
  ASSERT_EQ(rep["reruns"].size(), recorded_.seqs.size());
  EXPECT_EQ(rep.value("rerun_differences", size_t{0}), recorded_.seqs.size());
  for (const json& c : rep["reruns"]) {
    EXPECT_FALSE(c.value("same", true)) << c.dump();
    // The what-if answers allocate with {agent} only and energy with {energy_uj: 0}: the
    // recorded results' first keys it lacks.
    const bool allocate = c.value("action", "") == "allocation.allocate";
    EXPECT_EQ(c.value("path", ""), allocate ? "/result/answer" : "/result/energy") << c.dump();
    EXPECT_TRUE(c.value("rerun_absent", false)) << c.dump();
  }
  EXPECT_TRUE(rep["rerun_plugins"][0].value("what_if", false));
  EXPECT_EQ(rep["rerun_plugins"][0].value("file", ""), HRC_WHATIF_SO);

  ASSERT_EQ(Replay("--verify " + flag, &out), 1) << out.substr(0, 2000);
  const uint64_t first = recorded_.seqs[0];
  const bool allocate = recorded_.action[first] == "allocation.allocate";
  EXPECT_NE(out.find("seq " + std::to_string(first) + " (request "), std::string::npos) << out;
  EXPECT_NE(out.find(std::string("differs at ") +
                     (allocate ? "/result/answer: recorded {" : "/result/energy: recorded ")),
            std::string::npos)
      << out.substr(0, 2000);
  EXPECT_NE(out.find("re-run (absent)"), std::string::npos) << out.substr(0, 2000);
  EXPECT_NE(out.find("differ (first at seq " + std::to_string(first) + ")"), std::string::npos)
      << out.substr(out.size() > 600 ? out.size() - 600 : 0);
}

TEST_F(ReplayE2E, ARecordedSoWhoseHashDiffersIsRefusedNamingBothHashes) {
  const fs::path so = dir_ / "plugins" / "hrc_allocation.so";
  const fs::path keep = dir_ / "hrc_allocation.so.recorded";
  fs::copy_file(so, keep, fs::copy_options::overwrite_existing);
  fs::copy_file(HRC_WHATIF_SO, so, fs::copy_options::overwrite_existing);
  fs::permissions(so, fs::perms(0755));
  auto now = host::FileSha256(so);
  ASSERT_TRUE(now.ok());
  const std::string recorded = recorded_.entry.value("sha256", "");
  ASSERT_NE(*now, recorded);
  std::string out;
  const int rc = Replay("--verify", &out);
  fs::copy_file(keep, so, fs::copy_options::overwrite_existing);  // for any later test
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find(recorded), std::string::npos) << out;
  EXPECT_NE(out.find(*now), std::string::npos) << out;
  EXPECT_NE(out.find(so.string()), std::string::npos) << out;
  EXPECT_NE(out.find("--plugin hrc.allocation.hfsm="), std::string::npos) << out;
  std::printf("%s", out.c_str());
}

}  // namespace
}  // namespace hrc::core
