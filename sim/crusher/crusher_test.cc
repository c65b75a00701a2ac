// sim/crusher/crusher_test.cc — the crusher world's logic on the real crusher cell
// (config/cells/crusher/tasks.yaml): seeded factors, durations per elementary step,
// request answers at issue time + duration, the worker's task_done, the start_signal,
// resume from own events, and order independence of same-time items.
#include "sim/crusher/crusher.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <set>

namespace hrc::crusher {
namespace {

using nlohmann::json;

std::string ConfigDir() {
  const char* s = std::getenv("HRC_SOURCE_DIR");
  return std::string(s ? s : ".") + "/config";
}

// Posture samples off unless asked for: the tests of the task_done schedule see only it.
Sim MakeSim(double spread = 0.15, uint64_t seed = 1, int64_t posture_period_ns = 0) {
  auto cell = cell::LoadConfigTree(ConfigDir(), "crusher");
  EXPECT_TRUE(cell.ok()) << cell.status().ToString();
  SimConfig c;
  c.config_dir = ConfigDir();
  c.seed = seed;
  c.spread = spread;
  c.posture_period_ns = posture_period_ns;
  return Sim(cell.ok() ? *cell : cell::Description{}, c);
}

json Step(int64_t vtime, json active, json requests = json::array()) {
  return {{"kind", "step"},
          {"vtime", vtime},
          {"active", active},
          {"requests", requests},
          {"finished", false}};
}

// The step in which the worker's region enters instructing_<task>.
json Enter(int64_t vtime, const std::string& task) {
  json j = Step(vtime, {"assembly.human.instructing_" + task, "assembly.robot.waiting"});
  j["taken"] = {{{"edge", 1},
                 {"from", "assembly.human.selecting"},
                 {"to", "assembly.human.instructing_" + task},
                 {"event", "allocation.allocate"}}};
  return j;
}

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kMs = 1'000'000;

TEST(CrusherFactor, IsSeededAndWithinTheSpread) {
  double lo = 2, hi = 0;
  for (int k = 0; k < 200; ++k) {
    double f = Factor(1, "T" + std::to_string(k), "0", 0.15);
    EXPECT_EQ(f, Factor(1, "T" + std::to_string(k), "0", 0.15));
    lo = std::min(lo, f);
    hi = std::max(hi, f);
  }
  EXPECT_GE(lo, 0.85);
  EXPECT_LE(hi, 1.15);
  EXPECT_LT(lo, 0.9);  // it does spread
  EXPECT_GT(hi, 1.1);
  EXPECT_NE(Factor(1, "T1", "0", 0.15), Factor(2, "T1", "0", 0.15));
  EXPECT_NE(Factor(1, "T1", "0", 0.15), Factor(1, "T1", "1", 0.15));
  EXPECT_EQ(Factor(7, "T1", "0", 0.0), 1.0);
}

TEST(CrusherSim, RobotDurationIsTheTaskDividedOverItsSteps) {
  Sim s = MakeSim(0.0);
  // T1: robot 5.2 s over 4 elementary steps.
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(*s.RobotStepNs("T1", k), 1300 * kMs);
  EXPECT_FALSE(s.RobotStepNs("T1", 4).ok());
  EXPECT_FALSE(s.RobotStepNs("T12", 0).ok());  // human only: no robot duration
  EXPECT_EQ(*s.HumanNs("T12"), 6 * kS);
  Sim n = MakeSim(0.15);
  int64_t sum = 0;
  for (size_t k = 0; k < 4; ++k) sum += *n.RobotStepNs("T1", k);
  EXPECT_NE(sum, 5200 * kMs);
  EXPECT_NEAR(static_cast<double>(sum), 5.2e9, 0.15 * 5.2e9);
}

TEST(CrusherSim, FindsTheElementaryStepByKindObjectAndTarget) {
  Sim s = MakeSim();
  EXPECT_EQ(*s.FindStep("T1", "move_to_object", "shaft", ""), 0u);
  EXPECT_EQ(*s.FindStep("T1", "move_to_target", "shaft", "shaft_tray"), 2u);
  EXPECT_EQ(*s.FindStep("T1", "release", "shaft", ""), 3u);
  auto bad = s.FindStep("T1", "grasp", "blade_1", "");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("its steps: move_to_object shaft"), std::string::npos)
      << bad.status().message();
  EXPECT_FALSE(s.FindStep("T99", "grasp", "shaft", "").ok());
}

TEST(CrusherSim, ProposesTheStartSignalAtZero) {
  Sim s = MakeSim();
  ASSERT_EQ(s.NextTime(), 0);
  auto due = s.TakeDue(0);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].kind, Act::Kind::kPropose);
  EXPECT_EQ(due[0].event_type, "operator_command");
  EXPECT_EQ(due[0].payload["name"], "start_signal");
  EXPECT_FALSE(s.NextTime().has_value());
}

