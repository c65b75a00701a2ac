// plugins/allocation/capability_test.cc — Eqs. 2-3 on hand-computed cases, Table III's
// example, and the crusher's human-only set from config.
#include "plugins/allocation/capability.h"

#include <gtest/gtest.h>

#include <set>

#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

// Table III: a pick-and-place where Agent 1 cannot "move to object" (out of reach) and
// can do everything else; Agent 2 can do all of it.
Cell TableIIICell() {
  Cell c;
  AgentInfo a1;
  a1.id = "agent1";
  a1.kind = AgentKind::kRobot;
  a1.base_position_mm = {0, 0, 0};
  a1.payload_kg = 3;
  a1.precision_mm = 0.1;
  a1.reach_mm = 500;
  a1.force_max_n = 70;
  a1.gripper_types = {"parallel"};
  a1.gripping_force_n = 70;
  AgentInfo a2 = a1;
  a2.id = "agent2";
  a2.kind = AgentKind::kHuman;
  a2.reach_mm = 1000;
  a2.payload_kg = 10;
  a2.gripper_types = {"hand", "parallel"};
  c.agents = {a1, a2};
  ObjectInfo o;
  o.id = "part";
  o.weight_kg = 0.5;
  o.position_mm = {600, 0, 0};  // 600 mm from agent1's base: beyond its 500 mm reach
  o.grasp_types = {"parallel", "hand"};
  c.objects["part"] = o;
  c.locations["fixture"] = {"fixture", {300, 0, 0}};
  TaskSpec t;
  t.id = "PP";
  t.name = "Pick and place object";
  Requirements rp;
  rp.precision_mm = 1.0;
  t.subtasks = {
      {"pick", {{"move_to_object", "part", "", {}}, {"grasp", "part", "", {}}}},
      {"place", {{"move_to_target", "part", "fixture", rp}, {"release", "part", "", {}}}}};
  c.tasks = {t};
  return c;
}

TEST(Capability, TableIIIExample) {
  Cell c = TableIIICell();
  TaskCapability c1 = EvaluateTask(c.tasks[0], c.agents[0], c);
  TaskCapability c2 = EvaluateTask(c.tasks[0], c.agents[1], c);
  // Rows of Table III, Agent 1 column: 0 0 1 1 1 1 0.
  EXPECT_EQ(c1.subtasks[0].c, 0);
  EXPECT_EQ(c1.subtasks[0].elementary[0].c, 0);
  EXPECT_EQ(c1.subtasks[0].elementary[1].c, 1);
  EXPECT_EQ(c1.subtasks[1].c, 1);
  EXPECT_EQ(c1.subtasks[1].elementary[0].c, 1);
  EXPECT_EQ(c1.subtasks[1].elementary[1].c, 1);
  EXPECT_EQ(c1.C, 0);
  EXPECT_NE(c1.subtasks[0].elementary[0].failed.find("reach"), std::string::npos);
  // Agent 2 column: all ones.
  EXPECT_EQ(c2.C, 1);
  for (const auto& s : c2.subtasks) {
    EXPECT_EQ(s.c, 1);
    for (const auto& e : s.elementary) EXPECT_EQ(e.c, 1);
  }
  std::string table = FormatCapabilityTable(c.tasks[0], c);
  EXPECT_NE(table.find("Pick and place object (C)"), std::string::npos);
  EXPECT_NE(table.find("agent1, c1,1: reach: 600 mm > 500 mm"), std::string::npos);
}

TEST(Capability, HandComputedProducts) {
  Cell c = TableIIICell();
  c.objects["part"].position_mm = {200, 0, 0};  // now reachable by both
  // Payload: a 4 kg part is beyond agent1's 3 kg -> grasp 0 -> pick 0 -> C 0.
  c.objects["part"].weight_kg = 4;
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[0], c).C, 0);
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[1], c).C, 1);
  c.objects["part"].weight_kg = 0.5;
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[0], c).C, 1);
  // Precision: require 0.05 mm, agents have 0.1 mm -> place 0 for both.
  c.tasks[0].subtasks[1].elementary[0].requires_.precision_mm = 0.05;
  TaskCapability t = EvaluateTask(c.tasks[0], c.agents[0], c);
  EXPECT_EQ(t.subtasks[0].c, 1);
  EXPECT_EQ(t.subtasks[1].c, 0);
  EXPECT_EQ(t.C, 0);
  c.tasks[0].subtasks[1].elementary[0].requires_.precision_mm.reset();
  // Tool: a screw sub-task needing a screwdriver nobody has.
  Requirements rs;
  rs.tool = "screwdriver";
  c.tasks[0].subtasks.push_back({"screw", {{"screw", "part", "fixture", rs}}});
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[1], c).C, 0);
  c.agents[1].tools = {"screwdriver"};
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[1], c).C, 1);
  // Grasping status: an object already grasped cannot be grasped.
  c.objects["part"].grasping_status = 1;
  EXPECT_EQ(EvaluateTask(c.tasks[0], c.agents[1], c).C, 0);
}

TEST(Capability, CrusherHumanOnlySetAgreesWithEquations) {
  auto cell = LoadCell(testing::ConfigDir(), "crusher");
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  ASSERT_EQ(cell->tasks.size(), 28u);
  const AgentInfo* human = cell->FindAgent("human");
  const AgentInfo* panda = cell->FindAgent("panda");
  ASSERT_TRUE(human && panda);
  EXPECT_TRUE(panda->tools.empty());
  std::set<std::string> human_only;
  for (const auto& t : cell->tasks) {
    EXPECT_EQ(EvaluateTask(t, *human, *cell).C, 1) << t.id;
    int robot = EvaluateTask(t, *panda, *cell).C;
    EXPECT_EQ(robot == 0, t.human_only) << t.id << ": human_only disagrees with Eqs. 2-3";
    EXPECT_EQ(t.human_only, !t.duration_robot_s.has_value()) << t.id;
    if (t.human_only) {
      human_only.insert(t.id);
      EXPECT_FALSE(t.human_only_reason.empty()) << t.id;
    }
  }
  const std::set<std::string> expected = {"T12", "T16", "T18", "T21", "T23",
                                          "T25", "T26", "T27", "T28"};
  EXPECT_EQ(human_only, expected);
}

TEST(Capability, BadConfigIsAnErrorNotACrash) {
  auto r = ParseCell("x", {"id: a\nkind: alien\n"}, "objects: []\n", "version: 1\ntasks: []\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("kind"), std::string::npos);
  auto y = ParseCell("x", {}, "objects: [", "version: 1\n");
  EXPECT_FALSE(y.ok());
  auto cyc =
      ParseCell("x", {},
                "objects:\n  - {id: o, weight_kg: 1, position_mm: [0,0,0], "
                "dimension_mm: [1,1,1], grasp_types: [hand], grasping_status: 0}\n",
                "version: 1\ntasks:\n"
                "- {id: A, name: a, branch: s, after: [B], human_only: false, instruction: i,"
                " duration_s: {human: 1, robot: null}, ergonomics: {trunk: 0},"
                " subtasks: [{name: pick, elementary: [{kind: grasp, object: o}]}]}\n"
                "- {id: B, name: b, branch: s, after: [A], human_only: false, instruction: i,"
                " duration_s: {human: 1, robot: null}, ergonomics: {trunk: 0},"
                " subtasks: [{name: pick, elementary: [{kind: grasp, object: o}]}]}\n");
  ASSERT_FALSE(cyc.ok());
  EXPECT_NE(cyc.status().message().find("cycle"), std::string::npos);
}

}  // namespace
}  // namespace hrc::alloc
