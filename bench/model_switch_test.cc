// bench/model_switch_test.cc — the benchmark's baseline is fair: the hand-written switch
// (bench/table_switch.h) and the engine running config/models/table_assembly.yaml give
// identical outputs for every input of the benchmark's seeded sessions, and identical
// final states (control state and every descriptor).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "bench/table_sessions.h"
#include "bench/table_switch.h"

namespace hrc::bench {
namespace {

TEST(ModelBenchBaseline, SwitchAndEngineAgreeOnEveryInput) {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  auto lm =
      model::LoadModelFile(std::string(src ? src : ".") + "/config/models/table_assembly.yaml");
  ASSERT_TRUE(lm.ok()) << lm.status().ToString();
  const model::Model& m = **lm;
  auto sessions = MakeTableSessions(m, 42, 20000);
  size_t inputs = 0;
  model::StepResult a, b;
  for (const auto& s : sessions) {
    model::State st = model::InitialState(m);
    TableSwitch sw;
    for (const model::Input& in : s) {
      model::StepInPlace(m, &st, in, &a);
      sw.Step(in, &b);
      ++inputs;
      ASSERT_EQ(a.ignored, b.ignored) << "input " << inputs << ": " << a.reason;
      ASSERT_EQ(a.taken.size(), b.taken.size()) << "input " << inputs;
      for (size_t k = 0; k < a.taken.size(); ++k) {
        EXPECT_EQ(model::StateName(m, a.taken[k].from), TableSwitch::Name(b.taken[k].from));
        EXPECT_EQ(model::StateName(m, a.taken[k].to), TableSwitch::Name(b.taken[k].to));
      }
      ASSERT_EQ(a.requests.size(), b.requests.size()) << "input " << inputs;
      for (size_t k = 0; k < a.requests.size(); ++k) {
        EXPECT_EQ(a.requests[k].id, b.requests[k].id);
        EXPECT_EQ(a.requests[k].action, b.requests[k].action);
        EXPECT_EQ(a.requests[k].args_json, b.requests[k].args_json);
        EXPECT_EQ(a.requests[k].deadline_vtime_ns, b.requests[k].deadline_vtime_ns);
      }
      ASSERT_EQ(a.messages.size(), b.messages.size()) << "input " << inputs;
      for (size_t k = 0; k < a.messages.size(); ++k) {
        EXPECT_EQ(a.messages[k].id, b.messages[k].id);
        EXPECT_EQ(a.messages[k].text, b.messages[k].text);
      }
      ASSERT_EQ(a.timers_armed.size(), b.timers_armed.size());
      EXPECT_EQ(a.timers_cancelled, b.timers_cancelled) << "input " << inputs;
      EXPECT_EQ(a.finished, b.finished);
    }
    nlohmann::json d = model::StateToJson(m, st)["descriptors"];
    std::vector<std::string> active = model::ActiveStates(m, st);
    ASSERT_EQ(active.size(), 1u);
    EXPECT_EQ(active[0], TableSwitch::Name(sw.ctl));
    nlohmann::json att = nlohmann::json::array();
    const char* pos[] = {"A1", "A2", "B1", "B2"};
    for (int i = 0; i < 4; ++i) {
      if ((sw.attached >> i) & 1u) att.push_back(pos[i]);
    }
    EXPECT_EQ(d["attached"], att);
    EXPECT_EQ(d["robot_holds"], sw.robot_holds);
    EXPECT_EQ(d["user_holds"], sw.user_holds);
    EXPECT_EQ(d["user_attaching"], sw.user_attaching);
    EXPECT_EQ(d["user_rotating"], sw.user_rotating);
    EXPECT_EQ(d["robot_estimating_legs"], sw.robot_estimating_legs);
    EXPECT_EQ(d["leg_in_hand"], sw.leg_in_hand);
    EXPECT_EQ(d["user_side"], sw.user_side ? "B" : "A");
    EXPECT_EQ(d["current"], pos[sw.current]);
    EXPECT_EQ(st.finished, sw.finished);
  }
  EXPECT_GE(inputs, 20000u);
}

}  // namespace
}  // namespace hrc::bench
