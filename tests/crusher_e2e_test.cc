// tests/crusher_e2e_test.cc — hrcd end to end on the crusher cell (paper 001) with the
// crusher world (config/cells/crusher.yaml, sim/crusher) and the allocation plugin:
//  - for each policy (greedy, sequential, planned) the run reaches the model's final
//    state; all 28 tasks are done; every human-only task of the tasks file was done by
//    the worker (by_Tk == human); the allocation results carry the configured policy;
//    the world reported no error; the log replays in process and `hrcctl replay DIR
//    --verify` exits 0;
//  - the worker's joint angles feed the workload (issue 5): the log holds human.posture
//    observations and allocation.energy results, their per-task sums are the final state's
//    esum_/esamples_, the last allocation request's workload_state is the integral of the
//    measured means (computed here from the log) and differs from the profile energies',
//    and `hrcctl replay --verify` re-runs every allocate and energy result;
//  - the same seed twice gives the same final state hash;
//  - kill -9 at seeded moments with restarts ends in the uninterrupted final state.
// The cell file used is the shipped one with absolute paths and the policy substituted;
// the plugin directory is the build's (every plugin loads; the unused worlds stay idle).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "plugins/allocation/adapter.h"
#include "plugins/allocation/cell.h"
#include "store/store.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using e2e::Env;
using e2e::Slurp;
using nlohmann::json;

// Replaces the one occurrence of `from` in `*s`; false if it is not there.
int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

struct Transcript {
  std::vector<std::string> lines;  // canonical input and step records
  std::string final_hash;
  int64_t final_vtime = 0;
  bool finished = false;
  int task_done = 0;               // human_signal task_done inputs
  std::set<std::string> policies;  // result.policy of allocation results
  int allocation_failures = 0;     // allocation.allocate answered with failure
  int allocate_ok = 0;             // ok allocation.allocate results
  int postures = 0;                // human.posture observations
  int energy_ok = 0, energy_failures = 0;  // allocation.energy results
  // Per task, from the log: the sum of energy_uj over its ok allocation.energy results
  // and how many (the request's task is the human.posture input of the step that made it).
  std::map<std::string, std::pair<int64_t, int64_t>> energy;
  // task -> how many ok allocate results carry its duration_update, and whether each was
  // in the result for the agent that did the task (result.agent == by_Tk's model agent).
  std::map<std::string, int> duration_updates;
  std::map<std::string, std::string> update_for;  // task -> result.agent of its update
  json last_alloc_args;    // the args of the last allocation.allocate request
  json last_alloc_result;  // and its ok result
  std::vector<std::pair<json, json>> allocs;  // (args, ok result) of every allocate, in order
  json alloc_section;  // the allocation plugin's config section recorded in the run_start
};

