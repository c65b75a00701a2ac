// plugins/allocation/incumbent_test.cc — the planned policy's incumbent plan in the short
// form (adapter.h, IncumbentFor; docs/allocation.md, "The incumbent plan") and the
// search's placement budget (decide.h, PlannerBudget).
//
// Drive() plays the crusher model's loop on the short args, as hrcd does: at every instant
// each idle agent asks (the second after the first's start), a start takes the task, time
// moves to the next expected completion. With learn_durations off the requests' durations
// are the instance's, so a plan's predicted makespan is what executing it gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "plugins/allocation/adapter.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

using nlohmann::json;

struct Task {
  std::string status = "pending", by = "none";
  int64_t started = 0, ended = 0;
};

json ArgsOf(const AllocSetup& s, const std::string& agent, int64_t now,
            const std::vector<Task>& ts) {
  json a = {{"agent", agent},
            {"now", now},
            {"status", json::object()},
            {"by", json::object()},
            {"started", json::object()},
            {"ended", json::object()}};
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const std::string& id = s.instance.tasks[i].id;
    a["status"]["status_" + id] = ts[i].status;
    a["by"]["by_" + id] = ts[i].by;
    a["started"]["started_" + id] = ts[i].started;
    a["ended"]["ended_" + id] = ts[i].ended;
  }
  return a;
}

struct Drive {
  double makespan_s = 0;
  std::vector<json> results;  // every allocate result, in order
  std::vector<json> args;     // the args of each
};

Drive DriveShort(const AllocSetup& s) {
  Drive out;
  const Instance& inst = s.instance;
  std::vector<Task> ts(inst.tasks.size());
  auto agent_index = [&](const std::string& model_agent) {
    const std::string& id = model_agent == "human" ? s.human_id : s.robot_id;
    for (std::size_t k = 0; k < inst.agents.size(); ++k)
      if (inst.agents[k].id == id) return k;
    return std::size_t{0};
  };
  int64_t now = 0;
  for (int guard = 0; guard < 1000; ++guard) {
    for (const char* agent : {"human", "robot"}) {
      bool busy = false;
      for (const auto& t : ts) busy = busy || t.status == agent;
      if (busy) continue;
      out.args.push_back(ArgsOf(s, agent, now, ts));
      auto r = AllocateShort(s, out.args.back());
      EXPECT_TRUE(r.ok()) << r.status().ToString();
      if (!r.ok()) return out;
      out.results.push_back(*r);
      if ((*r)["decision"] != "start") continue;
      for (std::size_t i = 0; i < ts.size(); ++i)
        if (inst.tasks[i].id == (*r)["task"]) ts[i] = {agent, agent, now, 0};
    }
    int64_t next = INT64_MAX;
    for (std::size_t i = 0; i < ts.size(); ++i)
      if (ts[i].status == "human" || ts[i].status == "robot") {
        const double d = *inst.tasks[i].duration[agent_index(ts[i].status)];
        next = std::min<int64_t>(next, ts[i].started + std::llround(d * 1000));
      }
    if (next == INT64_MAX) break;  // nothing runs: done (or stuck, which the test sees)
    now = next;
    for (std::size_t i = 0; i < ts.size(); ++i)
      if ((ts[i].status == "human" || ts[i].status == "robot") &&
          ts[i].started + std::llround(*inst.tasks[i].duration[agent_index(ts[i].status)] * 1000) ==
              now) {
        ts[i].status = "done";
        ts[i].ended = now;
      }
  }
  for (const auto& t : ts) {
    EXPECT_EQ(t.status, "done");
    out.makespan_s = std::max(out.makespan_s, static_cast<double>(t.ended) / 1000.0);
  }
  return out;
}

AllocSetup CrusherPlanned(double limit, json budget, bool carry) {
  auto s = SetupFromConfig({{"config_dir", testing::ConfigDir()},
                            {"cell", "crusher"},
                            {"policy", "planned"},
                            {"e_limit", limit},
                            {"learn_durations", false},
                            {"carry_incumbent", carry},
                            {"budget", budget}});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return *s;
}

