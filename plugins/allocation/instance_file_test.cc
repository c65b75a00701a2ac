// plugins/allocation/instance_file_test.cc — the user's instance file (instance_file.h;
// docs/allocation.md, "Your own instance file").
#include "plugins/allocation/instance_file.h"

#include <gtest/gtest.h>

#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

TEST(InstanceFile, AgentsByAnyIdsDurationsCapabilityAndEnergy) {
  auto i = ParseInstanceText(R"(
name: bench
agents: {bob: human, arm1: robot, arm2: robot}
workload: {limit: 0.3, excess_cap: 1.5}
tasks:
  - {id: a, duration: 4}
  - {id: b, after: [a], duration: {bob: 2, arm1: 3, arm2: null}, energy: 0.2}
  - id: c
    after: a
    duration: {bob: 5, arm1: 6, arm2: 7}
    subtasks: [{name: pick, capable: [bob, arm1, arm2]}, {name: screw, capable: [bob, arm2]}]
    posture: {trunk: 20}
  - {id: d, after: [b, c], duration: {bob: 1, arm1: 1}, capable: [arm1]}
)",
                             "bench.yaml");
  ASSERT_TRUE(i.ok()) << i.status().ToString();
  EXPECT_EQ(i->name, "bench");
  ASSERT_EQ(i->agents.size(), 3u);
  EXPECT_EQ(i->agents[0].id, "bob");
  EXPECT_EQ(i->agents[0].kind, AgentKind::kHuman);
  EXPECT_EQ(i->agents[2].kind, AgentKind::kRobot);
  EXPECT_DOUBLE_EQ(i->workload.limit, 0.3);
  EXPECT_DOUBLE_EQ(i->workload.excess_cap, 1.5);
  EXPECT_DOUBLE_EQ(i->workload.recovery_rate, 0.5);  // default
  ASSERT_EQ(i->tasks.size(), 4u);
  // a: one number for every agent, one default subtask everybody can do, energy 0.
  for (const auto& d : i->tasks[0].duration) EXPECT_EQ(d, 4.0);
  EXPECT_EQ(i->tasks[0].energy, 0.0);
  // b: null = not capable.
  EXPECT_FALSE(i->tasks[1].duration[2].has_value());
  EXPECT_EQ(i->tasks[1].preds, std::vector<int>{0});
  EXPECT_DOUBLE_EQ(i->tasks[1].energy, 0.2);
  // c: the product over subtasks (Eq. 2): arm1 cannot screw. The posture gives Eq. 4 > 0.
  EXPECT_TRUE(i->tasks[2].duration[0].has_value());
  EXPECT_FALSE(i->tasks[2].duration[1].has_value());
  EXPECT_TRUE(i->tasks[2].duration[2].has_value());
  EXPECT_GT(i->tasks[2].energy, 0.0);
  // d: `capable` restricts.
  EXPECT_FALSE(i->tasks[3].duration[0].has_value());
  EXPECT_EQ(i->tasks[3].duration[1], 1.0);
  EXPECT_EQ(i->tasks[3].preds, (std::vector<int>{1, 2}));
}

TEST(InstanceFile, TheBenchmarkInstanceJsonReadsToo) {
  Instance g = Generate({12, 0.3, 1.5, 0.2, 3, {}});
  auto back = ParseInstanceText(ToJson(g).dump(), "g.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(ToJson(*back).dump(), ToJson(g).dump());
}

TEST(InstanceFile, TheExampleFileLoads) {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  auto i = LoadInstanceFile(std::string(src ? src : ".") + "/examples/allocation/shelf.yaml");
  ASSERT_TRUE(i.ok()) << i.status().ToString();
  EXPECT_EQ(i->tasks.size(), 8u);
}

// Each error names the file, the line:column and the field.
TEST(InstanceFile, ErrorsNameTheLineAndTheField) {
  auto err = [](const std::string& text) {
    auto i = ParseInstanceText(text, "f.yaml");
    return i.ok() ? std::string("ok") : i.status().message();
  };
  EXPECT_EQ(err("agents: {bob: human, arm: robot}\ntasks:\n  - {id: a, duration: {bob: 2, arm: "
                "-1}}\n"),
            "f.yaml:3:37: tasks[0] (a).duration.arm: expected a positive number of seconds or "
            "null (not capable)");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duration: x}\n"),
            "f.yaml:3:23: tasks[0] (a).duration: expected a number, got 'x'");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duration: 1, after: [z]}\n"),
            "f.yaml:3:34: tasks[0] (a).after: 'z' is not a task id of this file");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duraton: 1}\n"),
            "f.yaml:3:13: tasks[0] (a).duraton: unknown key (known: id, name, after, duration "
            "(or duration_s), capable, subtasks, energy, posture)");
  EXPECT_EQ(err("agents: {bob: human, bo: human}\ntasks:\n  - {id: a, duration: 1}\n"),
            "f.yaml:1:9: agents: at most one human (the workload is the worker's)");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duration: {eve: 1}}\n"),
            "f.yaml:3:24: tasks[0] (a).duration.eve: not an agent of `agents`");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duration: 1}\n  - {id: a, duration: "
                "1}\n"),
            "f.yaml:4:10: tasks[1] (a).id: duplicate task id");
  EXPECT_EQ(err("agents: {bob: human}\ntasks:\n  - {id: a, duration: 1, after: [b]}\n  - {id: b, "
                "duration: 1, after: [a]}\n"),
            "f.yaml: tasks: the `after` lists form a cycle");
  EXPECT_EQ(err("agents: {bob: human}\ntasks: [{id: a, duration: 1, posture: {knee: 3}}]\n"),
            "f.yaml:2:40: tasks[0] (a).posture.knee: not a joint (known: elbow_left, "
            "elbow_right, neck, shoulder_left, shoulder_right, trunk, wrist_left, wrist_right)");
  EXPECT_EQ(err("tasks: []\n"), "f.yaml: agents: missing, e.g. agents: {alice: human, arm: robot}");
  EXPECT_NE(err("agents: {bob: human\n").find("f.yaml:"), std::string::npos);
}

}  // namespace
}  // namespace hrc::alloc