Transcript Read(const fs::path& dir) {
  Transcript t;
  std::map<std::string, json> alloc_args;          // allocation.allocate request id -> args
  std::map<std::string, std::string> energy_task;  // allocation.energy request id -> task
  std::string posture_task;  // the task of the human.posture input just read, if it was one
  e2e::ForEachRecord(dir, [&](const store::Record& r, const json& p) {
    if (!p.is_object()) return;
    if (r.type == rt::kRunStart) {
      t.alloc_section = p.value("config", json::object())
                            .value("cell", json::object())
                            .value("plugins", json::object())
                            .value("hrc.allocation.hfsm", json());
    }
    if (ClassOf(r.type) == RecordClass::kInput || r.type == rt::kStep) {
      t.lines.push_back(e2e::TranscriptLine(r, p));
    }
    if (r.type == rt::kStep) {
      t.final_hash = p.value("state_hash", "");
      t.final_vtime = p.value("vtime", int64_t{0});
      t.finished = p.value("finished", false);
      for (const auto& q : p.value("requests", json::array())) {
        if (q.value("action", "") == "allocation.allocate") {
          alloc_args[q.value("id", "")] = q.value("args", json());
        }
        if (q.value("action", "") == "allocation.energy")
          energy_task[q.value("id", "")] = posture_task;
      }
    }
    if (ClassOf(r.type) == RecordClass::kInput) {
      posture_task.clear();
      if (r.type == rt::kObservation && p.value("name", "") == "human.posture") {
        ++t.postures;
        posture_task = p.value("args", json::object()).value("task", "");
      }
    }
    if (r.type == rt::kHumanSignal && p.value("name", "") == "task_done") ++t.task_done;
    if (r.type == rt::kActionResult && alloc_args.count(p.value("request", ""))) {
      if (p.value("outcome", "") != "ok") {
        ++t.allocation_failures;
      } else {
        ++t.allocate_ok;
        t.last_alloc_args = alloc_args[p.value("request", "")];
        t.last_alloc_result = p.value("result", json::object());
        t.allocs.push_back({t.last_alloc_args, t.last_alloc_result});
        const json& u = t.last_alloc_result.value("duration_update", json());
        if (u.is_object()) {
          ++t.duration_updates[u.value("task", "")];
          t.update_for[u.value("task", "")] = t.last_alloc_result.value("agent", "");
        }
      }
      const json res = p.value("result", json::object());
      if (res.contains("policy") && res["policy"].is_string()) {
        t.policies.insert(res["policy"].get<std::string>());
      }
    }
    if (r.type == rt::kActionResult && energy_task.count(p.value("request", ""))) {
      if (p.value("outcome", "") != "ok") {
        ++t.energy_failures;
      } else {
        ++t.energy_ok;
        auto& e = t.energy[energy_task[p.value("request", "")]];
        e.first += p.value("result", json::object()).value("energy_uj", int64_t{0});
        e.second += 1;
      }
    }
  });
  return t;
}

class CrusherRun {
 public:
  CrusherRun(std::string src, std::string bin, fs::path dir)
      : src_(std::move(src)), bin_(std::move(bin)), dir_(std::move(dir)) {}
  CrusherRun(const CrusherRun&) = delete;
  CrusherRun& operator=(const CrusherRun&) = delete;
  ~CrusherRun() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  // Writes the cell (the shipped crusher.yaml, absolute paths, `policy`) and hrcd.yaml.
  ::testing::AssertionResult Configure(const std::string& policy) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    if (auto ok = e2e::WriteCrusherCell(src_, dir_, policy); !ok) return ok;
    e2e::WriteHrcdYaml(dir_,
                       {dir_ / "data", {fs::path(bin_) / "hrc-plugins"}, dir_ / "crusher.yaml"});
    return ::testing::AssertionSuccess();
  }

  // Whether hrcd accepts connections on its socket (it listens once the log is folded and
  // the plugins are loaded). A connect, not the file: kill -9 leaves a stale file behind.
  bool Serving() const { return e2e::Connectable(dir_ / "s.sock"); }

  void Start(const std::vector<std::string>& extra = {}) {
    pid_ = e2e::SpawnHrcd(bin_, dir_, extra);
    EXPECT_GT(pid_, 0) << "spawn hrcd in " << bin_;
  }

  // Starts hrcd on the log as it is, reads `hrcctl state --json`, stops it.
  json StateNow() {
    Start();
    json st;
    std::string out;
    for (int i = 0; i < 200 && st.is_null(); ++i) {
      if (Ctl("state --json --socket " + (dir_ / "s.sock").string(), &out) == 0) {
        st = json::parse(out, nullptr, false);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    kill(pid_, SIGTERM);
    EXPECT_EQ(Wait(20000), 0) << LogTail();
    return st.is_object() ? st : json::object();
  }

  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = 0;
  }

  // The exit status, or -1 on timeout.
  int Wait(int timeout_ms) {
    const int rc = e2e::WaitExit(pid_, timeout_ms);
    if (rc >= 0) pid_ = 0;
    return rc;
  }

  // Polls the log until its last step is the model's final state (or the daemon exits).
  bool WaitFinished(int timeout_ms) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      if (Read(dir_ / "data").finished) return true;
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = 0;
        return Read(dir_ / "data").finished;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  // Start, wait for the final state, read it through `hrcctl state --json`, SIGTERM; the
  // log's transcript.
  Transcript FullRun() {
    Start();
    EXPECT_TRUE(WaitFinished(180000)) << "the run did not finish; log tail:\n" << LogTail();
    std::string out;
    if (pid_ > 0 && Ctl("state --json --socket " + (dir_ / "s.sock").string(), &out) == 0) {
      state_ = json::parse(out, nullptr, false);
    }
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      EXPECT_EQ(Wait(20000), 0) << LogTail();
    }
    return Read(dir_ / "data");
  }

  int Ctl(const std::string& args, std::string* out) {
    return e2e::RunHrcctl(bin_, args, dir_ / "ctl.out", out);
  }

  std::string LogTail() const {
    std::string log = Slurp(dir_ / "hrcd.log");
    return log.size() > 6000 ? log.substr(log.size() - 6000) : log;
  }
  std::string Log() const { return Slurp(dir_ / "hrcd.log"); }
  fs::path data() const { return dir_ / "data"; }
  // The daemon's state at the end (state.get: {seq, hash, state}); null if unread.
  const json& state() const { return state_; }

 private:
  json state_;
  std::string src_, bin_;
  fs::path dir_;
  pid_t pid_ = 0;
};

