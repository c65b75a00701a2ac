// plugins/allocation/planner_test.cc — the dispatcher, the planned policy against
// enumeration and against greedy, the branch-and-bound reference against brute force, the
// lower bound, and determinism of the search.
#include "plugins/allocation/planner.h"

#include <gtest/gtest.h>

#include <functional>

#include "plugins/allocation/exact.h"
#include "plugins/allocation/sim.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

// Every topological order x every capable assignment, dispatched: the optimum over the
// dispatcher's space, which contains a makespan-optimal schedule (planner.h).
double BruteForce(const Problem& p) {
  double best = 1e300;
  std::vector<int> order, assign(p.n, 0), missing(p.n);
  std::vector<bool> used(p.n, false);
  for (int i = 0; i < p.n; ++i) missing[i] = static_cast<int>(p.preds[i].size());
  std::function<void()> rec = [&]() {
    if (static_cast<int>(order.size()) == p.n) {
      std::function<void(int)> as = [&](int k) {
        if (k == p.n) {
          best = std::min(best, Dispatch(p, order, assign).makespan);
          return;
        }
        for (int a = 0; a < p.m; ++a)
          if (p.dur[k][a] >= 0) {
            assign[k] = a;
            as(k + 1);
          }
      };
      as(0);
      return;
    }
    for (int i = 0; i < p.n; ++i) {
      if (used[i] || missing[i]) continue;
      used[i] = true;
      order.push_back(i);
      for (int s : p.succs[i]) --missing[s];
      rec();
      for (int s : p.succs[i]) ++missing[s];
      order.pop_back();
      used[i] = false;
    }
  };
  rec();
  return best;
}

Instance Small(uint64_t seed, int n, double limit = 10.0) {
  GeneratorParams g;
  g.tasks = n;
  g.seed = seed;
  g.density = 0.1 + 0.1 * static_cast<double>(seed % 4);
  g.robot_slowdown = 1.0 + 0.25 * static_cast<double>(seed % 3);
  g.robot_incapable_share = (seed % 2) ? 0.3 : 0.1;
  g.workload.limit = limit;
  return Generate(g);
}

TEST(Exact, BranchAndBoundMatchesBruteForce) {
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    Instance inst = Small(seed, 4 + static_cast<int>(seed % 3));
    ASSERT_TRUE(Validate(inst).ok());
    Problem p = ProblemFromInstance(inst);
    ExactOptions o;
    o.time_limit_s = 0;
    ExactResult r = SolveExact(p, o);
    ASSERT_TRUE(r.optimal);
    EXPECT_NEAR(r.makespan, BruteForce(p), 1e-9) << inst.name;
    EXPECT_LE(LowerBound(inst), r.makespan + 1e-9) << inst.name;
  }
}

TEST(Planned, ReachesTheEnumerationOptimumOn50SmallInstances) {
  int reached = 0;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    Instance inst = Small(seed, 5 + static_cast<int>(seed % 5));  // 5..9 tasks
    Problem p = ProblemFromInstance(inst);
    ExactOptions o;
    o.time_limit_s = 0;
    ExactResult ex = SolveExact(p, o);
    ASSERT_TRUE(ex.optimal) << inst.name;
    SimOptions so;
    so.policy = Policy::kPlanned;
    so.seed = seed;
    auto sim = Simulate(inst, so);
    ASSERT_TRUE(sim.ok()) << sim.status().ToString();
    EXPECT_NEAR(sim->makespan_s, ex.makespan, 1e-6) << inst.name;
    reached += std::fabs(sim->makespan_s - ex.makespan) <= 1e-6;
  }
  EXPECT_EQ(reached, 50);
}

