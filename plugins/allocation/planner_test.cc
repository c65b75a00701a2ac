// plugins/allocation/planner_test.cc — the dispatcher, the planned policy against
// enumeration and against greedy, the branch-and-bound reference against brute force, the
// lower bound, and determinism of the search.
#include "plugins/allocation/planner.h"

#include <gtest/gtest.h>

#include <functional>

#include "plugins/allocation/exact.h"
#include "plugins/allocation/rng.h"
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
    // A twentieth of the default budget: these instances need far less, and the default's
    // 1.2M placements per decision took 150 s for the 50 under the sanitizers (Debug).
    so.budget.placements = PlannerBudget{}.placements / 20;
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

// The first pass of Improve() written plainly: every move on a copy of the current
// encoding, every candidate dispatched in full (the implementation before the incremental
// dispatcher). Improve() must return exactly its encoding whenever it ends within the
// limit, and never a worse one otherwise.
Encoding ReferenceFirstPass(const Problem& p, const Encoding& start, const PlannerBudget& b,
                            uint64_t seed) {
  Rng rng(seed ^ 0xA5A5A5A55A5A5A5Aull);
  std::vector<int> flexible;
  for (int i = 0; i < p.n; ++i) {
    int c = 0;
    for (double d : p.dur[i]) c += d >= 0;
    if (c >= 2) flexible.push_back(i);
  }
  Encoding best = start, cur = start;
  Schedule best_s = Dispatch(p, best.order, best.assign), cur_s = best_s;
  int since = 0;
  std::vector<int> pos(p.n);
  auto capable_other = [&](int i, int not_a) {
    int cnt = 0;
    for (int a = 0; a < p.m; ++a) cnt += a != not_a && p.dur[i][a] >= 0;
    if (!cnt) return -1;
    int k = static_cast<int>(rng.Below(static_cast<uint32_t>(cnt)));
    for (int a = 0; a < p.m; ++a)
      if (a != not_a && p.dur[i][a] >= 0 && k-- == 0) return a;
    return -1;
  };
  for (int it = 0; it < b.iterations; ++it) {
    Encoding cand = cur;
    const uint32_t move = rng.Below(4);
    bool changed = false;
    if (move == 0 && !flexible.empty()) {
      int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int a = capable_other(i, cand.assign[i]);
      if (a >= 0) cand.assign[i] = a, changed = true;
    } else if (move == 1 && flexible.size() >= 2) {
      int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int j = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int ai = cand.assign[i], aj = cand.assign[j];
      if (i != j && ai != aj && p.dur[i][aj] >= 0 && p.dur[j][ai] >= 0) {
        std::swap(cand.assign[i], cand.assign[j]);
        changed = true;
      }
    } else if (p.n >= 2) {
      for (int k = 0; k < p.n; ++k) pos[cand.order[k]] = k;
      int i = cand.order[rng.Below(static_cast<uint32_t>(p.n))];
      if (move == 3 && !flexible.empty()) {
        i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int a = capable_other(i, cand.assign[i]);
        if (a >= 0) cand.assign[i] = a, changed = true;
      }
      const int k = pos[i];
      int lo = 0, hi = p.n - 1;
      for (int q : p.preds[i]) lo = std::max(lo, pos[q] + 1);
      for (int s : p.succs[i]) hi = std::min(hi, pos[s] - 1);
      if (hi > lo) {
        int to = lo + static_cast<int>(rng.Below(static_cast<uint32_t>(hi - lo + 1)));
        if (to != k) {
          cand.order.erase(cand.order.begin() + k);
          cand.order.insert(cand.order.begin() + to, i);
          changed = true;
        }
      }
    }
    if (!changed) continue;
    Schedule s = Dispatch(p, cand.order, cand.assign);
    if (!cur_s.Better(s)) {
      cur = std::move(cand);
      cur_s = s;
    }
    if (cur_s.Better(best_s)) {
      best = cur;
      best_s = cur_s;
      since = 0;
    } else if (++since >= b.kick_after && !flexible.empty()) {
      cur = best;
      for (int k = 0; k < b.kick_size; ++k) {
        int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int a = capable_other(i, cur.assign[i]);
        if (a >= 0) cur.assign[i] = a;
      }
      cur_s = Dispatch(p, cur.order, cur.assign);
      since = 0;
    }
  }
  return best;
}

TEST(Planned, IncrementalSearchEqualsTheFullDispatchSearch) {
  int same = 0, second_pass = 0;
  for (int n : {10, 30, 60}) {
    for (double density : {0.1, 0.6}) {
      for (double limit : {1e9, 0.2}) {
        for (uint64_t seed = 1; seed <= 3; ++seed) {
          GeneratorParams g;
          g.tasks = n;
          g.density = density;
          g.robot_incapable_share = 0.3;
          g.seed = seed;
          g.workload.limit = limit;
          Instance inst = Generate(g);
          Problem p = ProblemFromInstance(inst);
          PlannerBudget b;
          b.iterations = 1500;
          const Encoding start = ListSchedule(p);
          Encoding ref = ReferenceFirstPass(p, start, b, seed);
          Encoding got = Improve(p, start, b, seed);
          Schedule rs = Dispatch(p, ref.order, ref.assign);
          Schedule gs = Dispatch(p, got.order, got.assign);
          if (rs.violation <= 0) {
            EXPECT_EQ(got.order, ref.order) << inst.name;
            EXPECT_EQ(got.assign, ref.assign) << inst.name;
            ++same;
          } else {
            EXPECT_TRUE(NotWorse(gs, rs)) << inst.name;
            ++second_pass;
          }
        }
      }
    }
  }
  EXPECT_GE(same, 18);        // every instance without a limit, and some with one
  EXPECT_GE(second_pass, 1);  // and the second pass was exercised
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
