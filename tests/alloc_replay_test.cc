// tests/alloc_replay_test.cc — replay's pure re-run of allocation.allocate
// (daemon/core/replay.h PureRerun, adapter.h RerunAllocate) on a log fragment built here
// record by record: a run_start with a one-invoke model, its step (the allocate request),
// the plugin's ok result and its step. The untouched log replays clean with one re-run;
// an altered `answer`, `decision` or `duration_update` diverges at the action_result's
// seq; likewise an allocation.energy result (RerunEnergy) with an altered energy_uj.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "plugins/allocation/adapter.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

using nlohmann::json;

constexpr const char* kModel = R"(version: 1
model: alloc_replay
domains:
  decision: [start, wait, none]
actions:
  allocation.allocate:
    class: allocation
    deadline: 10s
    result:
      decision: {type: enum, of: decision}
initial: asking
states:
  - id: asking
    entry:
      - invoke: allocation.allocate
        args: {agent: robot}
        on_failure: {target: done}
        on_timeout: {target: done}
    transitions:
      - on: allocation.allocate
        target: done
  - id: done
    final: true
)";

constexpr const char* kEnergyModel = R"(version: 1
model: energy_replay
actions:
  allocation.energy:
    class: allocation
    deadline: 10s
    result:
      energy_uj: {type: int, min: 0, max: 2000000000}
initial: scoring
states:
  - id: scoring
    entry:
      - invoke: allocation.energy
        args: {trunk: 60, neck: 20, shoulder_left: 90, shoulder_right: 90, elbow_left: 100,
               elbow_right: 100, wrist_left: 15, wrist_right: 15}
        on_failure: {target: done}
        on_timeout: {target: done}
    transitions:
      - on: allocation.energy
        target: done
  - id: done
    final: true
)";

core::PureRerun Hook() {
  return [](const std::string&, const json& args, const json& recorded) -> std::optional<json> {
    return RerunAllocate(args, recorded);
  };
}

// The short args of the robot at t = 0 in a three-task cell, and the plugin's result.
json PluginResult() {
  Instance inst = testing::TwoAgents(
      {testing::T("A", 2, 3, {}, 0.3), testing::T("B", 4, 2), testing::T("C", 3, -1, {0}, 0.5)});
  auto s = SetupFromInstance(inst, {{"policy", "planned"}, {"budget", {{"iterations", 60}}}});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  json args = {{"agent", "robot"}, {"now", 0}};
  for (const char* g : {"status", "by", "started", "ended"}) args[g] = json::object();
  for (const char* t : {"A", "B", "C"}) {
    args["status"][std::string("status_") + t] = "pending";
    args["by"][std::string("by_") + t] = "none";
    args["started"][std::string("started_") + t] = 0;
    args["ended"][std::string("ended_") + t] = 0;
  }
  auto r = AllocateShort(*s, args);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return *r;
}

// run_start, its step, the action_result carrying `result`, its step.
std::vector<store::Record> Log(const json& result, const char* model_text = kModel) {
  auto m = model::LoadModelText(model_text, "alloc_replay");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  std::vector<store::Record> out;
  auto add = [&](uint16_t type, const json& payload) {
    store::Record r;
    r.seq = out.size() + 1;
    r.type = type;
    r.schema = core::kEventSchema;
    r.payload = core::Encode(payload);
    out.push_back(r);
  };
  core::RunStart rs;
  rs.daemon_version = "test";
  rs.config = json::object();
  rs.model_text = model_text;
  rs.model_hash = "-";
  add(core::rt::kRunStart, core::ToJson(rs));
  model::State state = model::InitialState(**m);
  model::StepResult scratch;
  core::StepRecord s1 = core::Fold(**m, &state, core::StartInput(1, 0), &scratch);
  EXPECT_EQ(s1.body["requests"].size(), 1u);
  add(core::rt::kStep, core::ToJson(s1));
  core::InputEvent e;
  e.type = core::rt::kActionResult;
  e.vtime = 0;
  e.source = "hrc.allocation.hfsm";
  e.request = {1, 0};
  e.outcome = "ok";
  e.result = result;
  add(core::rt::kActionResult, core::ToJson(e));
  add(core::rt::kStep, core::ToJson(core::Fold(**m, &state, core::ToModelInput(e, 3), &scratch)));
  return out;
}

