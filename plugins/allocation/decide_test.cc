// plugins/allocation/decide_test.cc — the decision rule on hand-checked cases, request
// validation, and determinism of the JSON answer.
#include "plugins/allocation/decide.h"

#include <gtest/gtest.h>

#include "plugins/allocation/sim.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

using testing::T;
using testing::TwoAgents;

// A: H2 R3;  B: H4 R2;  C (after A): H3, robot incapable;  D (after A, B): H2 R6.
// Greedy by hand (limit never reached, energies 0.1 < 0.4):
//   t=0  ready A, B; both free. A: 2 < 3 -> human. B: only the robot is left -> robot.
//   t=2  A and B finish. Ready C, D. C: only the human is capable -> human (2-5).
//        D: the human is taken, the robot is available and capable -> robot (2-8).
//   makespan 8. Waiting for the human would finish D at 7: that is what `planned` finds.
Instance HandInstance() {
  return TwoAgents({T("A", 2, 3), T("B", 4, 2), T("C", 3, -1, {0}), T("D", 2, 6, {0, 1})});
}

TEST(Greedy, HandCheckedScheduleExactly) {
  SimOptions o;
  o.policy = Policy::kGreedy;
  auto r = Simulate(HandInstance(), o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->bars.size(), 4u);
  struct Want {
    const char *task, *agent;
    double s, e;
  } want[] = {
      {"A", "human", 0, 2}, {"B", "robot", 0, 2}, {"C", "human", 2, 5}, {"D", "robot", 2, 8}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(r->bars[i].task, want[i].task);
    EXPECT_EQ(r->bars[i].agent, want[i].agent) << want[i].task;
    EXPECT_DOUBLE_EQ(r->bars[i].start_s, want[i].s) << want[i].task;
    EXPECT_DOUBLE_EQ(r->bars[i].end_s, want[i].e) << want[i].task;
  }
  EXPECT_DOUBLE_EQ(r->makespan_s, 8);
  EXPECT_DOUBLE_EQ(r->idle_s[0], 3);  // human idle 5-8
  EXPECT_DOUBLE_EQ(r->idle_s[1], 0);
}

TEST(Planned, WaitsForTheBusyAgentWhenItStillFinishesFirst) {
  SimOptions o;
  o.policy = Policy::kPlanned;
  auto r = Simulate(HandInstance(), o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_DOUBLE_EQ(r->makespan_s, 7);
  for (const auto& b : r->bars) {
    if (b.task == "D") {
      EXPECT_EQ(b.agent, "human");
    }
  }
}

TEST(Sequential, OneTaskAtATimeFastestAgent) {
  SimOptions o;
  o.policy = Policy::kSequential;
  auto r = Simulate(HandInstance(), o);
  ASSERT_TRUE(r.ok());
  // A human 2, B robot 2, C human 3, D human 2: 9 s, never two at once.
  EXPECT_DOUBLE_EQ(r->makespan_s, 9);
  EXPECT_DOUBLE_EQ(r->both_busy_share, 0);
}

// One ready task both can do, the human faster (3 vs 5); both agents available.
Request GateRequest(double eq5_integral) {
  Instance inst = TwoAgents({T("X", 3, 5), T("Y", 2, -1)}, 0.4);
  Request r = testing::StartRequest(inst, Policy::kGreedy);
  r.now_s = 10;
  r.workload_state.elapsed_s = 10;
  r.workload_state.eq5_integral = eq5_integral;
  return r;
}

TEST(Greedy, OverTheLimitTheRobotGetsWhatItCanDo) {
  Request r = GateRequest(+0.5);  // W = 0.05 > 0
  auto d = Decide(r);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->starts.size(), 2u);
  EXPECT_EQ(d->starts[0].task, "X");
  EXPECT_EQ(d->starts[0].agent, "robot");
  EXPECT_EQ(d->starts[1].task, "Y");
  EXPECT_EQ(d->starts[1].agent, "human");
  EXPECT_EQ(d->reason["tasks"][0]["rule"], "workload gate");
  EXPECT_EQ(d->reason["tasks"][1]["rule"], "no capable alternative");
  EXPECT_TRUE(d->reason["workload"]["over"].get<bool>());
  EXPECT_DOUBLE_EQ(d->reason["workload"]["W"].get<double>(), 0.05);
}

