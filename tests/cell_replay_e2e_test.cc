// tests/cell_replay_e2e_test.cc — the cell description end to end (docs/cell.md):
//  - hrcd reads the crusher cell file's description: once and records it in the run start
//    (config.cell.description, its SHA-256 beside it), equal to what the cell part loads
//    from the same files;
//  - the plugins take agents, objects and tasks from hrc.cell/1, not from files: the
//    allocation plugin's and sim.crusher's config_dir point at a directory that does not
//    exist, and the run still completes all 28 tasks;
//  - a restart after an object's weight changed is refused, naming the description's hash;
//  - after the run the cell files are deleted or changed (agents, objects, tasks, models),
//    and `hrcctl replay DIR --verify` still passes, and the recorded description is still
//    the one the run used; the allocation results are re-run (through the recorded .so,
//    whose plugin gets the recorded description from hrc.cell/1).
// The config tree is a copy of the shipped config/ in the test's directory, so deleting
// its files touches nothing else.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "cell/cell.h"
#include "daemon/core/cell_record.h"
#include "daemon/core/events.h"
#include "store/store.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class CellReplay : public e2e::HrcdScenario {
 protected:
  CellReplay() : HrcdScenario("hrc_cell_replay") {}

  // The run start's payload, and whether the last step is the model's final state.
  struct Log {
    json run_start;
    bool finished = false;
    int task_done = 0;
    int allocate_ok = 0;
  };
  Log Read() const {
    Log l;
    std::set<std::string> alloc_ids;
    e2e::ForEachRecord(dir_ / "data", [&](const store::Record& r, const json& p) {
      if (!p.is_object()) return;
      if (r.type == rt::kRunStart) l.run_start = p;
      if (r.type == rt::kStep) {
        l.finished = p.value("finished", false);
        for (const auto& q : p.value("requests", json::array())) {
          if (q.value("action", "") == "allocation.allocate") alloc_ids.insert(q.value("id", ""));
        }
      }
      if (r.type == rt::kHumanSignal && p.value("name", "") == "task_done") ++l.task_done;
      if (r.type == rt::kActionResult && alloc_ids.count(p.value("request", "")) &&
          p.value("outcome", "") == "ok") {
        ++l.allocate_ok;
      }
    });
    return l;
  }

  bool WaitFinished(int timeout_ms) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      if (Read().finished) return true;
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = 0;
        return Read().finished;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  std::string LogTail() const {
    std::string log = e2e::Slurp(dir_ / "hrcd.log");
    return log.size() > 4000 ? log.substr(log.size() - 4000) : log;
  }
};