TEST(CrusherSim, AnswersAMotionAtIssueTimePlusItsDuration) {
  Sim s = MakeSim();
  (void)s.TakeDue(0);
  json req = {{"id", "9.0"},
              {"action", "motion.grasp"},
              {"args", {{"task", "T1"}, {"object", "shaft"}, {"target", ""}}}};
  EXPECT_TRUE(s.Deliver(Step(2 * kS, {"assembly.robot.exec_T1.s1_grasp"}, {req})).empty());
  s.Start(9, 0, "motion.grasp", req["args"], 5 * kS);  // host time later: issue time wins
  const int64_t d = *s.RobotStepNs("T1", 1);
  ASSERT_EQ(s.NextTime(), 2 * kS + d);
  EXPECT_TRUE(s.TakeDue(2 * kS + d - 1).empty());
  auto due = s.TakeDue(2 * kS + d);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].kind, Act::Kind::kComplete);
  EXPECT_EQ(due[0].seq, 9u);
  EXPECT_EQ(due[0].index, 0u);
  EXPECT_EQ(due[0].payload["step"], "s1_grasp");
  EXPECT_EQ(due[0].payload["duration_ms"], d / kMs);
}

TEST(CrusherSim, RefusesARequestItCannotAnswerOneSecondLater) {
  Sim s = MakeSim();
  (void)s.TakeDue(0);
  s.Start(4, 1, "motion.screw", {{"task", "T12"}, {"object", "motor"}, {"target", ""}}, 3 * kS);
  ASSERT_EQ(s.NextTime(), 4 * kS);
  auto due = s.TakeDue(4 * kS);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].kind, Act::Kind::kFail);
  EXPECT_TRUE(due[0].error);
  EXPECT_NE(due[0].payload["error"].get<std::string>().find("4.1 motion.screw"), std::string::npos);
}

TEST(CrusherSim, CancelDropsTheAnswer) {
  Sim s = MakeSim();
  (void)s.TakeDue(0);
  s.Start(9, 0, "motion.release", {{"task", "T1"}, {"object", "shaft"}, {"target", ""}}, 0);
  ASSERT_TRUE(s.NextTime().has_value());
  s.Cancel(9, 0);
  EXPECT_FALSE(s.NextTime().has_value());
}

TEST(CrusherSim, TheWorkerSignalsTaskDoneAfterTheirDuration) {
  Sim s = MakeSim();
  (void)s.TakeDue(0);
  const int64_t t0 = 7 * kS;
  auto acts = s.Deliver(Enter(t0, "T12"));
  ASSERT_EQ(acts.size(), 1u);
  EXPECT_EQ(acts[0].event_type, "observation");
  EXPECT_EQ(acts[0].payload["name"], kInstructedName);
  EXPECT_EQ(acts[0].payload["args"]["task"], "T12");
  EXPECT_EQ(acts[0].payload["args"]["at_ns"], t0);
  const int64_t d = *s.HumanNs("T12");
  EXPECT_EQ(acts[0].payload["args"]["due_ns"], t0 + d);
  // Still instructing in later records: scheduled once.
  EXPECT_TRUE(s.Deliver(Step(t0 + 5, {"assembly.human.instructing_T12"})).empty());
  ASSERT_EQ(s.NextTime(), t0 + d);
  auto due = s.TakeDue(t0 + d);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].event_type, "human_signal");
  EXPECT_EQ(due[0].payload["name"], "task_done");
  EXPECT_EQ(due[0].payload["args"]["task"], "T12");
  EXPECT_FALSE(s.NextTime().has_value());
}