class CrusherBase : public ::testing::Test {
 protected:
  void SetUp() override {
    src_ = Env("HRC_SOURCE_DIR");
    bin_ = Env("HRC_BINARY_DIR");
    if (src_.empty() || bin_.empty()) GTEST_SKIP() << "run through ctest";
    base_ = e2e::TestDir("hrcd_crusher");
    auto cell = alloc::LoadCell(src_ + "/config", "crusher");
    ASSERT_TRUE(cell.ok()) << cell.status().ToString();
    cell_ = *cell;
  }
  void TearDown() override {
    if (!base_.empty() && !HasFailure()) fs::remove_all(base_);
  }

  std::string src_, bin_;
  fs::path base_;
  alloc::Cell cell_;
};

class CrusherE2E : public CrusherBase, public ::testing::WithParamInterface<std::string> {};

TEST_P(CrusherE2E, RunsToTheFinalStateWithEveryTaskDoneAndVerifies) {
  const std::string policy = GetParam();
  CrusherRun run(src_, bin_, base_ / "run");
  ASSERT_TRUE(run.Configure(policy));
  Transcript t = run.FullRun();
  ASSERT_TRUE(t.finished) << run.LogTail();
  EXPECT_EQ(run.Log().find("error [sim.crusher]"), std::string::npos) << run.LogTail();
  EXPECT_EQ(t.allocation_failures, 0) << run.LogTail();
  EXPECT_EQ(t.policies, std::set<std::string>{policy});

  ASSERT_TRUE(run.state().is_object()) << "hrcctl state --json gave no state";
  EXPECT_EQ(run.state().value("hash", ""), t.final_hash);
  const json d = run.state()["state"]["descriptors"];
  ASSERT_EQ(cell_.tasks.size(), 28u);
  int by_human = 0, by_robot = 0;
  for (const auto& task : cell_.tasks) {
    const std::string& k = task.id;
    EXPECT_EQ(d.value("status_" + k, ""), "done") << k;
    const std::string by = d.value("by_" + k, "");
    EXPECT_TRUE(by == "human" || by == "robot") << k << " by '" << by << "'";
    if (task.human_only) {
      EXPECT_EQ(by, "human") << k << " is human-only (" << task.human_only_reason << ")";
    }
    by_human += by == "human";
    by_robot += by == "robot";
    EXPECT_LE(d.value("started_" + k, int64_t{-1}), d.value("ended_" + k, int64_t{-2})) << k;
  }
  EXPECT_EQ(by_human, t.task_done);  // one task_done per task the worker did
  // Duration updates, each an event: every completion is in exactly one allocate result,
  // the completing agent's at its completion.
  for (const auto& task : cell_.tasks) {
    EXPECT_EQ(t.duration_updates[task.id], 1) << task.id;
    EXPECT_EQ(t.update_for[task.id], d.value("by_" + task.id, "")) << task.id;
  }

  // issue 5: joint-angle samples feed the workload.
  EXPECT_GT(t.postures, 2 * by_human) << "human.posture observations";
  EXPECT_EQ(t.energy_failures, 0);
  // Every sample is scored: the plugin answers at the sample's own instant, before its
  // task's task_done (a request still pending at task_done would be cancelled).
  EXPECT_EQ(t.energy_ok, t.postures);
  int64_t samples = 0;
  for (const auto& task : cell_.tasks) {
    const auto it = t.energy.find(task.id);
    const int64_t sum = it == t.energy.end() ? 0 : it->second.first;
    const int64_t n = it == t.energy.end() ? 0 : it->second.second;
    EXPECT_EQ(d.value("esum_" + task.id, int64_t{-1}), sum) << task.id;
    EXPECT_EQ(d.value("esamples_" + task.id, int64_t{-1}), n) << task.id;
    if (d.value("by_" + task.id, "") == "human") {
      EXPECT_GT(n, 0) << task.id;
    } else {
      EXPECT_EQ(n, 0) << task.id;
    }
    samples += n;
  }
  EXPECT_EQ(samples, t.energy_ok);
  // The last allocation request: its workload_state is the worker's energy integrated at
  // the measured means (from the log's sums), not at the profile energies.
  ASSERT_TRUE(t.last_alloc_args.is_object());
  const json args = t.last_alloc_args;
  ASSERT_TRUE(args.contains("energy") && args.contains("samples")) << args.dump();
  auto setup = alloc::SetupFromConfig(
      {{"config_dir", src_ + "/config"}, {"cell", "crusher"}, {"e_limit", 0.4}});
  ASSERT_TRUE(setup.ok()) << setup.status().ToString();
  std::vector<alloc::TaskInterval> measured;
  std::vector<alloc::TaskInterval> profile;
  int64_t origin_ms = args.value("now", int64_t{0}), now_ms = origin_ms;
  std::vector<std::pair<int64_t, size_t>> order;
  for (size_t i = 0; i < setup->instance.tasks.size(); ++i) {
    const std::string& id = setup->instance.tasks[i].id;
    if (args["status"].value("status_" + id, "") == "pending") continue;
    origin_ms = std::min(origin_ms, args["started"].value("started_" + id, int64_t{0}));
    if (args["by"].value("by_" + id, "") == "human")
      order.push_back({args["started"].value("started_" + id, int64_t{0}), i});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [start, i] : order) {
    const std::string& id = setup->instance.tasks[i].id;
    const bool done = args["status"].value("status_" + id, "") == "done";
    alloc::TaskInterval iv;
    iv.task = id;
    iv.agent = setup->human_id;
    iv.done = done;
    iv.start_s = static_cast<double>(start) / 1000.0;
    iv.end_s = static_cast<double>(done ? args["ended"].value("ended_" + id, int64_t{0}) : now_ms) /
               1000.0;
    iv.energy = setup->instance.tasks[i].energy;
    profile.push_back(iv);
    // The log's samples of this task up to this request: the args carry the model's sums.
    const int64_t sum = args["energy"].value("esum_" + id, int64_t{0});
    const int64_t n = args["samples"].value("esamples_" + id, int64_t{0});
    if (done) {  // a finished task's samples are all in the log's sums
      EXPECT_EQ(sum, t.energy[id].first) << id;
      EXPECT_EQ(n, t.energy[id].second) << id;
    }
    if (n > 0) iv.energy = static_cast<double>(sum) / static_cast<double>(n) / 1e6;
    measured.push_back(iv);
  }
  ASSERT_FALSE(measured.empty());
  const alloc::WorkloadParams& wp = setup->instance.workload;
  const double o = static_cast<double>(origin_ms) / 1000.0, now = now_ms / 1000.0;
  const alloc::WorkloadState want =
      alloc::IntegrateWorkload(measured, setup->human_id, o, now, wp, nullptr);
  const alloc::WorkloadState prof =
      alloc::IntegrateWorkload(profile, setup->human_id, o, now, wp, nullptr);
  const json ws = t.last_alloc_result["request"]["workload_state"];
  EXPECT_DOUBLE_EQ(ws.value("eq5_integral", 0.0), want.eq5_integral) << ws.dump();
  EXPECT_DOUBLE_EQ(ws.value("excess", 0.0), want.excess) << ws.dump();
  EXPECT_NE(ws.value("eq5_integral", 0.0), prof.eq5_integral) << ws.dump();
  std::cout << "[ crusher ] policy " << policy << ": " << t.postures << " human.posture, "
            << t.energy_ok << " allocation.energy results; last request (t = " << now
            << " s) Eq. 5 integral " << want.eq5_integral << " measured vs " << prof.eq5_integral
            << " from the profiles\n";
  std::cout << "[ crusher ] policy " << policy << ": makespan " << t.final_vtime / 1e9
            << " s (virtual), worker " << by_human << " tasks, robot " << by_robot
            << " tasks, final state " << t.final_hash.substr(0, 12) << "\n";

  // Replay re-runs each decision on its recorded request; this checks the step before
  // it: every recorded request is what the adapter builds from the model's short args
  // under the run's recorded config section (a pure function of the two).
  ASSERT_TRUE(t.alloc_section.is_object()) << "no allocation section in the run_start";
  auto run_setup = alloc::SetupFromConfig(t.alloc_section);
  ASSERT_TRUE(run_setup.ok()) << run_setup.status().ToString();
  ASSERT_EQ(static_cast<int>(t.allocs.size()), t.allocate_ok);
  for (size_t i = 0; i < t.allocs.size(); ++i) {
    auto rebuilt = alloc::BuildRequest(*run_setup, t.allocs[i].first);
    ASSERT_TRUE(rebuilt.ok()) << "allocate result " << i << ": " << rebuilt.status().ToString();
    ASSERT_EQ(hrc::core::FirstDifference(t.allocs[i].second["request"], alloc::ToJson(*rebuilt)),
              "")
        << "allocate result " << i << " of " << t.allocs.size()
        << ": the request rebuilt from its short args differs in this field";
  }

  auto rep = ReplayDir(run.data().string(), {});
  EXPECT_TRUE(rep.ok()) << rep.status().ToString();
  if (rep.ok()) {
    EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;
    EXPECT_EQ(rep->state_hash, t.final_hash);
  }
  std::string out;
  EXPECT_EQ(run.Ctl("replay " + run.data().string() + " --verify", &out), 0) << out;
  EXPECT_NE(out.find("replay ok"), std::string::npos) << out;
  // Every ok allocate and energy result is re-run (adapter.h RerunAllocate, RerunEnergy).
  ASSERT_EQ(run.Ctl("replay " + run.data().string() + " --verify --json", &out), 0) << out;
  const json rj = json::parse(out, nullptr, false);
  EXPECT_EQ(rj.value("reruns_checked", int64_t{-1}), t.allocate_ok + t.energy_ok) << out;
}

