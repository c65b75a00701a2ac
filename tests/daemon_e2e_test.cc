// tests/daemon_e2e_test.cc — hrcd end to end on the table cell with the script
// world (config/cells/table_script.yaml, config/scripts/table_seq1.yaml):
//  - an uninterrupted run of sequence 1 finishes, the script is satisfied, the
//    log replays and verifies;
//  - kill -9 at seeded random moments, restarting each time, ends with the same
//    transcript (input and step records, canonical) and final state hash;
//  - hrcctl replay --verify passes; --model with an edited model diverges at the
//    first step whose message changed; a log with an altered step record fails.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "store/store.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"

namespace hrc::core {
namespace {
namespace fs = std::filesystem;
using e2e::Env;
using e2e::Slurp;
using nlohmann::json;

struct Transcript {
  std::vector<std::string> lines;  // canonical input/step records, "seq type payload"
  std::string final_hash;
  bool finished = false;
  bool script_failed = false;
  int runs = 0;
  std::vector<std::string> messages;
};

Transcript Read(const fs::path& dir) {
  Transcript t;
  e2e::ForEachRecord(dir, [&t](const store::Record& r, const json& p) {
    if (ClassOf(r.type) == RecordClass::kInput || r.type == rt::kStep) {
      t.lines.push_back(e2e::TranscriptLine(r, p));
    }
    if (r.type == rt::kStep) {
      t.final_hash = p.value("state_hash", "");
      t.finished = p.value("finished", false);
      if (p.contains("messages")) {
        for (const auto& m : p["messages"]) t.messages.push_back(m.value("text", ""));
      }
    }
    if (r.type == rt::kRunStart) ++t.runs;
    if (r.type == rt::kObservation && p.value("name", "") == "script.failed") {
      t.script_failed = true;
    }
  });
  return t;
}

class DaemonTest : public e2e::HrcdScenario {
 protected:
  DaemonTest() : HrcdScenario("hrcd_e2e") {}
  void SetUp() override {
    HrcdScenario::SetUp();
    if (IsSkipped()) return;
    e2e::WriteHrcdYaml(dir_, {dir_ / "data",
                              {fs::path(bin_) / "hrc-plugins"},
                              fs::path(src_) / "config/cells/table_script.yaml",
                              "warn",
                              "snapshot: {every_events: 7, every_seconds: 0}\n"});
  }

  pid_t Start(const std::vector<std::string>& extra = {}) {
    pid_ = e2e::SpawnHrcd(bin_, dir_, extra);
    EXPECT_GT(pid_, 0) << "spawn hrcd in " << bin_;
    return pid_;
  }

  // Waits for exit; returns the exit status or -1 on timeout.
  int Wait(int timeout_ms) {
    const int rc = e2e::WaitExit(pid_, timeout_ms);
    if (rc >= 0) pid_ = 0;
    return rc;
  }