TEST(CrusherSim, ResumeReschedulesWhatIsPendingInOwnEvents) {
  Sim live = MakeSim();
  (void)live.TakeDue(0);
  ASSERT_EQ(live.Deliver(Enter(2 * kS, "T1")).size(), 1u);
  (void)live.Deliver(Step(3 * kS, {"assembly.human.instructing_T1"}));
  const int64_t due = *live.HumanNs("T1") + 2 * kS;

  Sim r = MakeSim();
  json events = json::array({{{"type", "operator_command"},
                              {"vtime", 0},
                              {"name", "start_signal"},
                              {"args", json::object()}},
                             {{"type", "observation"},
                              {"vtime", 2 * kS},
                              {"name", kInstructedName},
                              {"args", {{"task", "T1"}, {"at_ns", 2 * kS}}}}});
  r.Resume(3 * kS, events);
  ASSERT_EQ(r.NextTime(), due);
  EXPECT_EQ(r.TakeDue(due)[0].payload.dump(), live.TakeDue(due)[0].payload.dump());
  // A later record that still shows instructing_T1 does not schedule it twice.
  EXPECT_TRUE(r.Deliver(Step(due - 1, {"assembly.human.instructing_T1"})).empty());
  EXPECT_FALSE(r.NextTime().has_value());

  // A task_done already recorded is not pending; no start_signal recorded: it comes now.
  Sim q = MakeSim();
  events.erase(0);
  events.push_back({{"type", "human_signal"},
                    {"vtime", due},
                    {"name", "task_done"},
                    {"args", {{"task", "T1"}}}});
  q.Resume(due, events);
  ASSERT_EQ(q.NextTime(), due);
  auto acts = q.TakeDue(due);
  ASSERT_EQ(acts.size(), 1u);
  EXPECT_EQ(acts[0].payload["name"], "start_signal");
}

TEST(CrusherSim, ATaskWhoseBeginningWasLostIsTakenFromAnAllocationRequest) {
  // A restart lost crusher.instructed T12 (begun at 7 s); the robot's next allocation
  // request says status_T12 == human, started_T12 == 7000 ms.
  Sim s = MakeSim();
  s.Resume(9 * kS, json::array({{{"type", "operator_command"},
                                 {"vtime", 0},
                                 {"name", "start_signal"},
                                 {"args", json::object()}}}));
  EXPECT_FALSE(s.NextTime().has_value());
  json req = {{"id", "40.0"},
              {"action", "allocation.allocate"},
              {"args",
               {{"agent", "robot"},
                {"now", 9000},
                {"status", {{"status_T1", "done"}, {"status_T12", "human"}}},
                {"started", {{"started_T1", 0}, {"started_T12", 7000}}}}}};
  json rec = {{"kind", "step"}, {"vtime", 9 * kS}, {"requests", {req}}};  // a re-issue
  auto acts = s.Deliver(rec);
  ASSERT_EQ(acts.size(), 2u);
  EXPECT_NE(acts[0].note.find("before a restart that lost"), std::string::npos);
  EXPECT_EQ(acts[1].payload["name"], kInstructedName);
  EXPECT_EQ(acts[1].payload["args"]["at_ns"], 7 * kS);
  ASSERT_EQ(s.NextTime(), 7 * kS + *s.HumanNs("T12"));
  EXPECT_TRUE(s.Deliver(rec).empty());  // once
  EXPECT_TRUE(s.Deliver(Step(9 * kS, {"assembly.human.instructing_T12"})).empty());
}

TEST(CrusherSim, AfterARestartALostBeginningIsNotTakenFromActiveStatesButAtIdle) {
  Sim s = MakeSim();
  s.Resume(9 * kS, json::array({{{"type", "operator_command"},
                                 {"vtime", 0},
                                 {"name", "start_signal"},
                                 {"args", json::object()}}}));
  // A live record that still shows instructing_T12 (entered before the restart) does not
  // say when it began: no guess from it.
  EXPECT_TRUE(
      s.Deliver(Step(12 * kS, {"assembly.human.instructing_T12", "assembly.robot.finished"}))
          .empty());
  EXPECT_FALSE(s.NextTime().has_value());
  // Nothing else will tell: at idle the world begins it rather than hang.
  auto acts = s.Deliver({{"kind", "idle"}, {"vtime", 12 * kS}});
  ASSERT_EQ(acts.size(), 2u);
  EXPECT_EQ(acts[1].payload["name"], kInstructedName);
  EXPECT_EQ(s.NextTime(), 12 * kS + *s.HumanNs("T12"));
}