TEST(Planned, WithTheWorkloadConstraintMatchesTheConstrainedOptimum) {
  // Energies 0.05-0.5 against E_L = 0.3: the worker must rest or hand work over.
  int compared = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    Instance inst = Small(seed, 5 + static_cast<int>(seed % 4), 0.3);
    Problem p = ProblemFromInstance(inst);
    ExactOptions o;
    o.time_limit_s = 0;
    o.workload_constraint = true;
    ExactResult ex = SolveExact(p, o);
    ASSERT_TRUE(ex.optimal);
    if (!ex.feasible) continue;
    Encoding e = Improve(p, ListSchedule(p), PlannerBudget{}, seed);
    Schedule s = Dispatch(p, e.order, e.assign);
    EXPECT_LE(s.violation, 1e-9) << inst.name << ": a feasible schedule exists";
    EXPECT_NEAR(s.makespan, ex.makespan, 1e-6) << inst.name;
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

bool NotWorse(const Schedule& a, const Schedule& b) { return !b.Better(a); }

TEST(Planned, NeverWorseThanGreedyOnBenchmarkFamilies) {
  for (int n : {10, 20, 30}) {
    for (double density : {0.1, 0.3, 0.6}) {
      for (double slow : {1.0, 1.5, 2.5}) {
        for (double share : {0.1, 0.4}) {
          GeneratorParams g;
          g.tasks = n;
          g.density = density;
          g.robot_slowdown = slow;
          g.robot_incapable_share = share;
          g.seed = static_cast<uint64_t>(n * 7 + slow * 3);
          g.workload.limit = 0.3;
          Instance inst = Generate(g);
          Problem p = ProblemFromInstance(inst);
          Encoding ge = GreedyEncoding(p);
          Schedule gs = Dispatch(p, ge.order, ge.assign);
          // The greedy encoding reproduces the greedy policy's run.
          SimOptions so;
          so.policy = Policy::kGreedy;
          auto gsim = Simulate(inst, so);
          ASSERT_TRUE(gsim.ok());
          EXPECT_NEAR(gs.makespan, gsim->makespan_s, 1e-9) << inst.name;
          so.policy = Policy::kPlanned;
          so.budget.iterations = 1000;
          so.record = true;
          auto psim = Simulate(inst, so);
          ASSERT_TRUE(psim.ok()) << psim.status().ToString();
          double predicted = psim->decisions_json[0]["predicted_makespan_s"].get<double>();
          double pviol = psim->decisions_json[0]["reason"]["plan_violation"].get<double>();
          Schedule first;
          first.makespan = predicted;
          first.violation = pviol;
          EXPECT_TRUE(NotWorse(first, gs)) << inst.name;
          // Executing the plan with exact durations realises it; a re-plan may only improve
          // it, lexicographically (violation, makespan).
          Schedule done;
          done.makespan = psim->makespan_s;
          done.violation = psim->excess_violation;
          EXPECT_TRUE(NotWorse(done, first))
              << inst.name << ": realised " << done.violation << "/" << done.makespan << " planned "
              << first.violation << "/" << first.makespan;
          if (gs.violation <= 1e-9 && done.violation <= 1e-9) {
            EXPECT_LE(psim->makespan_s, gsim->makespan_s + 1e-9) << inst.name;
          }
        }
      }
    }
  }
}

TEST(Planned, SearchIsDeterministic) {
  Instance inst = Small(7, 30);
  Problem p = ProblemFromInstance(inst);
  Encoding a = Improve(p, ListSchedule(p), PlannerBudget{}, 99);
  Encoding b = Improve(p, ListSchedule(p), PlannerBudget{}, 99);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.assign, b.assign);
}

TEST(Dispatch, HandCase) {
  // A (H2) then B (R3) after A; C (H1). Order A, C, B with assign H, H, R.
  Instance inst = testing::TwoAgents(
      {testing::T("A", 2, 5), testing::T("B", 9, 3, {0}), testing::T("C", 1, 4)});
  Problem p = ProblemFromInstance(inst);
  Schedule s = Dispatch(p, {0, 2, 1}, {0, 1, 0});
  EXPECT_DOUBLE_EQ(s.start[0], 0);
  EXPECT_DOUBLE_EQ(s.start[2], 2);
  EXPECT_DOUBLE_EQ(s.start[1], 2);
  EXPECT_DOUBLE_EQ(s.makespan, 5);
  EXPECT_DOUBLE_EQ(s.violation, 0);
}

}  // namespace
}  // namespace hrc::alloc
