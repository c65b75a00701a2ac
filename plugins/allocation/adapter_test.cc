// plugins/allocation/adapter_test.cc — the model's short args -> full Request, and the
// Decision -> the asking agent's {decision, task} (adapter.h).
#include "plugins/allocation/adapter.h"

#include <gtest/gtest.h>

#include "plugins/allocation/duration.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

using nlohmann::json;

// A (h 2, panda 3), B (h 4, panda 2), C after A, human only (h 3, E 0.5).
Instance Hand() {
  Instance i = testing::TwoAgents({testing::T("A", 2, 3, {}, 0.3), testing::T("B", 4, 2, {}, 0.2),
                                   testing::T("C", 3, -1, {0}, 0.5)});
  i.agents[1].id = "panda";
  return i;
}

AllocSetup HandSetup(const json& cfg = json::object()) {
  auto s = SetupFromInstance(Hand(), cfg);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return *s;
}

// Short args; each task: {status, by, started, ended}.
json Args(const std::string& agent, int64_t now,
          const std::map<std::string, std::tuple<std::string, std::string, int, int>>& t) {
  json a = {{"agent", agent},
            {"now", now},
            {"status", json::object()},
            {"by", json::object()},
            {"started", json::object()},
            {"ended", json::object()}};
  for (const char* id : {"A", "B", "C"}) {
    auto it = t.find(id);
    auto v = it == t.end() ? std::tuple<std::string, std::string, int, int>{"pending", "none", 0, 0}
                           : it->second;
    a["status"][std::string("status_") + id] = std::get<0>(v);
    a["by"][std::string("by_") + id] = std::get<1>(v);
    a["started"][std::string("started_") + id] = std::get<2>(v);
    a["ended"][std::string("ended_") + id] = std::get<3>(v);
  }
  return a;
}

// Adds the measured-energy groups: per task {esum_uj, esamples}, 0/0 for the others.
json WithEnergy(json a, const std::map<std::string, std::pair<int64_t, int64_t>>& e) {
  a["energy"] = json::object();
  a["samples"] = json::object();
  for (const char* id : {"A", "B", "C"}) {
    auto it = e.find(id);
    a["energy"][std::string("esum_") + id] = it == e.end() ? 0 : it->second.first;
    a["samples"][std::string("esamples_") + id] = it == e.end() ? 0 : it->second.second;
  }
  return a;
}

TEST(Adapter, StartOfTheAssembly) {
  AllocSetup s = HandSetup({{"seed", 7}});
  EXPECT_EQ(s.human_id, "human");
  EXPECT_EQ(s.robot_id, "panda");
  json args = Args("robot", 0, {});
  EXPECT_FALSE(IsFullRequest(args));
  auto r = BuildRequest(s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->seed, 7u * 1000003u);
  ASSERT_EQ(r->tasks.size(), 3u);
  EXPECT_EQ(r->tasks[0].status, TaskStatus::kReady);
  EXPECT_EQ(r->tasks[1].status, TaskStatus::kReady);
  EXPECT_EQ(r->tasks[2].status, TaskStatus::kBlocked);
  EXPECT_EQ(r->tasks[2].after, std::vector<std::string>{"A"});
  EXPECT_FALSE(r->tasks[2].duration[1].has_value());
  EXPECT_TRUE(r->agents[0].available && r->agents[1].available);
  EXPECT_EQ(r->workload_state.elapsed_s, 0);

  // Greedy: A to the human (2 < 3), B to the Panda.
  auto robot = AllocateShort(s, args);
  ASSERT_TRUE(robot.ok()) << robot.status().ToString();
  EXPECT_EQ((*robot)["decision"], "start");
  EXPECT_EQ((*robot)["task"], "B");
  EXPECT_EQ((*robot)["agent"], "robot");
  EXPECT_EQ((*robot)["policy"], "greedy");
  EXPECT_EQ((*robot)["request"], ToJson(*r));
  EXPECT_EQ((*robot)["answer"], *DecideJson(ToJson(*r)));
  auto human = AllocateShort(s, Args("human", 0, {}));
  ASSERT_TRUE(human.ok());
  EXPECT_EQ((*human)["decision"], "start");
  EXPECT_EQ((*human)["task"], "A");
  // Same instant, same global decision.
  EXPECT_EQ((*human)["answer"], (*robot)["answer"]);
}