// The plan carried: in a run that executes the plans exactly, no decision plans worse than
// the plan before it, (violation, makespan) lexicographically — every decision's request
// carries the plan of its instant's search, made from the previous instant's. With
// carry_incumbent off (each request searches from scratch, as before) the same budget
// loses the plan somewhere in this run: a later plan is longer (checked, so the test
// fails without the incumbent).
TEST(Incumbent, NoDecisionPlansWorseThanThePlanBefore) {
  const json budget = {{"iterations", 150}, {"placements", 0}};
  for (bool carry : {true, false}) {
    AllocSetup s = CrusherPlanned(0.4, budget, carry);
    Drive d = DriveShort(s);
    ASSERT_GE(d.results.size(), 3u);
    const json& first = d.results[0];
    const double planned0 = first["answer"]["predicted_makespan_s"].get<double>();
    double worst_rise = 0, best_mk = planned0, best_v = 1e300;
    for (const auto& r : d.results) {
      bool open = false;  // a plan of nothing (all running) predicts `now`: skip
      for (const auto& t : r["request"]["tasks"]) open = open || t["status"] != "running";
      if (!open) continue;
      const double mk = r["answer"]["predicted_makespan_s"].get<double>();
      const double v = r["answer"]["reason"]["plan_violation"].get<double>();
      if (carry) {
        ASSERT_TRUE(r["request"].contains("incumbent")) << r["request"]["now_s"];
        EXPECT_EQ(r["request"]["budget"]["iterations"], 0);  // the chain searched
        ASSERT_TRUE(r.contains("plan_search"));
        EXPECT_EQ(r["plan_search"]["at_s"], r["request"]["now_s"]);
        EXPECT_EQ(r["plan_search"]["iterations"], 150);
        EXPECT_TRUE(v < best_v - 1e-9 || (v <= best_v + 1e-9 && mk <= best_mk + 1e-6))
            << "at " << r["request"]["now_s"] << ": (" << v << ", " << mk << ") after (" << best_v
            << ", " << best_mk << ")";
      } else {
        EXPECT_FALSE(r["request"].contains("incumbent"));
        EXPECT_FALSE(r.contains("plan_search"));
      }
      if (v < best_v - 1e-9 || mk < best_mk) worst_rise = std::max(worst_rise, 0.0);
      worst_rise = std::max(worst_rise, mk - best_mk);
      best_v = std::min(best_v, v);
      best_mk = std::min(best_mk, mk);
    }
    if (carry) {
      EXPECT_LE(d.makespan_s, planned0 + 1e-3);
    } else {
      EXPECT_GT(worst_rise, 0.1) << "from scratch at this budget a later plan is expected to be "
                                    "longer; pick another budget for this test";
    }
  }
}

// Same args, same request and answer: on a fresh setup (the chain recomputed from the
// args alone), on the same setup again (from the memo), and on a copy of the setup.
TEST(Incumbent, DeterministicFromTheArgsAlone) {
  const json budget = {{"iterations", 300}, {"placements", 0}};
  AllocSetup warm = CrusherPlanned(0.25, budget, true);
  Drive d = DriveShort(warm);
  ASSERT_GE(d.results.size(), 10u);
  const std::size_t mid = d.results.size() / 2;
  const json& late = d.results[mid];
  ASSERT_TRUE(late["request"].contains("incumbent"));
  ASSERT_TRUE(late.contains("plan_search"));
  // The whole drive again on a fresh setup: every result equal.
  AllocSetup cold = CrusherPlanned(0.25, budget, true);
  Drive again = DriveShort(cold);
  ASSERT_EQ(again.results.size(), d.results.size());
  for (std::size_t i = 0; i < d.results.size(); ++i)
    ASSERT_EQ(again.results[i].dump(), d.results[i].dump()) << "result " << i;
  // One request alone on a cold memo: the whole chain from its args.
  AllocSetup lone = CrusherPlanned(0.25, budget, true);
  const json& args = d.args[mid];
  auto r = AllocateShort(lone, args);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->dump(), late.dump());
  EXPECT_GT(lone.memo->computed, 1);  // the chain was made here, not carried in
  // A copy shares the memo: nothing recomputed.
  AllocSetup copy = lone;
  const int64_t before = copy.memo->computed;
  auto r2 = AllocateShort(copy, args);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->dump(), late.dump());
  EXPECT_EQ(copy.memo->computed, before);
}