TEST(CrusherSim, IdleBeforeTheEndIsAnErrorButNotOnAFinishedLog) {
  Sim s = MakeSim();
  s.Resume(90 * kS, json::array({{{"type", "operator_command"},
                                  {"vtime", 0},
                                  {"name", "start_signal"},
                                  {"args", json::object()}}}));
  EXPECT_TRUE(s.Deliver({{"kind", "idle"}, {"vtime", 90 * kS}}).empty());  // nothing live seen
  (void)s.Deliver(Step(91 * kS, {"assembly.human.waiting", "assembly.robot.finished"}));
  auto acts = s.Deliver({{"kind", "idle"}, {"vtime", 91 * kS}});
  ASSERT_EQ(acts.size(), 1u);
  EXPECT_TRUE(acts[0].error);
}

TEST(CrusherSim, SameTimeItemsComeInOneOrderWhateverTheInsertionOrder) {
  Sim a = MakeSim(0.0);
  Sim b = MakeSim(0.0);
  (void)a.TakeDue(0);
  (void)b.TakeDue(0);
  // T2 release and T3 release: robot 3.1/4 and 2.7/4 s; issue them so both end at 10 s.
  const int64_t d2 = *a.RobotStepNs("T2", 3), d3 = *a.RobotStepNs("T3", 3);
  json r2 = {{"task", "T2"}, {"object", "blade_1"}, {"target", ""}};
  json r3 = {{"task", "T3"}, {"object", "spacer_1"}, {"target", ""}};
  a.Start(20, 0, "motion.release", r2, 10 * kS - d2);
  a.Start(30, 0, "motion.release", r3, 10 * kS - d3);
  b.Start(30, 0, "motion.release", r3, 10 * kS - d3);
  b.Start(20, 0, "motion.release", r2, 10 * kS - d2);
  auto x = a.TakeDue(10 * kS), y = b.TakeDue(10 * kS);
  ASSERT_EQ(x.size(), 2u);
  ASSERT_EQ(y.size(), 2u);
  EXPECT_EQ(x[0].seq, 20u);
  EXPECT_EQ(y[0].seq, 20u);
}

TEST(CrusherSim, ANewRunProposesTheStartSignalAgain) {
  Sim s = MakeSim();
  EXPECT_TRUE(s.Deliver(Step(0, {"idle"})).empty());  // the run start, before start_signal
  (void)s.TakeDue(0);
  (void)s.Deliver(Enter(0, "T1"));
  (void)s.Deliver(Step(50 * kS, {"idle"}));  // run.new
  ASSERT_EQ(s.NextTime(), 50 * kS);
  auto acts = s.TakeDue(50 * kS);
  ASSERT_EQ(acts.size(), 1u);  // the old run's task_done is gone
  EXPECT_EQ(acts[0].payload["name"], "start_signal");
}

// Every Act the world has scheduled, in order, until nothing is left.
std::vector<std::pair<int64_t, Act>> Drain(Sim* s) {
  std::vector<std::pair<int64_t, Act>> out;
  while (auto t = s->NextTime()) {
    for (auto& a : s->TakeDue(*t)) out.push_back({*t, std::move(a)});
  }
  return out;
}