TEST(Adapter, RunningTasksDurationsAndWorkloadFromHistory) {
  AllocSetup s = HandSetup({{"e_limit", 0.25}});
  // A done by the human in 2.5 s (expected 2), B running on the Panda since 1 s, now 5 s.
  json args =
      Args("human", 5000, {{"A", {"done", "human", 0, 2500}}, {"B", {"robot", "robot", 1000, 0}}});
  auto r = BuildRequest(s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->now_s, 5.0);
  ASSERT_EQ(r->tasks.size(), 2u);  // B, C
  EXPECT_EQ(r->tasks[0].id, "B");
  EXPECT_EQ(r->tasks[0].status, TaskStatus::kRunning);
  EXPECT_EQ(r->tasks[0].agent, "panda");
  EXPECT_EQ(r->agents[1].running_task, "B");
  EXPECT_FALSE(r->agents[1].available);
  EXPECT_DOUBLE_EQ(r->agents[1].free_at_s, 1.0 + 2.0);
  EXPECT_EQ(r->tasks[1].status, TaskStatus::kReady);
  // The human's factor learnt from A: 0.7 + 0.3 * 2.5 / 2.
  DurationModel dm;
  dm.base[{"A", "human"}] = 2;
  dm.base[{"C", "human"}] = 3;
  auto u = Update(dm, "A", "human", 2.5);
  ASSERT_TRUE(u.ok());
  EXPECT_DOUBLE_EQ(*r->tasks[1].duration[0], *Expected(*u, "C", "human"));
  EXPECT_NE(*r->tasks[1].duration[0], 3.0);
  // Workload: A's energy for 2.5 s from the first start, then rest.
  WorkloadParams wp;
  wp.limit = 0.25;
  WorkloadState ws = Advance(Advance(WorkloadState{}, 0.3, 2.5, wp), 0.0, 2.5, wp);
  EXPECT_DOUBLE_EQ(r->workload_state.elapsed_s, 5.0);
  EXPECT_DOUBLE_EQ(r->workload_state.eq5_integral, ws.eq5_integral);
  EXPECT_DOUBLE_EQ(r->workload_state.excess, ws.excess);
  EXPECT_DOUBLE_EQ(r->workload_state.time_over_eq5_s, ws.time_over_eq5_s);
  auto res = AllocateShort(s, args);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ((*res)["decision"], "start");
  EXPECT_EQ((*res)["task"], "C");
  EXPECT_EQ((*res)["request"]["workload"]["limit"], 0.25);
}