Result<core::ReplayReport> ReplayRecords(const std::vector<store::Record>& recs,
                                         const core::ReplayOptions& o) {
  std::size_t i = 0;
  return core::Replay(
      [&](store::Record* r) -> Result<bool> {
        if (i == recs.size()) return false;
        *r = recs[i++];
        return true;
      },
      o);
}

TEST(AllocReplay, RecordedResultReplaysCleanWithOneRerun) {
  core::ReplayOptions o;
  o.pure_reruns = {{"allocation.allocate", Hook()}};
  auto rep = ReplayRecords(Log(PluginResult()), o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;
  EXPECT_EQ(rep->reruns_checked, 1u);
  EXPECT_EQ(rep->steps_checked, 2u);
}

TEST(AllocReplay, AlteredAnswerDivergesAtTheResultSeq) {
  json res = PluginResult();
  ASSERT_EQ(res["decision"], "start");
  json altered = res;
  altered["answer"]["predicted_makespan_s"] = 1.0;
  core::ReplayOptions o;
  o.pure_reruns = {{"allocation.allocate", Hook()}};
  auto rep = ReplayRecords(Log(altered), o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, 3u);
  EXPECT_EQ(rep->divergence->field, "result.answer");
  EXPECT_EQ(rep->divergence->recorded, altered["answer"]);
  EXPECT_EQ(rep->divergence->recomputed, res["answer"]);
  EXPECT_NE(rep->divergence->message.find("allocation.allocate"), std::string::npos);
  EXPECT_EQ(rep->steps_checked, 1u);  // stopped before folding the altered result
  // Without the hook the same log replays clean: the re-run is what catches it.
  o.pure_reruns.clear();
  auto plain = ReplayRecords(Log(altered), o);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->divergence.has_value());
}

TEST(AllocReplay, AlteredDecisionForTheAgentDiverges) {
  json altered = PluginResult();
  altered["decision"] = "wait";
  altered.erase("task");
  core::ReplayOptions o;
  o.pure_reruns = {{"allocation.allocate", Hook()}};
  auto rep = ReplayRecords(Log(altered), o);
  ASSERT_TRUE(rep.ok());
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, 3u);
  EXPECT_EQ(rep->divergence->field, "result.decision");
}

TEST(AllocReplay, AlteredDurationUpdateDiverges) {
  // The robot finished A at 3 s and asks then: its result records the update.
  Instance inst = testing::TwoAgents(
      {testing::T("A", 2, 3, {}, 0.3), testing::T("B", 4, 2), testing::T("C", 3, -1, {0}, 0.5)});
  auto s = SetupFromInstance(inst, json::object());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  json args = {{"agent", "robot"}, {"now", 3000}};
  for (const char* g : {"status", "by", "started", "ended"}) args[g] = json::object();
  for (const char* t : {"A", "B", "C"}) {
    const bool a = std::string(t) == "A";
    args["status"][std::string("status_") + t] = a ? "done" : "pending";
    args["by"][std::string("by_") + t] = a ? "robot" : "none";
    args["started"][std::string("started_") + t] = 0;
    args["ended"][std::string("ended_") + t] = a ? 3000 : 0;
  }
  auto res = AllocateShort(*s, args);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  ASSERT_TRUE(res->contains("duration_update"));
  core::ReplayOptions o;
  o.pure_reruns = {{"allocation.allocate", Hook()}};
  auto clean = ReplayRecords(Log(*res), o);
  ASSERT_TRUE(clean.ok()) << clean.status().ToString();
  EXPECT_FALSE(clean->divergence.has_value()) << clean->divergence->message;
  json altered = *res;
  altered["duration_update"]["observed_s"] = 2.0;
  auto rep = ReplayRecords(Log(altered), o);
  ASSERT_TRUE(rep.ok());
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, 3u);
  EXPECT_EQ(rep->divergence->field, "result.duration_update");
}

