// daemon/model/model_test.cc — engine semantics on small inline models: start, parallel
// regions with a done event, raise, `after` timers, deadlines fired as timers, else
// guards, set updates with saturation, request numbering, JSON of a step, Step vs
// StepInPlace, and canonical encoding across two loads of the same text.
#include "daemon/model/model.h"

#include <gtest/gtest.h>

#include <string>

namespace hrc::model {
namespace {

constexpr const char* kPar = R"(
version: 1
model: par
domains:
  pos: [A, B, C]
descriptors:
  n: {type: int, min: 0, max: 2}
  s: {type: set, of: pos}
  busy: {type: bool}
inputs:
  go: {kind: human_signal}
  pick: {kind: observation, fields: {at: {type: enum, of: pos}}}
initial: idle
states:
  - id: idle
    transitions:
      - {on: go, target: work}
  - id: work
    parallel: true
    transitions:
      - on: done
        target: done
        do: [{say: "Both finished with {s|list} and n={n}."}]
    regions:
      - id: left
        states:
          - id: waiting
            during: [busy]
            entry:
              - invoke: perception.look
                deadline: 2s
                on_failure: {target: waiting}
                on_timeout: {target: gave_up, say: "timeout"}
            transitions:
              - {on: perception.look, target: fin, do: [{set: {n: n + 5}}, {raise: left_done}]}
          - id: gave_up
            transitions:
              - {after: 3s, target: fin}
          - id: fin
            final: true
      - id: right
        states:
          - id: listening
            transitions:
              - {on: pick, guard: "result.at in s", target: listening, do: [{say: "{result.at} again"}]}
              - {on: pick, else: true, target: listening, do: [{set: {s: s + result.at}}]}
              - {on: left_done, target: fin, guard: "count(s) >= 1"}
          - id: fin
            final: true
  - id: done
    final: true
)";

Input Make(InputKind k, uint64_t seq, const std::string& name = "") {
  Input in;
  in.kind = k;
  in.seq = seq;
  in.vtime_ns = static_cast<int64_t>(seq) * 1000000000;
  in.name = name;
  return in;
}

TEST(Engine, ParallelRegionsRaiseAndDoneEvent) {
  auto lm = LoadModelText(kPar, "par.yaml");
  ASSERT_TRUE(lm.ok()) << lm.status().ToString();
  const Model& m = **lm;
  State s = InitialState(m);
  StepResult r;
  Input go = Make(InputKind::kHumanSignal, 1, "go");
  StepInPlace(m, &s, go, &r);
  EXPECT_TRUE(r.ignored);
  EXPECT_NE(r.reason.find("not started"), std::string::npos);
  StepInPlace(m, &s, Make(InputKind::kStart, 2), &r);
  EXPECT_FALSE(r.ignored);
  EXPECT_EQ(ActiveStates(m, s), std::vector<std::string>{"idle"});
  StepInPlace(m, &s, Make(InputKind::kHumanSignal, 3, "go"), &r);
  ASSERT_EQ(r.requests.size(), 1u);
  EXPECT_EQ(r.requests[0].id, (RequestId{3, 0}));
  EXPECT_EQ(r.requests[0].action, "perception.look");
  EXPECT_EQ(r.requests[0].args_json, "{}");
  EXPECT_EQ(r.requests[0].deadline_vtime_ns, 5000000000);
  ASSERT_EQ(r.timers_armed.size(), 1u);
  EXPECT_EQ(r.timers_armed[0].kind, TimerKind::kDeadline);
  EXPECT_EQ((std::vector<std::string>{"work.left.waiting", "work.right.listening"}),
            ActiveStates(m, s));
  EXPECT_EQ(StateToJson(m, s)["descriptors"]["busy"], true);
  Input pick = Make(InputKind::kObservation, 4, "pick");
  pick.fields = {{"at", "B"}};
  StepInPlace(m, &s, pick, &r);
  EXPECT_TRUE(r.messages.empty());  // else branch: added B
  pick.seq = 5;
  StepInPlace(m, &s, pick, &r);
  ASSERT_EQ(r.messages.size(), 1u);
  EXPECT_EQ(r.messages[0].text, "B again");
  Input res = Make(InputKind::kActionResult, 6);
  res.request_id = RequestId{3, 0};
  StepInPlace(m, &s, res, &r);
  ASSERT_FALSE(r.ignored) << r.reason;
  // left finishes (n saturates at 2), raises left_done, right finishes, work is done.
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(ActiveStates(m, s), std::vector<std::string>{"done"});
  ASSERT_EQ(r.messages.size(), 1u);
  EXPECT_EQ(r.messages[0].text, "Both finished with B and n=2.");
  EXPECT_EQ(StateToJson(m, s)["descriptors"]["busy"], false);
  nlohmann::json j = StepResultToJson(m, r);
  EXPECT_EQ(j["taken"].size(), 3u);
  EXPECT_EQ(j["taken"][0]["from"], "work.left.waiting");
  EXPECT_EQ(j["taken"][2]["event"], "done.state.work");
  EXPECT_EQ(j["timers_cancelled"][0], "3.0");
  StepInPlace(m, &s, go, &r);
  EXPECT_TRUE(r.ignored);
  EXPECT_NE(r.reason.find("finished"), std::string::npos);
}

TEST(Engine, DeadlineTimerTakesTheTimeoutBranchThenAfterFires) {
  auto lm = LoadModelText(kPar, "par.yaml");
  ASSERT_TRUE(lm.ok());
  const Model& m = **lm;
  State s = InitialState(m);
  StepResult r;
  StepInPlace(m, &s, Make(InputKind::kStart, 1), &r);
  StepInPlace(m, &s, Make(InputKind::kHumanSignal, 2, "go"), &r);
  RequestId req = r.requests.at(0).id;
  Input early = Make(InputKind::kTimer, 3);
  early.request_id = req;
  early.vtime_ns = 1;
  StepInPlace(m, &s, early, &r);
  EXPECT_TRUE(r.ignored);
  Input t = Make(InputKind::kTimer, 9);
  t.request_id = req;
  StepInPlace(m, &s, t, &r);
  ASSERT_FALSE(r.ignored) << r.reason;
  ASSERT_EQ(r.messages.size(), 1u);
  EXPECT_EQ(r.messages[0].text, "timeout");
  ASSERT_EQ(r.timers_armed.size(), 1u);
  EXPECT_EQ(r.timers_armed[0].kind, TimerKind::kAfter);
  EXPECT_EQ(r.timers_armed[0].fire_at_vtime_ns, t.vtime_ns + 3000000000);
  Input late = Make(InputKind::kActionResult, 10);
  late.request_id = req;
  StepOutput o = Step(m, s, late);
  EXPECT_TRUE(o.result.ignored);
  EXPECT_EQ(o.state, s);
  Input fire = Make(InputKind::kTimer, 11);
  fire.request_id = r.timers_armed[0].id;
  o = Step(m, s, fire);
  ASSERT_FALSE(o.result.ignored) << o.result.reason;
  EXPECT_EQ(ActiveStates(m, o.state),
            (std::vector<std::string>{"work.left.fin", "work.right.listening"}));
  // The same input on the same state gives the same bits (and Step did not touch s).
  StepOutput o2 = Step(m, s, fire);
  EXPECT_EQ(StateHash(m, o.state), StateHash(m, o2.state));
  EXPECT_NE(StateHash(m, o.state), StateHash(m, s));
}

TEST(Engine, TwoLoadsOfOneTextEncodeAlike) {
  auto a = LoadModelText(kPar, "a.yaml");
  auto b = LoadModelText(kPar, "b.yaml");
  ASSERT_TRUE(a.ok() && b.ok());
  State sa = InitialState(**a), sb = InitialState(**b);
  StepResult r;
  StepInPlace(**a, &sa, Make(InputKind::kStart, 1), &r);
  StepInPlace(**b, &sb, Make(InputKind::kStart, 1), &r);
  EXPECT_EQ(EncodeState(**a, sa), EncodeState(**b, sb));
  EXPECT_TRUE(DecodeState(**b, EncodeState(**a, sa)).ok());
  EXPECT_EQ(Summarize(**a).source_hash.size(), 64u);
  EXPECT_EQ(ParseRequestId("12.3"), (RequestId{12, 3}));
  EXPECT_FALSE(ParseRequestId("12").has_value());
  EXPECT_FALSE(ParseRequestId("x.1").has_value());
}

}  // namespace
}  // namespace hrc::model