// Issue 9, defect 15: a manual task_done (from the socket) ends T12 early and the model
// instructs T13. The world's press for T12, still scheduled, must not end T13: it and
// T12's remaining posture samples are dropped, and T13's press comes at its seeded time.
TEST(CrusherSim, AManualTaskDoneDropsTheStalePressSoTheNextTaskKeepsItsDuration) {
  Sim s = MakeSim(0.15, 1, kS);
  (void)s.TakeDue(0);
  const int64_t t0 = 7 * kS;
  (void)s.Deliver(Enter(t0, "T12"));
  const int64_t d12 = *s.HumanNs("T12");
  const int64_t d13 = *s.HumanNs("T13");
  const int64_t manual = t0 + 2 * kS + 500 * kMs;  // before T12's press
  ASSERT_LT(manual, t0 + d12);
  (void)s.TakeDue(manual);  // T12's samples so far
  json next = Step(manual, {"assembly.human.instructing_T13", "assembly.robot.waiting"});
  next["taken"] = {{{"edge", 1},
                    {"from", "assembly.human.selecting"},
                    {"to", "assembly.human.instructing_T13"},
                    {"event", "allocation.allocate"}}};
  auto acts = s.Deliver(next);
  bool said = false;
  for (const auto& a : acts) said |= a.note.find("T12 was ended") != std::string::npos;
  EXPECT_TRUE(said);
  std::vector<std::pair<int64_t, std::string>> presses;
  for (const auto& [t, a] : Drain(&s)) {
    if (a.event_type == "observation") {
      EXPECT_EQ(a.payload["args"]["task"], "T13") << t;
    }
    if (a.event_type == "human_signal") presses.emplace_back(t, a.payload["args"]["task"]);
  }
  ASSERT_EQ(presses.size(), 1u);
  EXPECT_EQ(presses[0].second, "T13");
  EXPECT_EQ(presses[0].first, manual + d13);
}

TEST(CrusherPosture, AnglesAreSeededAroundTheProfileWithinTheNoise) {
  for (int k = 0; k < 50; ++k) {
    const int a = PostureAngle(1, "T5", k, "trunk", 20, 3);
    EXPECT_EQ(a, PostureAngle(1, "T5", k, "trunk", 20, 3));
    EXPECT_GE(a, 17);
    EXPECT_LE(a, 23);
  }
  std::set<int> seen;
  for (int k = 0; k < 50; ++k) seen.insert(PostureAngle(1, "T5", k, "neck", 25, 3));
  EXPECT_GE(seen.size(), 5u);  // it does vary with the sample index
  EXPECT_EQ(PostureAngle(1, "T5", 0, "neck", 25, 0), 25);
  EXPECT_GE(PostureAngle(1, "T5", 0, "wrist_left", 0, 10), 0);  // a magnitude
  bool seed_matters = false;
  for (int k = 0; k < 10; ++k)
    seed_matters |=
        PostureAngle(1, "T5", k, "trunk", 20, 3) != PostureAngle(2, "T5", k, "trunk", 20, 3);
  EXPECT_TRUE(seed_matters);
}

TEST(CrusherPosture, SamplesEveryPeriodFromTheInstructionUntilBeforeTaskDone) {
  Sim s = MakeSim(0.15, 1, kS);
  (void)s.TakeDue(0);
  const int64_t t0 = 7 * kS + 250 * kMs;
  ASSERT_EQ(s.Deliver(Enter(t0, "T12")).size(), 1u);  // crusher.instructed
  const int64_t d = *s.HumanNs("T12");
  auto acts = Drain(&s);
  ASSERT_FALSE(acts.empty());
  const auto& last = acts.back();
  EXPECT_EQ(last.second.payload["name"], kTaskDone);
  EXPECT_EQ(last.first, t0 + d);
  const cell::TaskSpec* spec = s.cell().FindTask("T12");
  ASSERT_NE(spec, nullptr);
  int64_t k = 0;
  for (size_t i = 0; i + 1 < acts.size(); ++i, ++k) {
    const Act& a = acts[i].second;
    ASSERT_EQ(a.event_type, "observation");
    ASSERT_EQ(a.payload["name"], kPostureName);
    EXPECT_EQ(acts[i].first, t0 + k * kS) << i;
    const json& args = a.payload["args"];
    EXPECT_EQ(args["task"], "T12");
    EXPECT_EQ(args["sample"], k);
    for (const char* j : kJoints) {
      ASSERT_TRUE(args[j].is_number_integer()) << j;
      EXPECT_NEAR(args[j].get<int>(), spec->posture.at(j), 3.5) << j;
      EXPECT_EQ(args[j].get<int>(), PostureAngle(1, "T12", k, j, spec->posture.at(j), 3.0)) << j;
    }
  }
  // ceil(d / 1 s) samples: the last one before task_done, none at or after it.
  EXPECT_EQ(k, (d + kS - 1) / kS);
  EXPECT_LT(t0 + (k - 1) * kS, t0 + d);

  Sim off = MakeSim(0.15, 1, 0);  // posture_period 0: only task_done
  (void)off.TakeDue(0);
  (void)off.Deliver(Enter(t0, "T12"));
  auto only = Drain(&off);
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].second.payload["name"], kTaskDone);
}