TEST(Greedy, UnderTheLimitDurationsDecide) {
  Request r = GateRequest(-0.5);  // W < 0
  auto d = Decide(r);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->starts.size(), 1u);  // X to the human (3 < 5); Y then has no free capable agent
  EXPECT_EQ(d->starts[0].task, "X");
  EXPECT_EQ(d->starts[0].agent, "human");
  EXPECT_EQ(d->reason["tasks"][0]["rule"], "lowest expected duration");
  EXPECT_EQ(d->reason["tasks"][1]["rule"], "capable agents busy: wait");
  // And if the robot were faster, the robot.
  r.tasks[0].duration = {std::optional<double>(5), std::optional<double>(3)};
  d = Decide(r);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->starts[0].agent, "robot");
  EXPECT_EQ(d->starts[1].agent, "human");
}

TEST(Request, RoundTripAndDeterminism) {
  Instance inst = HandInstance();
  for (Policy p : {Policy::kGreedy, Policy::kSequential, Policy::kPlanned}) {
    nlohmann::json req = ToJson(testing::StartRequest(inst, p, 42));
    auto back = RequestFromJson(req);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(ToJson(*back).dump(), req.dump());
    auto a = DecideJson(req), b = DecideJson(req);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->dump(), b->dump()) << PolicyName(p);
  }
}

TEST(Request, BadRequestsAreErrorsNotCrashes) {
  nlohmann::json good = ToJson(testing::StartRequest(HandInstance(), Policy::kGreedy));
  ASSERT_TRUE(DecideJson(good).ok());
  auto expect_bad = [&](nlohmann::json j, const char* needle) {
    auto r = DecideJson(j);
    ASSERT_FALSE(r.ok()) << j.dump();
    EXPECT_EQ(r.status().code(), Code::kInvalidArgument);
    EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
  };
  nlohmann::json j = good;
  j["policy"] = "fastest";
  expect_bad(j, "policy");
  j = good;
  j["tasks"][0]["status"] = "done";
  expect_bad(j, "status");
  j = good;
  j["tasks"][0]["status"] = "running";
  j["tasks"][0]["agent"] = "human";
  expect_bad(j, "running");
  j = good;
  j["tasks"][2]["after"] = {"nope"};
  expect_bad(j, "nope");
  j = good;
  j["tasks"][1]["duration_s"]["human"] = -1;
  expect_bad(j, "duration_s.human");
  j = good;
  j["agents"][0]["available"] = "yes";
  expect_bad(j, "available");
  j = good;
  j["budget"]["iterations"] = -5;
  expect_bad(j, "budget.iterations");
  expect_bad(nlohmann::json::array(), "object");
  expect_bad(nlohmann::json(3), "object");
}

TEST(Crusher, HumanOnlyTasksGoToTheHumanUnderEveryPolicy) {
  auto cell = LoadCell(testing::ConfigDir(), "crusher");
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  for (double limit : {0.4, 0.25}) {
    WorkloadParams wp;
    wp.limit = limit;
    auto inst = InstanceFromCell(*cell, wp);
    ASSERT_TRUE(inst.ok()) << inst.status().ToString();
    for (Policy p : {Policy::kGreedy, Policy::kSequential, Policy::kPlanned}) {
      for (uint64_t seed : {1u, 2u}) {
        SimOptions o;
        o.policy = p;
        o.seed = seed;
        o.noise = 0.2;
        o.budget.iterations = 1500;
        auto r = Simulate(*inst, o);
        ASSERT_TRUE(r.ok()) << r.status().ToString();
        ASSERT_EQ(r->bars.size(), 28u);
        for (const auto& b : r->bars) {
          if (cell->FindTask(b.task)->human_only) {
            EXPECT_EQ(b.agent, "human") << b.task << " under " << PolicyName(p);
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace hrc::alloc