TEST_F(CellReplay, TheRunUsesTheRecordedDescriptionAndReplayNeedsNoCellFile) {
  const fs::path config = dir_ / "config";
  fs::copy(fs::path(src_) / "config", config, fs::copy_options::recursive);
  const fs::path cell_file = config / "cells" / "crusher.yaml";
  std::string cell = e2e::Slurp(cell_file);
  // The plugins' own file trees do not exist: only hrc.cell/1 can give them the cell.
  size_t at = 0;
  for (int k = 0; k < 2; ++k) {
    at = cell.find("config_dir: ..", at);
    ASSERT_NE(at, std::string::npos) << "crusher.yaml: expected two `config_dir: ..`";
    cell.replace(at, 14, "config_dir: ../no-such-config");
    at += 14;
  }
  ASSERT_EQ(cell.find("config_dir: .. "), std::string::npos);
  std::ofstream(cell_file) << cell;
  e2e::WriteHrcdYaml(dir_, {dir_ / "data", {fs::path(bin_) / "hrc-plugins"}, cell_file});

  // What the cell part loads from the files, before the run.
  auto expected = cell::LoadFromCellFile(cell, cell_file.string(), "crusher");
  ASSERT_TRUE(expected.ok()) << expected.status().ToString();
  ASSERT_EQ(expected->tasks.size(), 28u);

  pid_ = e2e::SpawnHrcd(bin_, dir_, {});
  ASSERT_GT(pid_, 0);
  ASSERT_TRUE(WaitFinished(240000)) << "the run did not finish; hrcd log tail:\n" << LogTail();
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    EXPECT_EQ(e2e::WaitExit(pid_, 20000), 0) << LogTail();
    pid_ = 0;
  }
  const Log log = Read();
  EXPECT_GT(log.task_done, 0) << "sim.crusher's worker signalled no task_done";
  EXPECT_GT(log.allocate_ok, 0) << "the allocation plugin answered no allocate request";

  // The run start holds the description, byte for byte what the files gave.
  auto rs = RunStartFromJson(log.run_start, 1);
  ASSERT_TRUE(rs.ok()) << rs.status().ToString();
  auto recorded = RecordedCellJson(*rs, 1);
  ASSERT_TRUE(recorded.ok()) << recorded.status().ToString();
  EXPECT_EQ(*recorded, cell::CanonicalJson(*expected));
  EXPECT_EQ(log.run_start["config"]["cell"]["description_sha256"], cell::Sha256Hex(*recorded));

  // A restart on a changed description is refused (the resumed run's plugins would see
  // another cell than its run start records): an object's weight, nothing of the model.
  {
    const fs::path objects = config / "objects" / "crusher.yaml";
    std::string text = e2e::Slurp(objects);
    const size_t at = text.find("{id: shaft, weight_kg: 0.35,");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 28, "{id: shaft, weight_kg: 0.36,");
    std::ofstream(objects) << text;
    pid_ = e2e::SpawnHrcd(bin_, dir_, {});
    ASSERT_GT(pid_, 0);
    const int code = e2e::WaitExit(pid_, 60000);
    pid_ = code >= 0 ? 0 : pid_;
    EXPECT_NE(code, 0);
    EXPECT_NE(e2e::Slurp(dir_ / "hrcd.log").find("was recorded with a cell description of hash"),
              std::string::npos)
        << LogTail();
  }

  // Now the cell's files go or change: replay must not notice.
  fs::remove_all(config / "agents");
  fs::remove_all(config / "objects");
  fs::remove_all(config / "models");
  {
    std::string tasks = e2e::Slurp(config / "cells" / "crusher" / "tasks.yaml");
    const size_t at = tasks.find("duration_s: {human: 4.0, robot: 5.2}");
    ASSERT_NE(at, std::string::npos);
    tasks.replace(at, 36, "duration_s: {human: 40.0, robot: 50.2}");
    std::ofstream(config / "cells" / "crusher" / "tasks.yaml") << tasks;
  }
  std::string out;
  const int rc = e2e::RunHrcctl(bin_, "replay " + (dir_ / "data").string() + " --verify",
                                dir_ / "replay.out", &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("replay ok"), std::string::npos) << out;
  // The allocation results were re-run through the recorded .so (docs/plugins.md,
  // "Re-runnable actions"), whose plugin got the recorded description from hrc.cell/1: its
  // config_dir never existed and the files are gone.
  const int jrc = e2e::RunHrcctl(bin_, "replay " + (dir_ / "data").string() + " --verify --json",
                                 dir_ / "replay.json", &out);
  EXPECT_EQ(jrc, 0) << out;
  const json rep = json::parse(
      out.substr(out.rfind("\n{") == std::string::npos ? 0 : out.rfind("\n{") + 1), nullptr, false);
  ASSERT_TRUE(rep.is_object()) << out;
  EXPECT_GT(rep.value("reruns_checked", 0), 0) << out;
  // And the record still gives the description the run used.
  auto again = RecordedCell(*rs, 1);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(*again->FindTask("T1")->duration_robot_s, 5.2);
  EXPECT_EQ(again->agents.size(), 2u);
}

}  // namespace
}  // namespace hrc::core