TEST(AllocReplay, EnergyResultReplaysAndAnAlteredOneDiverges) {
  auto setup = SetupFromInstance(testing::TwoAgents({testing::T("A", 2, 3)}), json::object());
  ASSERT_TRUE(setup.ok());
  auto e = EnergyOfPosture(setup->workload_model, {{"trunk", 60},
                                                   {"neck", 20},
                                                   {"shoulder_left", 90},
                                                   {"shoulder_right", 90},
                                                   {"elbow_left", 100},
                                                   {"elbow_right", 100},
                                                   {"wrist_left", 15},
                                                   {"wrist_right", 15}});
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  core::ReplayOptions o;
  o.pure_reruns = {
      {"allocation.energy",
       [](const std::string&, const json& args, const json& recorded) -> std::optional<json> {
         return RerunEnergy(args, recorded);
       }}};
  auto clean = ReplayRecords(Log(*e, kEnergyModel), o);
  ASSERT_TRUE(clean.ok()) << clean.status().ToString();
  EXPECT_FALSE(clean->divergence.has_value()) << clean->divergence->message;
  EXPECT_EQ(clean->reruns_checked, 1u);
  json altered = *e;
  altered["energy_uj"] = 400000;
  auto rep = ReplayRecords(Log(altered, kEnergyModel), o);
  ASSERT_TRUE(rep.ok());
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, 3u);
  EXPECT_EQ(rep->divergence->field, "result.energy_uj");
}

// On a real daemon log (a crusher run's data dir in $HRC_ALLOC_LOG; skipped without it):
// the log replays clean with every allocate result re-run, and a copy with the first
// allocate result's answer altered diverges at that seq. The copy is left in
// $HRC_ALLOC_LOG_OUT when set (for `hrcctl replay DIR --verify` by hand).
TEST(AllocReplay, DaemonLogWithAnAlteredAnswerDiverges) {
  const char* in_dir = std::getenv("HRC_ALLOC_LOG");
  if (in_dir == nullptr) GTEST_SKIP() << "set HRC_ALLOC_LOG to a crusher run's data dir";
  const char* out_env = std::getenv("HRC_ALLOC_LOG_OUT");
  std::string out_dir = out_env ? out_env : ::testing::TempDir() + "/alloc_replay_altered";
  std::filesystem::remove_all(out_dir);
  // The recorded crusher model names its tasks_file relative to the model file; replay
  // resolves it against the current directory.
  ASSERT_EQ(chdir((testing::ConfigDir() + "/models").c_str()), 0);
  core::ReplayOptions o;
  o.pure_reruns = {{"allocation.allocate", Hook()}};
  auto clean = core::ReplayDir(in_dir, o);
  ASSERT_TRUE(clean.ok()) << clean.status().ToString();
  EXPECT_FALSE(clean->divergence.has_value()) << clean->divergence->message;
  EXPECT_GT(clean->reruns_checked, 0u);
  std::printf("clean: %llu records, %llu allocate results re-run\n",
              static_cast<unsigned long long>(clean->records),
              static_cast<unsigned long long>(clean->reruns_checked));

  store::Options so;
  so.dir = in_dir;
  so.read_only = true;
  auto src = store::Store::Open(so);
  ASSERT_TRUE(src.ok()) << src.status().ToString();
  store::Options dopt;
  dopt.dir = out_dir;
  dopt.durability = store::Durability::kNone;
  auto dst = store::Store::Open(dopt);
  ASSERT_TRUE(dst.ok()) << dst.status().ToString();
  auto rd = (*src)->ReadFrom(1);
  ASSERT_TRUE(rd.ok());
  store::Record r;
  uint64_t altered = 0;
  while (*(*rd)->Next(&r)) {
    std::string payload = r.payload;
    if (altered == 0 && r.type == core::rt::kActionResult) {
      json p = json::parse(payload);
      if (p.contains("result") && p["result"].contains("answer")) {
        p["result"]["answer"]["predicted_makespan_s"] = 12345.0;
        payload = p.dump();
        altered = r.seq;
      }
    }
    store::Event e{r.type, r.schema, r.wall_time_ns, payload};
    ASSERT_TRUE((*dst)->Append({&e, 1}).ok());
  }
  ASSERT_GT(altered, 0u);
  ASSERT_TRUE((*dst)->WaitDurable((*dst)->last_seq()).ok());
  dst->reset();
  auto rep = core::ReplayDir(out_dir, o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  ASSERT_TRUE(rep->divergence.has_value());
  EXPECT_EQ(rep->divergence->seq, altered);
  EXPECT_EQ(rep->divergence->field, "result.answer");
  std::printf("altered seq %llu: %s\n", static_cast<unsigned long long>(altered),
              rep->divergence->message.c_str());
}

TEST(AllocReplay, RegisteredHooksAreTheDefault) {
  core::RegisterPureRerun("test.pure", Hook());
  core::ReplayOptions o;
  EXPECT_EQ(o.pure_reruns.count("test.pure"), 1u);
}

}  // namespace
}  // namespace hrc::alloc