  bool WaitFinished(int timeout_ms, int runs = 1) {
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      Transcript t = Read(dir_ / "data");
      if (t.finished && t.runs >= runs) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  // An uninterrupted run of sequence 1: started, finished, stopped with SIGTERM.
  Transcript FullRun() {
    Start();
    EXPECT_TRUE(WaitFinished(20000)) << Slurp(dir_ / "hrcd.log");
    kill(pid_, SIGTERM);
    EXPECT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
    return Read(dir_ / "data");
  }

  int Ctl(const std::string& args, std::string* out) {
    return e2e::RunHrcctl(bin_, args, dir_ / "ctl.out", out);
  }

};

TEST_F(DaemonTest, SequenceOneRunsToCompletionAndVerifies) {
  Transcript t = FullRun();
  ASSERT_TRUE(t.finished);
  EXPECT_FALSE(t.script_failed) << Slurp(dir_ / "hrcd.log");
  EXPECT_FALSE(t.messages.empty());
  EXPECT_EQ(t.final_hash.size(), 64u);
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;
  EXPECT_EQ(rep->state_hash, t.final_hash);
  EXPECT_GT(rep->steps_checked, 10u);
  std::string out;
  EXPECT_EQ(Ctl("replay " + (dir_ / "data").string() + " --verify", &out), 0) << out;
  EXPECT_NE(out.find("replay ok"), std::string::npos) << out;

  // A second start on the finished log resumes (no new run) and stops cleanly.
  Start();
  for (int i = 0; i < 1000 && !fs::exists(dir_ / "s.sock"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // serving (slow under ASan)
  }
  kill(pid_, SIGTERM);
  EXPECT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
  Transcript again = Read(dir_ / "data");
  EXPECT_EQ(again.lines, t.lines);
}

TEST_F(DaemonTest, KillNineAtRandomMomentsGivesTheSameSession) {
  Transcript reference = FullRun();
  ASSERT_TRUE(reference.finished);
  fs::remove_all(dir_ / "data");

  std::mt19937 rng(20261214);  // seeded: the same kill moments every run
  std::uniform_int_distribution<int> delay_ms(0, 60);
  int kills = 0;
  for (int round = 0; round < 40; ++round) {
    Start();
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    if (Read(dir_ / "data").finished) break;
    kill(pid_, SIGKILL);
    Wait(5000);
    ++kills;
  }
  if (pid_ == 0) Start();
  ASSERT_TRUE(WaitFinished(20000)) << Slurp(dir_ / "hrcd.log");
  kill(pid_, SIGTERM);
  ASSERT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
  EXPECT_GT(kills, 0);
  Transcript t = Read(dir_ / "data");
  EXPECT_EQ(t.final_hash, reference.final_hash);
  ASSERT_EQ(t.lines.size(), reference.lines.size());
  for (size_t i = 0; i < t.lines.size(); ++i) {
    ASSERT_EQ(t.lines[i], reference.lines[i]) << "record " << i << " after " << kills << " kills";
  }
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value());
}

TEST_F(DaemonTest, WhatIfModelDivergesAtTheFirstChangedMessage) {
  Transcript t = FullRun();
  ASSERT_TRUE(t.finished);
  // Pick the first spoken message that is literal text in the model file.
  std::string model = Slurp(fs::path(src_) / "config/models/table_assembly.yaml");
  std::string text;
  for (const auto& m : t.messages) {
    if (!m.empty() && model.find(m) != std::string::npos) {
      text = m;
      break;
    }
  }
  ASSERT_FALSE(text.empty()) << "no literal message found in the model";
  std::string edited = model;
  for (size_t p = edited.find(text); p != std::string::npos; p = edited.find(text, p + 6)) {
    edited.replace(p, text.size(), "EDITED");
  }
  fs::path mf = dir_ / "edited.yaml";
  std::ofstream(mf) << edited;
  // Expected: the first step record whose messages contain the text.
  uint64_t want = 0;
  for (const auto& line : t.lines) {
    if (line.find(" step ") != std::string::npos && line.find(text) != std::string::npos) {
      want = std::stoull(line.substr(0, line.find(' ')));
      break;
    }
  }
  ASSERT_GT(want, 0u);
  ReplayOptions o;
  o.model_file = mf.string();
  auto rep = ReplayDir((dir_ / "data").string(), o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, want);
  EXPECT_EQ(rep->divergence->field, "messages");
  std::string out;
  EXPECT_EQ(Ctl("replay " + (dir_ / "data").string() + " --verify --model " + mf.string(), &out),
            1)
      << out;
  EXPECT_NE(out.find("DIVERGED at seq " + std::to_string(want)), std::string::npos) << out;
}

TEST_F(DaemonTest, AlteredStepRecordFailsVerify) {
  Transcript t = FullRun();
  ASSERT_TRUE(t.finished);
  // Copy the log record by record into a new store, altering one step record.
  store::Options in;
  in.dir = (dir_ / "data").string();
  in.read_only = true;
  auto src = store::Store::Open(in);
  ASSERT_TRUE(src.ok());
  store::Options out;
  out.dir = (dir_ / "altered").string();
  out.durability = store::Durability::kNone;
  auto dst = store::Store::Open(out);
  ASSERT_TRUE(dst.ok()) << dst.status().ToString();
  auto rd = (*src)->ReadFrom(1);
  ASSERT_TRUE(rd.ok());
  store::Record r;
  uint64_t altered = 0;
  int steps = 0;
  while (*(*rd)->Next(&r)) {
    std::string payload = r.payload;
    if (r.type == rt::kStep && ++steps == 5) {
      json p = json::parse(payload);
      p["state_hash"] = std::string(64, '0');
      payload = p.dump();
      altered = r.seq;
    }
    store::Event e{r.type, r.schema, r.wall_time_ns, payload};
    ASSERT_TRUE((*dst)->Append({&e, 1}).ok());
  }
  ASSERT_TRUE((*dst)->WaitDurable((*dst)->last_seq()).ok());
  dst->reset();
  auto rep = ReplayDir((dir_ / "altered").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, altered);
  EXPECT_EQ(rep->divergence->field, "state_hash");
  std::string o2;
  EXPECT_EQ(Ctl("replay " + (dir_ / "altered").string() + " --verify", &o2), 1) << o2;
}

TEST_F(DaemonTest, RefusesAChangedModelAndBeginsANewRunOnRequest) {
  Transcript t = FullRun();
  ASSERT_TRUE(t.finished);
  // A cell whose model differs: copy the cell and model with one edit.
  std::string model = Slurp(fs::path(src_) / "config/models/table_assembly.yaml");
  fs::create_directories(dir_ / "cells");
  std::ofstream(dir_ / "model.yaml") << model << "\n# edited\n";
  std::string cell = Slurp(fs::path(src_) / "config/cells/table_script.yaml");
  auto p = cell.find("model: ../models/table_assembly.yaml");
  ASSERT_NE(p, std::string::npos);
  cell.replace(p, std::string("model: ../models/table_assembly.yaml").size(),
               "model: ../model.yaml");
  auto s = cell.find("script: ../scripts/");
  ASSERT_NE(s, std::string::npos);
  cell.replace(s, std::string("script: ../scripts/").size(),
               "script: " + (fs::path(src_) / "config/scripts").string() + "/");
  std::ofstream(dir_ / "cells/table.yaml") << cell;
  Start({"--cell", (dir_ / "cells/table.yaml").string()});
  EXPECT_EQ(Wait(10000), 3);
  std::string log = Slurp(dir_ / "hrcd.log");
  EXPECT_NE(log.find("--new-run"), std::string::npos) << log;
  Start({"--cell", (dir_ / "cells/table.yaml").string(), "--new-run"});
  ASSERT_TRUE(WaitFinished(20000, 2)) << Slurp(dir_ / "hrcd.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(pid_, SIGTERM);
  EXPECT_EQ(Wait(10000), 0);
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_EQ(rep->runs, 2u);
  EXPECT_FALSE(rep->divergence.has_value());
}

TEST_F(DaemonTest, PauseSurvivesKillNineAndARepeatedPauseIsIgnored) {
  Transcript t = FullRun();
  ASSERT_TRUE(t.finished);
  Start();
  const std::string sock = "--socket " + (dir_ / "s.sock").string() + " --json";
  std::string out;
  int rc = -1;
  for (int i = 0; i < 200 && (rc = Ctl("status " + sock, &out)) != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(rc, 0) << out;
  ASSERT_EQ(Ctl("pause --reason e2e " + sock, &out), 0) << out;
  EXPECT_NE(out.find("\"accepted\""), std::string::npos) << out;
  ASSERT_EQ(Ctl("status " + sock, &out), 0) << out;
  EXPECT_NE(out.find("\"paused\":true"), std::string::npos) << out;
  kill(pid_, SIGKILL);
  Wait(10000);
  Start();
  for (int i = 0; i < 200 && (rc = Ctl("status " + sock, &out)) != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"paused\":true"), std::string::npos)
      << "the pause was lost over kill -9: " << out;
  EXPECT_EQ(Ctl("pause " + sock, &out), 1) << out;  // ignored: exit 1
  EXPECT_NE(out.find("already paused"), std::string::npos) << out;
  ASSERT_EQ(Ctl("resume " + sock, &out), 0) << out;
  ASSERT_EQ(Ctl("status " + sock, &out), 0) << out;
  EXPECT_NE(out.find("\"paused\":false"), std::string::npos) << out;
  kill(pid_, SIGTERM);
  EXPECT_EQ(Wait(10000), 0) << Slurp(dir_ / "hrcd.log");
  auto rep = ReplayDir((dir_ / "data").string(), {});
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value());
}

}  // namespace
}  // namespace hrc::core
