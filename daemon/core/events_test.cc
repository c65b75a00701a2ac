// daemon/core/events_test.cc — round trips and precise errors of the payloads.
#include "daemon/core/events.h"

#include <gtest/gtest.h>

namespace hrc::core {
namespace {

TEST(Events, ClassesAndNames) {
  EXPECT_EQ(ClassOf(rt::kActionResult), RecordClass::kInput);
  EXPECT_EQ(ClassOf(rt::kOperatorCommand), RecordClass::kInput);
  EXPECT_EQ(ClassOf(rt::kStep), RecordClass::kDerived);
  EXPECT_EQ(ClassOf(rt::kRunStart), RecordClass::kMeta);
  EXPECT_EQ(ClassOf(0x0901), RecordClass::kUnknown);
  EXPECT_EQ(TypeName(rt::kHumanSignal), "human_signal");
  EXPECT_EQ(TypeFromName("observation"), rt::kObservation);
  EXPECT_FALSE(TypeFromName("nope").has_value());
}

TEST(Events, RequestIdParse) {
  auto id = RequestId::Parse("42.3");
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(id->seq, 42u);
  EXPECT_EQ(id->index, 3u);
  EXPECT_EQ(id->ToString(), "42.3");
  for (const char* bad : {"", "42", ".3", "42.", "a.b", "4 2.1", "1.2.3", "-1.0"}) {
    EXPECT_FALSE(RequestId::Parse(bad).ok()) << bad;
  }
}

TEST(Events, InputRoundTrip) {
  InputEvent e;
  e.type = rt::kActionResult;
  e.vtime = 3'000'000'000;
  e.source = "sim.script";
  e.counter = 7;
  e.request = {12, 1};
  e.outcome = "ok";
  e.result = {{"grasp", "near"}};
  auto j = ToJson(e);
  auto back = InputFromJson(rt::kActionResult, nlohmann::json::parse(Encode(j)), 5);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(Encode(ToJson(*back)), Encode(j));
  EXPECT_EQ(back->request, (RequestId{12, 1}));

  InputEvent h;
  h.type = rt::kHumanSignal;
  h.source = "socket";
  h.name = "done";
  h.client_request_id = "r1";
  auto hb = InputFromJson(rt::kHumanSignal, ToJson(h), 9);
  ASSERT_TRUE(hb.ok());
  EXPECT_EQ(hb->client_request_id, "r1");
  EXPECT_EQ(hb->name, "done");
}

// Issue 9, defect 3: what a request_id was for is in the record, canonically; a record
// without it (older logs) still decodes, with an empty fingerprint; a wrong type is refused.
TEST(Events, RequestFingerprintRoundTrip) {
  InputEvent h;
  h.type = rt::kOperatorCommand;
  h.source = "socket";
  h.name = "pause";
  h.client_request_id = "X";
  h.request_fingerprint = std::string(64, 'a');
  nlohmann::json j = ToJson(h);
  EXPECT_EQ(j.value("request_fingerprint", ""), std::string(64, 'a'));
  auto back = InputFromJson(rt::kOperatorCommand, nlohmann::json::parse(Encode(j)), 3);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->request_fingerprint, std::string(64, 'a'));
  EXPECT_EQ(Encode(ToJson(*back)), Encode(j));

  j.erase("request_fingerprint");
  back = InputFromJson(rt::kOperatorCommand, j, 3);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->request_fingerprint, "");
  EXPECT_FALSE(ToJson(*back).contains("request_fingerprint"));

  j["request_fingerprint"] = 5;
  back = InputFromJson(rt::kOperatorCommand, j, 3);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.status().message().find("seq 3: operator_command.request_fingerprint"),
            std::string::npos)
      << back.status().ToString();
}

TEST(Events, InputErrorsNameSeqAndField) {
  nlohmann::json j = {{"vtime", 1},         {"source", "x"},
                      {"counter", 0},       {"request", "1.0"},
                      {"outcome", "maybe"}, {"result", nlohmann::json::object()}};
  auto r = InputFromJson(rt::kActionResult, j, 17);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("seq 17"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("action_result.outcome"), std::string::npos);

  j["outcome"] = "ok";
  j["vtime"] = "soon";
  r = InputFromJson(rt::kActionResult, j, 18);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("action_result.vtime"), std::string::npos);

  EXPECT_FALSE(InputFromJson(rt::kStep, j, 1).ok());
  EXPECT_FALSE(InputFromJson(rt::kHumanSignal, nlohmann::json::array(), 1).ok());
  auto bad = Decode("{not json", rt::kStep, 44);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("seq 44: step"), std::string::npos);
}

TEST(Events, StepRoundTripAndDifference) {
  StepRecord s;
  s.input_seq = 4;
  s.vtime = 10;
  s.active = {"a"};
  s.body = {{"ignored", false},
            {"requests", nlohmann::json::array({{{"id", "4.0"},
                                                 {"action", "perception.x"},
                                                 {"args", nlohmann::json::object()},
                                                 {"deadline_vtime_ns", 99}}})}};
  s.state_hash = "ab";
  auto j = ToJson(s);
  auto back = StepFromJson(j, 5);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(FirstDifference(ToJson(*back), j), "");
  EXPECT_FALSE(back->body.contains("state_hash"));
  auto k = j;
  k["state_hash"] = "cd";
  EXPECT_EQ(FirstDifference(j, k), "state_hash");
  k = j;
  k["requests"][0]["deadline_vtime_ns"] = 100;
  EXPECT_EQ(FirstDifference(j, k), "requests");
  k = j;
  k["requests"][0]["id"] = "x";
  auto bad = StepFromJson(k, 5);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("seq 5: step.requests[0].id"), std::string::npos)
      << bad.status().message();
  k = j;
  k.erase("vtime");
  EXPECT_FALSE(StepFromJson(k, 5).ok());
}

TEST(Events, TimerRoundTrip) {
  InputEvent t;
  t.type = rt::kTimerFired;
  t.source = "core";
  t.request = {9, 2};
  auto j = ToJson(t);
  EXPECT_EQ(j["timer"], "9.2");
  auto back = InputFromJson(rt::kTimerFired, j, 3);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->request, (RequestId{9, 2}));
}

TEST(Events, CanonicalDumpDropsWallTimeAndPaths) {
  RunStart r;
  r.config = {{"data_dir", "/tmp/x"},
              {"durability", "always"},
              {"cell", {{"file", "/a"}, {"plugins", {{"p", {{"cell_dir", "/c"}, {"k", 1}}}}}}}};
  r.plugins = nlohmann::json::array({{{"id", "p"}, {"file", "/lib/p.so"}, {"sha256", "00"}}});
  r.wall_ns = 12345;
  auto c = CanonicalForDump(rt::kRunStart, ToJson(r));
  EXPECT_FALSE(c.contains("wall_ns"));
  EXPECT_FALSE(c["config"].contains("data_dir"));
  EXPECT_EQ(c["config"]["durability"], "always");
  EXPECT_FALSE(c["config"]["cell"]["plugins"]["p"].contains("cell_dir"));
  EXPECT_EQ(c["config"]["cell"]["plugins"]["p"]["k"], 1);
  EXPECT_FALSE(c["plugins"][0].contains("file"));
  auto back = RunStartFromJson(ToJson(r), 1);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->wall_ns, 12345);
}

}  // namespace
}  // namespace hrc::core