TEST(CrusherPosture, ResumeSchedulesTheRemainingSamplesAsAnUninterruptedRun) {
  const int64_t t0 = 2 * kS;
  Sim live = MakeSim(0.15, 1, 500 * kMs);
  (void)live.TakeDue(0);
  (void)live.Deliver(Enter(t0, "T1"));
  auto want = Drain(&live);
  ASSERT_GE(want.size(), 6u);  // T1 takes about 5 s: about 10 samples and task_done

  // Killed after samples 0..2 were recorded, and sample 3 (due before the restart) was
  // lost: the restart at last_vtime proposes 3 at once and the rest at their times.
  json events = json::array({{{"type", "operator_command"},
                              {"vtime", 0},
                              {"name", "start_signal"},
                              {"args", json::object()}},
                             {{"type", "observation"},
                              {"vtime", t0},
                              {"name", kInstructedName},
                              {"args", {{"task", "T1"}, {"at_ns", t0}}}}});
  for (size_t i = 0; i < 3; ++i) {
    events.push_back({{"type", "observation"},
                      {"vtime", want[i].first},
                      {"name", kPostureName},
                      {"args", want[i].second.payload["args"]}});
  }
  Sim r = MakeSim(0.15, 1, 500 * kMs);
  const int64_t restart = want[3].first + 100 * kMs;
  r.Resume(restart, events);
  auto got = Drain(&r);
  ASSERT_EQ(got.size(), want.size() - 3);
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].first, want[i + 3].first) << i;  // sample 3 at its time, due at once
    EXPECT_EQ(got[i].second.payload.dump(), want[i + 3].second.payload.dump()) << i;
  }
  // A finished task gets no samples after a restart.
  events.push_back({{"type", "human_signal"},
                    {"vtime", want.back().first},
                    {"name", "task_done"},
                    {"args", {{"task", "T1"}}}});
  Sim q = MakeSim(0.15, 1, 500 * kMs);
  q.Resume(want.back().first, events);
  EXPECT_FALSE(q.NextTime().has_value());
}

TEST(CrusherConfig, ResolvesConfigDirAgainstTheCellFileAndChecksFields) {
  auto c = ParseSimConfig(
      {{"cell_dir", "/x/config/cells"}, {"config_dir", ".."}, {"seed", 3}, {"spread", 0.2}});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->config_dir, "/x/config");
  EXPECT_EQ(c->cell, "crusher");
  EXPECT_EQ(c->seed, 3u);
  EXPECT_EQ(c->spread, 0.2);
  EXPECT_FALSE(ParseSimConfig({{"spread", 2.0}}).ok());
  EXPECT_FALSE(ParseSimConfig({{"seed", -1}}).ok());
  EXPECT_FALSE(ParseSimConfig({{"sead", 1}}).ok());
  EXPECT_FALSE(ParseSimConfig({{"config_dir", 5}}).ok());
  EXPECT_EQ(c->posture_period_ns, kS);  // default 1 s
  EXPECT_EQ(c->posture_noise_deg, 3.0);
  auto p = ParseSimConfig({{"posture_period", 0.25}, {"posture_noise_deg", 5}});
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->posture_period_ns, 250 * kMs);
  EXPECT_EQ(p->posture_noise_deg, 5.0);
  EXPECT_EQ(ParseSimConfig({{"posture_period", 0}})->posture_period_ns, 0);
  auto bad = ParseSimConfig({{"posture_period", "1s"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("posture_period"), std::string::npos);
  EXPECT_FALSE(ParseSimConfig({{"posture_period", 0.0001}}).ok());
  EXPECT_FALSE(ParseSimConfig({{"posture_noise_deg", -1}}).ok());
}

}  // namespace
}  // namespace hrc::crusher
