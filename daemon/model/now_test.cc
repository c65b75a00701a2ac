// daemon/model/now_test.cc — the expression atom `now` (the folded input's virtual time
// in whole milliseconds) in guards, set: values, $ args and messages; its floor/clamp
// rule; the reserved name; the overlap check and Explore with `now`; and optional result
// fields (absent = the guards reading them do not hold; undeclared fields are ignored).
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>

#include "daemon/model/compiled.h"
#include "daemon/model/model.h"

namespace hrc::model {
namespace {

constexpr const char* kClock = R"(
version: 1
model: clock
domains:
  verdict: [start, wait]
  item: [X, Y]
descriptors:
  t: {type: int, min: 0, max: 2000000000}
  small: {type: int, min: 0, max: 100}
  picked: {type: enum, of: item, initial: X}
inputs:
  go: {kind: human_signal}
actions:
  perception.ask:
    deadline: 10s
    result:
      verdict: {type: enum, of: verdict}
      item: {type: enum, of: item, optional: true}
initial: idle
states:
  - id: idle
    transitions:
      - {on: go, guard: "now >= 5000", target: asking, do: [{set: {t: now, small: now}}]}
      - {on: go, guard: "now < 5000", target: idle, do: [{say: "too early at {now} ms"}]}
  - id: asking
    entry:
      - invoke: perception.ask
        args: {t: $t, now: $now, since: "$now - t"}   # holes out of key order
        on_failure: {target: asking}
        on_timeout: {target: asking}
    transitions:
      - on: perception.ask
        guard: "result.verdict == start && result.item == Y"
        target: done
        do: [{set: {picked: result.item}}]
      - {on: perception.ask, guard: "result.verdict == wait", target: asking}
      - {on: perception.ask, else: true, target: idle}
  - id: done
    final: true
)";

std::shared_ptr<const Model> Load(const std::string& text) {
  auto m = LoadModelText(text, "clock.yaml");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return m.ok() ? *m : nullptr;
}

std::string LoadError(const std::string& text) {
  auto m = LoadModelText(text, "bad.yaml");
  EXPECT_FALSE(m.ok());
  return m.ok() ? "" : m.status().ToString();
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

struct ClockRun {
  explicit ClockRun(const Model& model) : m(model), s(InitialState(model)) {
    Input in;
    in.kind = InputKind::kStart;
    Feed(in, 0);
  }
  const StepResult& Feed(Input in, int64_t vtime_ns) {
    in.seq = seq++;
    in.vtime_ns = vtime_ns;
    StepInPlace(m, &s, in, &r);
    return r;
  }
  const StepResult& Go(int64_t vtime_ns) {
    Input in;
    in.kind = InputKind::kHumanSignal;
    in.name = "go";
    return Feed(in, vtime_ns);
  }
  const StepResult& Answer(nlohmann::json fields, int64_t vtime_ns) {
    Input in;
    in.kind = InputKind::kActionResult;
    in.request_id = s.pending.at(0).id;
    in.fields = std::move(fields);
    return Feed(in, vtime_ns);
  }
  int32_t Value(const std::string& name) const {
    return StateToJson(m, s)["descriptors"][name].get<int32_t>();
  }
  const Model& m;
  State s;
  StepResult r;
  uint64_t seq = 1;
};

TEST(Now, IsTheVirtualTimeInWholeMillisecondsFloorClamped) {
  EXPECT_EQ(NowMs(0), 0);
  EXPECT_EQ(NowMs(999'999), 0);
  EXPECT_EQ(NowMs(1'000'000), 1);
  EXPECT_EQ(NowMs(12'345'678'999), 12345);
  EXPECT_EQ(NowMs(-1), -1);  // floor, not truncation toward zero
  EXPECT_EQ(NowMs(-1'000'000), -1);
  EXPECT_EQ(NowMs(-1'000'001), -2);
  EXPECT_EQ(NowMs(int64_t{INT32_MAX} * 1'000'000 + 999'999), INT32_MAX);
  EXPECT_EQ(NowMs(int64_t{INT32_MAX} * 1'000'000 + 1'000'000), INT32_MAX);  // clamped
  EXPECT_EQ(NowMs(std::numeric_limits<int64_t>::max()), INT32_MAX);
  EXPECT_EQ(NowMs(std::numeric_limits<int64_t>::min()), INT32_MIN);
}

TEST(Now, GuardTakesOnlyFromFiveSeconds) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  const StepResult& early = run.Go(4'999'999'999);  // now == 4999
  ASSERT_FALSE(early.ignored) << early.reason;
  EXPECT_EQ(ActiveStates(*m, run.s), std::vector<std::string>{"idle"});
  ASSERT_EQ(early.messages.size(), 1u);
  EXPECT_EQ(early.messages[0].text, "too early at 4999 ms");
  const StepResult& late = run.Go(5'000'000'000);  // now == 5000
  ASSERT_FALSE(late.ignored) << late.reason;
  EXPECT_EQ(ActiveStates(*m, run.s), std::vector<std::string>{"asking"});
}

TEST(Now, SetAndArgsReadTheInputsVirtualTime) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  const StepResult& r = run.Go(12'345'678'999);
  ASSERT_FALSE(r.ignored) << r.reason;
  EXPECT_EQ(run.Value("t"), 12345);
  EXPECT_EQ(run.Value("small"), 100);  // saturates at the descriptor's max
  ASSERT_EQ(r.requests.size(), 1u);
  EXPECT_EQ(r.requests[0].args_json, R"({"now":12345,"since":0,"t":12345})");
  // The failure branch re-enters `asking` 2.5 s later: the args read the new input's now.
  Input fail;
  fail.kind = InputKind::kActionResult;
  fail.request_id = run.s.pending.at(0).id;
  fail.outcome = Outcome::kFailure;
  const StepResult& f = run.Feed(fail, 14'845'000'000);
  ASSERT_EQ(f.requests.size(), 1u);
  EXPECT_EQ(f.requests[0].args_json, R"({"now":14845,"since":2500,"t":12345})");
}

TEST(Now, StepIsPureInTheInput) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  State before = run.s;
  Input go;
  go.kind = InputKind::kHumanSignal;
  go.name = "go";
  go.seq = 7;
  go.vtime_ns = 6'000'000'000;
  StepOutput a = Step(*m, before, go);
  StepOutput b = Step(*m, before, go);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(StepResultToJson(*m, a.result), StepResultToJson(*m, b.result));
  go.vtime_ns = 7'000'000'000;
  StepOutput c = Step(*m, before, go);
  EXPECT_NE(StateHash(*m, a.state), StateHash(*m, c.state));  // t = 6000 vs 7000
}

TEST(Now, SaturatesBelowTheDescriptorsMinimumForNegativeTimes) {
  std::string text = Replace(kClock, R"(guard: "now >= 5000")", R"(guard: "now < 0")");
  text = Replace(text, R"(guard: "now < 5000")", R"(guard: "now >= 0")");
  auto m = Load(text);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  ASSERT_FALSE(run.Go(-1).ignored) << run.r.reason;  // now == -1 (floor)
  EXPECT_EQ(ActiveStates(*m, run.s), std::vector<std::string>{"asking"});
  EXPECT_EQ(run.Value("t"), 0);
  EXPECT_EQ(run.Value("small"), 0);
}

TEST(Now, IsAReservedName) {
  EXPECT_NE(LoadError(Replace(kClock, "  small: {type: int", "  now: {type: int"))
                .find("descriptor name 'now' must be an identifier other than result, true, "
                      "false, count, now"),
            std::string::npos);
  EXPECT_NE(LoadError(Replace(kClock, "item: [X, Y]", "item: [X, now]"))
                .find("bad.yaml:6:13: domain item: 'now' is reserved"),
            std::string::npos);
  // `result.now` is a field, not the atom: allowed.
  std::string field = Replace(kClock, "      verdict: {type: enum, of: verdict}\n",
                              "      verdict: {type: enum, of: verdict}\n"
                              "      now: {type: bool}\n");
  field = Replace(field, R"(guard: "result.verdict == wait")",
                  R"(guard: "result.verdict == wait && result.now")");
  EXPECT_TRUE(LoadModelText(field, "ok.yaml").ok());
}

TEST(Now, OverlapCheckSeesGuardsOnNow) {
  // now >= 5000 and now > 4000 are both enabled from 5000 on: refused, with the value.
  std::string e = LoadError(Replace(kClock, R"(guard: "now < 5000")", R"(guard: "now > 4000")"));
  EXPECT_NE(e.find("are both enabled in state idle on input go when now="), std::string::npos) << e;
  // now >= 5000 and now <= 4999 exclude each other: loads.
  EXPECT_TRUE(
      LoadModelText(Replace(kClock, R"(guard: "now < 5000")", R"(guard: "now <= 4999")"), "ok")
          .ok());
}

TEST(Now, ExploreFeedsVirtualTimeZeroAndTerminates) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ExploreReport r = Explore(*m, 10000);
  EXPECT_TRUE(r.complete);
  // At now == 0 the guard now >= 5000 never holds: idle is all Explore reaches, and it is a
  // dead end there (docs/task-models.md: guards on now are explored at now = 0 only).
  EXPECT_EQ(r.configurations, 1u);
  EXPECT_EQ(r.finals, 0u);
  EXPECT_EQ(r.dead_ends.size(), 1u);
}

TEST(OptionalField, AbsentFieldFailsOnlyTheGuardsReadingIt) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  run.Go(5'000'000'000);
  // wait without item, with undeclared extra fields (objects and strings): accepted.
  const StepResult& w = run.Answer({{"verdict", "wait"},
                                    {"agent", "human"},
                                    {"policy", "greedy"},
                                    {"request", {{"tasks", nlohmann::json::array()}}},
                                    {"answer", {{"starts", nlohmann::json::array()}}}},
                                   6'000'000'000);
  ASSERT_FALSE(w.ignored) << w.reason;
  ASSERT_EQ(w.taken.size(), 1u);
  EXPECT_EQ(StateName(*m, w.taken[0].to), "asking");
  // An optional field that is null counts as absent.
  const StepResult& z = run.Answer({{"verdict", "wait"}, {"item", nullptr}}, 6'500'000'000);
  ASSERT_FALSE(z.ignored) << z.reason;
  EXPECT_EQ(StateName(*m, z.taken.at(0).to), "asking");
  // start without item: the guard reading result.item does not hold, the else does.
  const StepResult& s = run.Answer({{"verdict", "start"}}, 7'000'000'000);
  ASSERT_FALSE(s.ignored) << s.reason;
  EXPECT_EQ(ActiveStates(*m, run.s), std::vector<std::string>{"idle"});
  // start with item Y: taken, and the output reads the field.
  run.Go(8'000'000'000);
  const StepResult& y = run.Answer({{"verdict", "start"}, {"item", "Y"}}, 9'000'000'000);
  ASSERT_FALSE(y.ignored) << y.reason;
  EXPECT_TRUE(run.s.finished);
  EXPECT_EQ(StateToJson(*m, run.s)["descriptors"]["picked"], "Y");
}

TEST(OptionalField, RequiredFieldsAndBadValuesAreStillRefused) {
  auto m = Load(kClock);
  ASSERT_TRUE(m);
  ClockRun run(*m);
  run.Go(5'000'000'000);
  const StepResult& missing = run.Answer({{"item", "Y"}}, 6'000'000'000);
  EXPECT_TRUE(missing.ignored);
  EXPECT_NE(missing.reason.find("field 'verdict' is missing"), std::string::npos) << missing.reason;
  const StepResult& null = run.Answer({{"verdict", nullptr}}, 6'000'000'000);
  EXPECT_TRUE(null.ignored);  // null is absent only for an optional field
  EXPECT_NE(null.reason.find("field 'verdict' must be one of start, wait"), std::string::npos)
      << null.reason;
  const StepResult& bad = run.Answer({{"verdict", "wait"}, {"item", "Z"}}, 6'000'000'000);
  EXPECT_TRUE(bad.ignored);  // present but not a value of item
  EXPECT_NE(bad.reason.find("field 'item' must be one of X, Y"), std::string::npos) << bad.reason;
}

TEST(OptionalField, OutputsMayReadItOnlyWhenTheGuardDoes) {
  std::string text =
      Replace(kClock, "{on: perception.ask, else: true, target: idle}",
              "{on: perception.ask, else: true, target: idle, do: [{say: \"{result.item}\"}]}");
  std::string e = LoadError(text);
  EXPECT_NE(e.find("read result.item, which is optional, but its guard does not"),
            std::string::npos)
      << e;
  std::string bad_flag = Replace(kClock, "optional: true", "optional: maybe");
  EXPECT_NE(LoadError(bad_flag).find("optional: is true or false"), std::string::npos);
}

}  // namespace
}  // namespace hrc::model
