// plugins/allocation/sim_test.cc — whole-assembly simulation invariants, replay of every
// recorded decision, duration learning, and the charts.
#include "plugins/allocation/sim.h"

#include <gtest/gtest.h>

#include <map>

#include "plugins/allocation/charts.h"
#include "plugins/allocation/duration.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

Instance Crusher(double limit) {
  auto cell = LoadCell(testing::ConfigDir(), "crusher");
  EXPECT_TRUE(cell.ok()) << cell.status().ToString();
  WorkloadParams wp;
  wp.limit = limit;
  return *InstanceFromCell(*cell, wp);
}

TEST(Simulate, ScheduleInvariantsOnTheCrusher) {
  Instance inst = Crusher(0.25);
  std::map<std::string, int> idx;
  for (std::size_t i = 0; i < inst.tasks.size(); ++i) idx[inst.tasks[i].id] = static_cast<int>(i);
  for (Policy p : {Policy::kGreedy, Policy::kSequential, Policy::kPlanned}) {
    SimOptions o;
    o.policy = p;
    o.noise = 0.3;
    o.seed = 5;
    o.learn_durations = true;
    o.budget.iterations = 1500;
    auto r = Simulate(inst, o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    std::map<std::string, GanttBar> bar;
    for (const auto& b : r->bars) EXPECT_TRUE(bar.emplace(b.task, b).second) << "twice: " << b.task;
    ASSERT_EQ(bar.size(), inst.tasks.size());
    for (const auto& [id, b] : bar) {
      const auto& t = inst.tasks[idx[id]];
      int a = b.agent == "human" ? 0 : 1;
      EXPECT_TRUE(t.duration[a].has_value()) << id << " on an incapable agent";
      for (int q : t.preds) EXPECT_LE(bar[inst.tasks[q].id].end_s, b.start_s + 1e-9) << id;
    }
    for (const auto& x : r->bars) {  // one task at a time per agent
      for (const auto& y : r->bars) {
        if (&x != &y && x.agent == y.agent) {
          EXPECT_TRUE(x.end_s <= y.start_s + 1e-9 || y.end_s <= x.start_s + 1e-9)
              << x.task << y.task;
        }
      }
    }
    if (p == Policy::kSequential) {
      EXPECT_DOUBLE_EQ(r->both_busy_share, 0);
    }
    EXPECT_GT(r->makespan_s, 0);
  }
}

TEST(Simulate, EveryRecordedDecisionReplaysBitIdentically) {
  Instance inst = Crusher(0.25);
  for (Policy p : {Policy::kGreedy, Policy::kSequential, Policy::kPlanned}) {
    SimOptions o;
    o.policy = p;
    o.noise = 0.2;
    o.seed = 11;
    o.record = true;
    o.budget.iterations = 1000;
    auto r = Simulate(inst, o);
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->requests.size(), r->decisions_json.size());
    ASSERT_GT(r->requests.size(), 5u);
    for (std::size_t i = 0; i < r->requests.size(); ++i) {
      // Through text, as the log would carry it.
      auto again = DecideJson(nlohmann::json::parse(r->requests[i].dump()));
      ASSERT_TRUE(again.ok());
      EXPECT_EQ(again->dump(), r->decisions_json[i].dump()) << PolicyName(p) << " decision " << i;
    }
    // An altered recorded decision is told apart.
    nlohmann::json altered = r->decisions_json[0];
    altered["starts"][0]["agent"] = altered["starts"][0]["agent"] == "human" ? "panda" : "human";
    EXPECT_NE(DecideJson(r->requests[0])->dump(), altered.dump());
    // Same seed, same run.
    auto r2 = Simulate(inst, o);
    ASSERT_TRUE(r2.ok());
    EXPECT_EQ(r2->makespan_s, r->makespan_s);
  }
}

TEST(Durations, UpdateIsPureAndLearns) {
  DurationModel m;
  m.base[{"T1", "panda"}] = 10;
  m.base[{"T2", "panda"}] = 20;
  auto u = Update(m, "T1", "panda", 15);
  ASSERT_TRUE(u.ok());
  EXPECT_DOUBLE_EQ(*Expected(m, "T1", "panda"), 10);  // the input is unchanged
  // factor = 0.7 * 1 + 0.3 * 1.5 = 1.15; T1: (1 * 11.5 + 1 * 15) / 2; T2: 20 * 1.15.
  EXPECT_DOUBLE_EQ(*Expected(*u, "T1", "panda"), (11.5 + 15) / 2);
  EXPECT_DOUBLE_EQ(*Expected(*u, "T2", "panda"), 23);
  EXPECT_FALSE(Expected(*u, "T1", "human").has_value());
  EXPECT_FALSE(Update(m, "T9", "panda", 1).ok());
  EXPECT_FALSE(Update(m, "T1", "panda", -1).ok());
  auto rt = DurationModelFromJson(ToJson(*u));
  ASSERT_TRUE(rt.ok());
  EXPECT_EQ(ToJson(*rt).dump(), ToJson(*u).dump());
}

TEST(Charts, GanttAndWorkloadSvg) {
  Instance inst = Crusher(0.25);
  SimOptions o;
  auto r = Simulate(inst, o);
  ASSERT_TRUE(r.ok());
  std::string g = GanttSvg(r->agents, r->bars, "crusher, greedy");
  EXPECT_EQ(g.rfind("<svg", 0), 0u);
  std::size_t rects = 0;
  for (std::size_t k = g.find("<rect"); k != std::string::npos; k = g.find("<rect", k + 1)) ++rects;
  EXPECT_EQ(rects, r->bars.size());
  EXPECT_NE(g.find(">human</text>"), std::string::npos);
  EXPECT_NE(g.find(">panda</text>"), std::string::npos);
  EXPECT_NE(g.find(">T28</text>"), std::string::npos);
  std::string w = WorkloadSvg(r->workload, 0.25, "workload", true);
  EXPECT_NE(w.find("limit E_L = 0.25"), std::string::npos);
  EXPECT_NE(w.find("<polyline"), std::string::npos);
  EXPECT_EQ(GanttSvg(r->agents, r->bars, "crusher, greedy"), g);  // deterministic bytes
}

}  // namespace
}  // namespace hrc::alloc