TEST(Adapter, WorkloadCountsTheRunningHumanTaskUpToNow) {
  AllocSetup s = HandSetup();
  json args = Args("robot", 4000, {{"A", {"human", "human", 1000, 0}}});
  auto r = BuildRequest(s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  // Origin is the first start (1 s): 3 s at A's energy.
  WorkloadState ws = Advance(WorkloadState{}, 0.3, 3.0, WorkloadParams{});
  EXPECT_DOUBLE_EQ(r->workload_state.elapsed_s, 3.0);
  EXPECT_DOUBLE_EQ(r->workload_state.eq5_integral, ws.eq5_integral);
  EXPECT_DOUBLE_EQ(r->agents[0].free_at_s, 3.0);
}

// issue 5: a taken task's energy is the mean of its joint-angle samples, not its profile.
TEST(Adapter, MeasuredEnergyReplacesTheProfileOfTakenTasks) {
  AllocSetup s = HandSetup({{"e_limit", 0.25}});
  // A (profile 0.3) done by the human over [0, 2.5 s], two samples of 0.5 and 0.7; C
  // (profile 0.5) running on the human since 3 s with one sample of 0.1; now 5 s.
  json base = Args("robot", 5000,
                   {{"A", {"done", "human", 0, 2500}},
                    {"B", {"done", "robot", 0, 1000}},
                    {"C", {"human", "human", 3000, 0}}});
  json args = WithEnergy(base, {{"A", {1200000, 2}}, {"C", {100000, 1}}});
  auto r = BuildRequest(s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  WorkloadParams wp;
  wp.limit = 0.25;
  WorkloadState want = Advance(Advance(Advance({}, 0.6, 2.5, wp), 0.0, 0.5, wp), 0.1, 2.0, wp);
  EXPECT_DOUBLE_EQ(r->workload_state.eq5_integral, want.eq5_integral);
  EXPECT_DOUBLE_EQ(r->workload_state.excess, want.excess);
  WorkloadState profile = Advance(Advance(Advance({}, 0.3, 2.5, wp), 0.0, 0.5, wp), 0.5, 2.0, wp);
  EXPECT_NE(r->workload_state.eq5_integral, profile.eq5_integral);
  // The running human task carries its measured mean as its expectation.
  ASSERT_EQ(r->tasks.size(), 1u);
  EXPECT_DOUBLE_EQ(r->tasks[0].energy, 0.1);
  // Without the groups (or with no samples) the profile energies are used.
  auto p = BuildRequest(s, base);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_DOUBLE_EQ(p->workload_state.eq5_integral, profile.eq5_integral);
  EXPECT_DOUBLE_EQ(p->tasks[0].energy, 0.5);
  auto z = BuildRequest(s, WithEnergy(base, {}));
  ASSERT_TRUE(z.ok()) << z.status().ToString();
  EXPECT_EQ(ToJson(*z), ToJson(*p));
  // Intervals (the charts read them) carry the same energies.
  auto sa = ParseShortArgs(s, args);
  ASSERT_TRUE(sa.ok());
  auto iv = Intervals(s, *sa);
  ASSERT_EQ(iv.size(), 3u);
  EXPECT_EQ(iv[0].task, "A");
  EXPECT_DOUBLE_EQ(iv[0].energy, 0.6);
  EXPECT_EQ(iv[0].samples, 2);
  EXPECT_EQ(iv[2].task, "C");
  EXPECT_DOUBLE_EQ(iv[2].energy, 0.1);
  // Pending tasks keep the profile as the expectation for the future.
  auto start = BuildRequest(s, WithEnergy(Args("robot", 0, {}), {}));
  ASSERT_TRUE(start.ok());
  EXPECT_DOUBLE_EQ(start->tasks[2].energy, 0.5);
}

TEST(Adapter, EnergyGroupsComeTogetherAndNameTheirFields) {
  AllocSetup s = HandSetup();
  auto err = [&](json a) {
    auto r = BuildRequest(s, a);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().ToString();
  };
  json a = WithEnergy(Args("robot", 0, {}), {});
  a.erase("samples");
  EXPECT_NE(err(a).find("samples: missing"), std::string::npos) << err(a);
  a = WithEnergy(Args("robot", 0, {}), {});
  a["energy"].erase("esum_B");
  EXPECT_NE(err(a).find("energy.esum_B"), std::string::npos);
  a = WithEnergy(Args("robot", 0, {}), {});
  a["samples"]["esamples_A"] = -1;
  EXPECT_NE(err(a).find("samples.esamples_A"), std::string::npos);
  a = WithEnergy(Args("robot", 0, {}), {{"A", {5, 0}}});
  EXPECT_NE(err(a).find("energy.esum_A"), std::string::npos);
  a = WithEnergy(Args("robot", 0, {}), {});
  a["energy"]["esum_T9"] = 0;
  EXPECT_NE(err(a).find("energy.esum_T9"), std::string::npos);
}

// allocation.energy: Eq. 4 of a sample. A task's profile angles give the energy the
// adapter used for it before (the instance's), under the cell's calibration.
TEST(Adapter, EnergyOfPostureIsEq4WithTheCellsCalibration) {
  auto s = SetupFromConfig(
      {{"config_dir", testing::ConfigDir()}, {"cell", "crusher"}, {"e_limit", 0.4}});
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  auto cell = LoadCell(testing::ConfigDir(), "crusher");
  ASSERT_TRUE(cell.ok());
  for (const auto& t : cell->tasks) {
    json args = json::object();
    for (const auto& [joint, rest] : cell->workload.rest_deg) {
      auto a = t.posture.find(joint);
      args[joint] = a == t.posture.end() ? rest : a->second;
    }
    auto e = EnergyOfPosture(s->workload_model, args);
    ASSERT_TRUE(e.ok()) << t.id << ": " << e.status().ToString();
    const InstanceTask* it = nullptr;
    for (const auto& x : s->instance.tasks)
      if (x.id == t.id) it = &x;
    ASSERT_NE(it, nullptr);
    EXPECT_DOUBLE_EQ((*e)["energy"].get<double>(), it->energy) << t.id;
    EXPECT_EQ((*e)["energy_uj"].get<int64_t>(), std::llround(it->energy * 1e6)) << t.id;
    EXPECT_EQ(RerunEnergy(args, *e), *e) << t.id;
  }
  // A hand-checked value: every joint at its REBA edge gives 0.5 (docs/allocation.md).
  json edges = {{"trunk", 60},          {"neck", 20},        {"shoulder_left", 90},
                {"shoulder_right", 90}, {"elbow_left", 100}, {"elbow_right", 100},
                {"wrist_left", 15},     {"wrist_right", 15}};
  auto e = EnergyOfPosture(s->workload_model, edges);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_NEAR((*e)["energy"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ((*e)["energy_uj"], 500000);
  // An altered recorded result is caught by the re-run.
  json altered = *e;
  altered["energy_uj"] = 500001;
  EXPECT_NE(RerunEnergy(edges, altered), altered);
  EXPECT_TRUE(RerunEnergy(edges, json{{"energy_uj", 1}}).contains("error"));
  // Bad args name the field.
  auto msg = [&](json a) {
    auto r = EnergyOfPosture(s->workload_model, a);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().ToString();
  };
  json a = edges;
  a.erase("neck");
  EXPECT_NE(msg(a).find("field 'neck': missing"), std::string::npos) << msg(a);
  a = edges;
  a["elbow_left"] = "bent";
  EXPECT_NE(msg(a).find("field 'elbow_left'"), std::string::npos) << msg(a);
  a = edges;
  a["knee"] = 10;
  EXPECT_NE(msg(a).find("field 'knee'"), std::string::npos) << msg(a);
  a = edges;
  a["trunk"] = 1000;
  EXPECT_NE(msg(a).find("field 'trunk'"), std::string::npos) << msg(a);
  EXPECT_FALSE(EnergyOfPosture(s->workload_model, json::array()).ok());
}

TEST(Adapter, DurationUpdatesInCompletionOrder) {
  AllocSetup s = HandSetup();
  // Human did B (ended 8 s) and A (ended 3 s): A's observation first, then B's.
  json args = Args("robot", 9000,
                   {{"A", {"done", "human", 0, 3000}}, {"B", {"done", "human", 3000, 8000}}});
  auto r = BuildRequest(s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  DurationModel dm;
  dm.base[{"A", "human"}] = 2;
  dm.base[{"B", "human"}] = 4;
  dm.base[{"C", "human"}] = 3;
  DurationModel ab = *Update(*Update(dm, "A", "human", 3.0), "B", "human", 5.0);
  DurationModel ba = *Update(*Update(dm, "B", "human", 5.0), "A", "human", 3.0);
  ASSERT_EQ(r->tasks.size(), 1u);
  EXPECT_DOUBLE_EQ(*r->tasks[0].duration[0], *Expected(ab, "C", "human"));
  EXPECT_NE(*Expected(ab, "C", "human"), *Expected(ba, "C", "human"));
  // learn_durations: false keeps the config's.
  AllocSetup fixed = HandSetup({{"learn_durations", false}});
  EXPECT_DOUBLE_EQ(*BuildRequest(fixed, args)->tasks[0].duration[0], 3.0);
}

// Part of issue 5's "duration updates, each update an event": the completing agent's next
// result records the update its completion made, once; nobody else's does.
TEST(Adapter, DurationUpdateInTheCompletingAgentsResultAtItsCompletion) {
  AllocSetup s = HandSetup();
  DurationModel dm;
  dm.base[{"A", "human"}] = 2;
  dm.base[{"A", "panda"}] = 3;
  dm.base[{"B", "human"}] = 4;
  dm.base[{"B", "panda"}] = 2;
  dm.base[{"C", "human"}] = 3;
  // The human finished A at 2.5 s (expected 2) and asks at that instant.
  json h = Args("human", 2500, {{"A", {"done", "human", 0, 2500}}});
  auto res = AllocateShort(s, h);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  ASSERT_TRUE(res->contains("duration_update")) << res->dump();
  const json& u = (*res)["duration_update"];
  DurationModel after = *Update(dm, "A", "human", 2.5);
  EXPECT_EQ(u["task"], "A");
  EXPECT_EQ(u["agent"], "human");
  EXPECT_DOUBLE_EQ(u["observed_s"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(u["expected_before_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(u["expected_after_s"].get<double>(), *Expected(after, "A", "human"));
  EXPECT_DOUBLE_EQ(u["factor_after"].get<double>(), after.factor.at("human"));
  EXPECT_EQ(RerunAllocate(h, *res), *res);
  // The robot asking at the same instant, or the human later: no update of theirs.
  EXPECT_FALSE(AllocateShort(s, Args("robot", 2500, {{"A", {"done", "human", 0, 2500}}}))
                   ->contains("duration_update"));
  EXPECT_FALSE(AllocateShort(s, Args("human", 2600, {{"A", {"done", "human", 0, 2500}}}))
                   ->contains("duration_update"));
  EXPECT_FALSE(
      AllocateShort(HandSetup({{"learn_durations", false}}), h)->contains("duration_update"));
  // The robot finished B at 3 s after the human's A: its update comes after A's, as in
  // BuildRequest (the robot's factor starts at 1, the human's A is already in the model).
  json r = Args("robot", 3000,
                {{"A", {"done", "human", 0, 2500}}, {"B", {"done", "robot", 1000, 3000}}});
  auto rr = AllocateShort(s, r);
  ASSERT_TRUE(rr.ok()) << rr.status().ToString();
  ASSERT_TRUE(rr->contains("duration_update"));
  const json& v = (*rr)["duration_update"];
  DurationModel both = *Update(after, "B", "panda", 2.0);
  EXPECT_EQ(v["task"], "B");
  EXPECT_EQ(v["agent"], "panda");
  EXPECT_DOUBLE_EQ(v["observed_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(v["expected_before_s"].get<double>(), *Expected(after, "B", "panda"));
  EXPECT_DOUBLE_EQ(v["expected_after_s"].get<double>(), *Expected(both, "B", "panda"));
  EXPECT_EQ(RerunAllocate(r, *rr), *rr);
  // An altered recorded update is caught by the re-run; a mangled one gives an error.
  json altered = *rr;
  altered["duration_update"]["expected_after_s"] = 9.0;
  EXPECT_NE(RerunAllocate(r, altered)["duration_update"], altered["duration_update"]);
  json mangled = *rr;
  mangled["duration_update"].erase("inputs");
  EXPECT_TRUE(RerunAllocate(r, mangled)["duration_update"].contains("error"));
  // LearnDurations lists both updates in completion order.
  auto sa = ParseShortArgs(s, r);
  ASSERT_TRUE(sa.ok());
  std::vector<DurationUpdate> ups;
  ASSERT_TRUE(LearnDurations(s, *sa, &ups).ok());
  ASSERT_EQ(ups.size(), 2u);
  EXPECT_EQ(ups[0].task, "A");
  EXPECT_EQ(ups[1].task, "B");
}

TEST(Adapter, WaitAndNone) {
  AllocSetup s = HandSetup();
  // Only C is left, human only, the human free: the human starts it, the robot waits.
  json a =
      Args("robot", 6000, {{"A", {"done", "human", 0, 2000}}, {"B", {"done", "robot", 0, 2000}}});
  auto robot = AllocateShort(s, a);
  ASSERT_TRUE(robot.ok()) << robot.status().ToString();
  EXPECT_EQ((*robot)["decision"], "wait");
  EXPECT_FALSE(robot->contains("task"));
  a["agent"] = "human";
  EXPECT_EQ((*AllocateShort(s, a))["task"], "C");
  // C running: nothing left that anyone could start.
  json b = Args("robot", 7000,
                {{"A", {"done", "human", 0, 2000}},
                 {"B", {"done", "robot", 0, 2000}},
                 {"C", {"human", "human", 6000, 0}}});
  EXPECT_EQ((*AllocateShort(s, b))["decision"], "none");
  // Everything done.
  json c = Args("human", 9000,
                {{"A", {"done", "human", 0, 2000}},
                 {"B", {"done", "robot", 0, 2000}},
                 {"C", {"done", "human", 6000, 9000}}});
  auto done = AllocateShort(s, c);
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ((*done)["decision"], "none");
  EXPECT_TRUE((*done)["request"]["tasks"].empty());
}

TEST(Adapter, SeedMixesConfigSeedAndNow) {
  AllocSetup s = HandSetup({{"policy", "planned"},
                            {"seed", 3},
                            {"budget", {{"iterations", 50}}},
                            {"carry_incumbent", false}});  // the request searches itself
  auto r1 = BuildRequest(s, Args("robot", 1000, {{"A", {"human", "human", 1000, 0}}}));
  auto r2 = BuildRequest(s, Args("human", 1000, {{"A", {"human", "human", 1000, 0}}}));
  auto r3 = BuildRequest(s, Args("robot", 2000, {{"A", {"human", "human", 1000, 0}}}));
  ASSERT_TRUE(r1.ok() && r2.ok() && r3.ok());
  EXPECT_EQ(r1->seed, r2->seed);
  EXPECT_NE(r1->seed, r3->seed);
  EXPECT_EQ(r1->policy, Policy::kPlanned);
  EXPECT_EQ(r1->budget.iterations, 50);
  EXPECT_EQ(ToJson(*r1), ToJson(*r2));
}

TEST(Adapter, BadArgsNameTheField) {
  AllocSetup s = HandSetup();
  auto err = [&](json a) {
    auto r = AllocateShort(s, a);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().ToString();
  };
  json a = Args("robot", 0, {});
  a.erase("now");
  EXPECT_NE(err(a).find("now"), std::string::npos);
  a = Args("robot", 0, {});
  a["agent"] = "panda";
  EXPECT_NE(err(a).find("agent"), std::string::npos);
  a = Args("robot", 0, {});
  a["status"]["status_T9"] = "pending";
  EXPECT_NE(err(a).find("status.status_T9"), std::string::npos);
  a = Args("robot", 0, {});
  a["status"].erase("status_B");
  EXPECT_NE(err(a).find("status.status_B"), std::string::npos);
  a = Args("robot", 0, {});
  a.erase("ended");
  EXPECT_NE(err(a).find("ended"), std::string::npos);
  a = Args("robot", 3000, {{"A", {"human", "robot", 0, 0}}});
  EXPECT_NE(err(a).find("by.by_A"), std::string::npos);
  a = Args("robot", 3000, {{"C", {"robot", "robot", 0, 0}}});  // C is human only and blocked
  EXPECT_NE(err(a).find("status_C"), std::string::npos);
  a = Args("robot", 3000, {{"A", {"human", "human", 0, 0}}, {"B", {"human", "human", 0, 0}}});
  EXPECT_NE(err(a).find("already runs"), std::string::npos);
  a = Args("robot", 3000, {{"A", {"human", "human", 4000, 0}}});
  EXPECT_NE(err(a).find("started.started_A"), std::string::npos);
  // No config: only the full form works.
  auto none = Allocate(nullptr, Args("robot", 0, {}));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().ToString().find("config section"), std::string::npos);
}

TEST(Adapter, FullFormStillWorks) {
  json full = ToJson(testing::StartRequest(Hand(), Policy::kGreedy));
  EXPECT_TRUE(IsFullRequest(full));
  auto d = Allocate(nullptr, full);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(*d, *DecideJson(full));
  EXPECT_FALSE(d->contains("decision"));
}

TEST(Adapter, ConfigErrorsNameTheField) {
  auto msg = [](const json& c) {
    auto s = SetupFromInstance(Hand(), c);
    EXPECT_FALSE(s.ok());
    return s.ok() ? std::string() : s.status().ToString();
  };
  EXPECT_NE(msg({{"policy", "gredy"}}).find("'policy'"), std::string::npos);
  EXPECT_NE(msg({{"e_limt", 0.3}}).find("'e_limt'"), std::string::npos);
  EXPECT_NE(msg({{"seed", -1}}).find("'seed'"), std::string::npos);
  EXPECT_NE(msg({{"budget", {{"iterations", -5}}}}).find("budget.iterations"), std::string::npos);
  EXPECT_NE(msg({{"recovery_rate", "fast"}}).find("'recovery_rate'"), std::string::npos);
  auto nocell = SetupFromConfig({{"config_dir", testing::ConfigDir()}});
  ASSERT_FALSE(nocell.ok());
  EXPECT_NE(nocell.status().ToString().find("'cell'"), std::string::npos);
  auto missing = SetupFromConfig({{"config_dir", testing::ConfigDir()}, {"cell", "nosuch"}});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().ToString().find("nosuch"), std::string::npos)
      << missing.status().ToString();
  EXPECT_NE(missing.status().ToString().find("config_dir"), std::string::npos);
}

TEST(Adapter, CrusherFromConfigSection) {
  // As the daemon passes it: config_dir relative to cell_dir.
  auto s = SetupFromConfig({{"cell_dir", testing::ConfigDir() + "/cells"},
                            {"config_dir", ".."},
                            {"cell", "crusher"},
                            {"policy", "greedy"},
                            {"e_limit", 0.4},
                            {"seed", 1}});
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->instance.tasks.size(), 28u);
  EXPECT_EQ(s->human_id, "human");
  EXPECT_EQ(s->robot_id, "panda");
  EXPECT_EQ(s->instance.workload.limit, 0.4);
  json args = {{"agent", "robot"},          {"now", 0},
               {"status", json::object()},  {"by", json::object()},
               {"started", json::object()}, {"ended", json::object()}};
  for (const auto& t : s->instance.tasks) {
    args["status"]["status_" + t.id] = "pending";
    args["by"]["by_" + t.id] = "none";
    args["started"]["started_" + t.id] = 0;
    args["ended"]["ended_" + t.id] = 0;
  }
  auto r = AllocateShort(*s, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ((*r)["decision"], "start");
  EXPECT_EQ((*r)["request"]["tasks"].size(), 28u);
}

TEST(Adapter, RerunReproducesTheResultAndCatchesAnAlteredAnswer) {
  AllocSetup s = HandSetup({{"policy", "planned"}, {"budget", {{"iterations", 100}}}});
  json args =
      Args("human", 5000, {{"A", {"done", "human", 0, 2500}}, {"B", {"robot", "robot", 1000, 0}}});
  auto res = AllocateShort(s, args);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(RerunAllocate(args, *res), *res);
  json altered = *res;
  altered["answer"]["reason"]["policy"] = "greedy";
  EXPECT_NE(RerunAllocate(args, altered), altered);
  json wrong_task = *res;
  wrong_task["task"] = "B";
  EXPECT_NE(RerunAllocate(args, wrong_task), wrong_task);
  json full = ToJson(testing::StartRequest(Hand(), Policy::kSequential));
  EXPECT_EQ(RerunAllocate(full, *DecideJson(full)), *DecideJson(full));
  json broken = *res;
  broken["request"]["version"] = 2;
  EXPECT_TRUE(RerunAllocate(args, broken).contains("error"));
}

TEST(Adapter, IntegrateWorkloadCurve) {
  std::vector<TaskInterval> iv = {{"A", "human", 1.0, 3.0, true, 0.5},
                                  {"B", "panda", 1.0, 2.0, true, 0.9},
                                  {"C", "human", 3.0, 4.0, false, 0.2}};
  std::vector<WorkloadPoint> curve;
  WorkloadParams p;
  WorkloadState ws = IntegrateWorkload(iv, "human", 0.0, 6.0, p, &curve);
  WorkloadState want =
      Advance(Advance(Advance(Advance({}, 0, 1, p), 0.5, 2, p), 0.2, 1, p), 0, 2, p);
  EXPECT_DOUBLE_EQ(ws.eq5_integral, want.eq5_integral);
  ASSERT_GE(curve.size(), 4u);
  EXPECT_EQ(curve.front().t_s, 0);
  EXPECT_EQ(curve.back().t_s, 6.0);
  EXPECT_EQ(curve[1].t_s, 1.0);
  EXPECT_EQ(curve[1].energy, 0.5);
  EXPECT_EQ(curve[2].t_s, 3.0);
  EXPECT_EQ(curve[2].energy, 0.2);
}

}  // namespace
}  // namespace hrc::alloc