INSTANTIATE_TEST_SUITE_P(Policies, CrusherE2E,
                         ::testing::Values("greedy", "sequential", "planned"));

using CrusherSeed = CrusherBase;

// docs/architecture.md: the log's order is a function of the seed, not of thread scheduling. Two
// allocation answers of one step at one virtual time come back from two worker threads in
// either order; the core logs them in request order (daemon/core/core.cc, FoldReady).
TEST_F(CrusherSeed, TheSameSeedTwiceGivesTheSameTranscript) {
  CrusherRun a(src_, bin_, base_ / "a");
  CrusherRun b(src_, bin_, base_ / "b");
  ASSERT_TRUE(a.Configure("greedy"));
  ASSERT_TRUE(b.Configure("greedy"));
  Transcript ta = a.FullRun();
  Transcript tb = b.FullRun();
  ASSERT_TRUE(ta.finished) << a.LogTail();
  ASSERT_TRUE(tb.finished) << b.LogTail();
  EXPECT_EQ(ta.final_hash, tb.final_hash);
  EXPECT_EQ(ta.final_vtime, tb.final_vtime);
  ASSERT_EQ(ta.lines.size(), tb.lines.size());
  for (size_t i = 0; i < ta.lines.size(); ++i)
    ASSERT_EQ(ta.lines[i], tb.lines[i]) << "record " << i;
}