// Truncate: a task done by tau stays done, one started before tau runs (no samples),
// the rest are pending.
TEST(Incumbent, TruncateIsTheStateBeforeTheStartsAtTau) {
  ShortArgs a;
  a.now_ms = 9000;
  a.tasks = {{"done", "human", 0, 3000, 700, 2},
             {"done", "robot", 0, 5000, 0, 0},
             {"human", "human", 3000, 0, 300, 1},
             {"robot", "robot", 5000, 0, 0, 0},
             {"pending", "none", 0, 0, 0, 0}};
  ShortArgs t = Truncate(a, 5000);
  EXPECT_EQ(t.now_ms, 5000);
  EXPECT_EQ(t.tasks[0].status, "done");
  EXPECT_EQ(t.tasks[0].esum_uj, 700);
  EXPECT_EQ(t.tasks[1].status, "done");
  EXPECT_EQ(t.tasks[2].status, "human");
  EXPECT_EQ(t.tasks[2].esamples, 0);        // its samples came later
  EXPECT_EQ(t.tasks[3].status, "pending");  // started at tau: after the decision there
  EXPECT_EQ(t.tasks[4].status, "pending");
}

// The budget: the reason reports the iterations and placements used; a placement budget
// stops the search within one move of it; without one the iteration count does.
TEST(Budget, HonouredAndReported) {
  Instance inst = Generate({30, 0.3, 1.5, 0.2, 7, {}});
  inst.workload.limit = 10;  // makespan only: one pass
  Request r = testing::StartRequest(inst, Policy::kPlanned, 3);
  r.budget.iterations = 1'000'000;
  r.budget.placements = 200'000;
  auto d = Decide(r);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  const json& why = d->reason;
  const int64_t used = why["placements"].get<int64_t>();
  EXPECT_GE(used, 200'000);
  EXPECT_LE(used, 200'000 + 2 * 30 + 30);  // the last move's eval and undo, and the start
  EXPECT_LT(why["iterations"].get<int>(), 1'000'000);
  EXPECT_GT(why["iterations"].get<int>(), 1000);
  EXPECT_EQ(why["budget"]["placements"], 200'000);
  // Iterations bind when there is no placement budget.
  r.budget.iterations = 500;
  r.budget.placements = 0;
  d = Decide(r);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->reason["iterations"], 500);
  // More placements, a schedule at least as good (same seed, a longer walk).
  r.budget.iterations = 1'000'000;
  r.budget.placements = 50'000;
  auto small = Decide(r);
  r.budget.placements = 2'000'000;
  auto large = Decide(r);
  ASSERT_TRUE(small.ok() && large.ok());
  EXPECT_LE(large->predicted_makespan_s, small->predicted_makespan_s + 1e-9);
  // A recorded request without `placements` (before the budget existed) has no limit.
  json j = ToJson(r);
  j["budget"].erase("placements");
  j["budget"]["iterations"] = 400;
  auto back = RequestFromJson(j);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->budget.placements, 0);
  auto dj = DecideJson(j);
  ASSERT_TRUE(dj.ok());
  EXPECT_EQ((*dj)["reason"]["iterations"], 400);
  j["budget"]["placements"] = -1;
  auto bad = DecideJson(j);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("budget.placements"), std::string::npos);
}

// A planned decision's search uses its whole placement budget at the default and stays a
// pure function of the request: the same request twice, the same answer.
TEST(Budget, SameRequestSameAnswerAtTheDefault) {
  Instance inst = Generate({28, 0.3, 1.5, 0.2, 11, {}});
  Request r = testing::StartRequest(inst, Policy::kPlanned, 5);
  ASSERT_GT(r.budget.placements, 0);
  auto a = DecideJson(ToJson(r));
  auto b = DecideJson(ToJson(r));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->dump(), b->dump());
  EXPECT_GE((*a)["reason"]["placements"].get<int64_t>(), r.budget.placements);
}

}  // namespace
}  // namespace hrc::alloc
