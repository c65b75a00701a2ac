// tests/crusher_manual_e2e_test.cc — hrcd on the crusher cell (config/cells/crusher.yaml)
// under --realtime, with one manual `hrcctl signal task_done` while the worker is on a
// task (issue 9, defect 15). The crusher world logs, for each task it gives the worker,
// `crusher.instructed {task, at_ns, due_ns}` (due_ns - at_ns is the seeded duration). The
// test checks from the log that every press of the simulated worker is for the task the
// worker is on and comes at that task's due_ns: before the fix, the press of the task the
// manual signal ended still came and ended the worker's next task early (0.72 s and
// 0.05 s instead of about 6 s were seen), and so on down the run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include "daemon/core/events.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using e2e::Env;
using e2e::Slurp;
using nlohmann::json;

struct Instructed {
  std::string task;
  int64_t at = 0, due = 0;
};
struct Press {
  std::string source, task;
  int64_t vtime = 0;
};
struct Log {
  bool finished = false;
  std::vector<Instructed> instructed;  // in log order
  std::vector<Press> presses;          // task_done inputs, in log order
  // For each press, the index into `instructed` of the task the worker was on (-1: none).
  std::vector<int> on;
};

Log Read(const fs::path& dir) {
  Log l;
  e2e::ForEachRecord(dir, [&l](const store::Record& r, const json& p) {
    if (!p.is_object()) return;
    if (r.type == rt::kStep) l.finished = p.value("finished", false);
    const json args = p.value("args", json::object());
    if (r.type == rt::kObservation && p.value("name", "") == "crusher.instructed") {
      l.instructed.push_back({args.value("task", ""), args.value("at_ns", int64_t{0}),
                              args.value("due_ns", int64_t{0})});
    }
    if (r.type == rt::kHumanSignal && p.value("name", "") == "task_done") {
      l.presses.push_back(
          {p.value("source", ""), args.value("task", ""), p.value("vtime", int64_t{0})});
      l.on.push_back(static_cast<int>(l.instructed.size()) - 1);
    }
  });
  return l;
}

class CrusherManual : public e2e::HrcdScenario {
 protected:
  CrusherManual() : HrcdScenario("hrcd_crusher_manual") {}
};

TEST_F(CrusherManual, AManualTaskDoneLeavesTheWorkersLaterPressesAsTheSeedGives) {
  const std::string& bin = bin_;
  const fs::path& dir = dir_;
  ASSERT_TRUE(e2e::WriteCrusherCell(src_, dir, "greedy"));
  e2e::WriteHrcdYaml(dir, {dir / "data", {fs::path(bin) / "hrc-plugins"}, dir / "crusher.yaml"});
  // --realtime so that the signal lands while the worker is on a task (ten virtual seconds
  // per wall second: a human task lasts several virtual seconds).
  pid_ = e2e::SpawnHrcd(bin, dir, {"--realtime", "--time-scale", "10"});
  const pid_t pid = pid_;
  ASSERT_GT(pid, 0);
  auto wait_log = [&](auto pred, int ms) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end) {
      if (pred(Read(dir / "data"))) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };
  // The worker's second task has begun and is not done yet: press for them.
  ASSERT_TRUE(wait_log(
      [](const Log& l) { return l.instructed.size() >= 2 && l.on.size() < l.instructed.size(); },
      300000))
      << Slurp(dir / "hrcd.log");
  std::string out;
  EXPECT_EQ(e2e::RunHrcctl(bin, "signal task_done --socket " + (dir / "s.sock").string(),
                           dir / "ctl.out", &out),
            0)
      << out;
  EXPECT_TRUE(wait_log([](const Log& l) { return l.finished; }, 300000)) << Slurp(dir / "hrcd.log");
  kill(pid, SIGTERM);
  EXPECT_EQ(e2e::WaitExit(pid, 30000), 0) << Slurp(dir / "hrcd.log");
  pid_ = 0;

  Log l = Read(dir / "data");
  ASSERT_TRUE(l.finished);
  int manual = -1;
  for (size_t i = 0; i < l.presses.size(); ++i) {
    if (l.presses[i].source == "socket") manual = static_cast<int>(i);
  }
  ASSERT_GE(manual, 0) << "the manual task_done is not in the log";
  const int ended = l.on[manual];  // the task the manual press ended
  ASSERT_GE(ended, 0);
  size_t later = 0;
  for (size_t i = 0; i < l.presses.size(); ++i) {
    if (static_cast<int>(i) == manual) continue;
    const Press& p = l.presses[i];
    ASSERT_GE(l.on[i], 0) << "press " << i << " before any task";
    const Instructed& on = l.instructed[l.on[i]];
    // Each simulated press is for the task the worker is on, at its seeded due time.
    EXPECT_EQ(p.task, on.task) << "press " << i << " at " << p.vtime;
    EXPECT_EQ(p.vtime, on.due) << "press " << i << " for " << p.task << " (task " << on.task
                               << " begun at " << on.at << ")";
    EXPECT_NE(l.on[i], ended) << "the ended task " << on.task << " was pressed again";
    if (l.on[i] > ended) ++later;
  }
  EXPECT_GT(later, 0u) << "no task after the manual one";
  EXPECT_NE(Slurp(dir / "hrcd.log").find("by another signal; the simulated press"),
            std::string::npos);
}

}  // namespace
}  // namespace hrc::core