// kill -9 at seeded wall delays, restarting each time: the world resumes from its own
// events (and the core's re-issued requests) and the run ends in the uninterrupted final
// state (or, when a kill lost a worker task's beginning, says so and still finishes).
TEST_F(CrusherSeed, KillNineAndRestartEndsInTheSameFinalState) {
  CrusherRun ref(src_, bin_, base_ / "ref");
  ASSERT_TRUE(ref.Configure("greedy"));
  Transcript want = ref.FullRun();
  ASSERT_TRUE(want.finished) << ref.LogTail();

  CrusherRun run(src_, bin_, base_ / "killed");
  ASSERT_TRUE(run.Configure("greedy"));
  // Each round: start, wait a seeded wall delay, kill -9; a kill counts if the log was not
  // finished after it. The run is paced at 40 virtual seconds per wall second (the 91 s
  // assembly takes about 2.3 s of wall time in all), so the kills land inside it on a fast
  // machine as on a loaded one; at full speed it finishes before the first kill.
  std::mt19937 rng(20261214);
  std::uniform_int_distribution<int> delay_ms(50, 400);
  int kills = 0;
  bool done = false;
  std::string seen;
  for (int round = 0; round < 40 && !done; ++round) {
    run.Start({"--realtime", "--time-scale", "40"});
    // The delay counts from the moment hrcd serves (its socket exists): opening takes
    // 0.05 s here and over a second under the sanitizers.
    for (int i = 0; i < 1500 && !run.Serving(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    run.Kill();
    Transcript now = Read(run.data());
    done = now.finished;
    seen += " " + std::to_string(now.lines.size());
    if (!done) ++kills;
  }
  Transcript t = done ? Read(run.data()) : run.FullRun();
  ASSERT_TRUE(t.finished) << run.LogTail();
  std::cout << "[ crusher ] records after each kill:" << seen << "; " << kills << " kills, "
            << Count(run.Log(), "] world: resumed from") << " resumes\n";
  EXPECT_GT(kills, 0);
  EXPECT_GT(Count(run.Log(), "] world: resumed from"), 0) << run.LogTail();
  // A kill between the step that gives the worker a task and the world's
  // crusher.instructed loses the task's beginning (sim/crusher/README.md, "Resume"); the
  // world then takes it from a later record and says so, and its task_done may come later
  // than in the uninterrupted run. Otherwise the final state is the uninterrupted one.
  const int lost = Count(run.Log(), "before a restart that lost");
  if (lost == 0) {
    EXPECT_EQ(t.final_hash, want.final_hash) << kills << " kills; " << run.LogTail();
    EXPECT_EQ(t.final_vtime, want.final_vtime);
  } else {
    std::cout << "[ crusher ] " << lost << " worker task beginning(s) lost in a kill; makespan "
              << t.final_vtime / 1e9 << " s vs " << want.final_vtime / 1e9 << " s\n";
    EXPECT_GE(t.final_vtime, want.final_vtime);
  }
  // Either way every task is done, the human-only ones by the worker.
  const json d = run.StateNow()["state"]["descriptors"];
  for (const auto& task : cell_.tasks) {
    EXPECT_EQ(d.value("status_" + task.id, ""), "done") << task.id;
    if (task.human_only) {
      EXPECT_EQ(d.value("by_" + task.id, ""), "human") << task.id;
    }
  }
}

}  // namespace
}  // namespace hrc::core
