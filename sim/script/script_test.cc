// sim/script/script_test.cc — script parsing errors and request matching.
#include "sim/script/script.h"

#include <gtest/gtest.h>

namespace hrc::script {
namespace {

constexpr const char* kScript = R"(
name: t
steps:
  - expect: perception.a
    args: {target: top}
    after: 1.5
    result: {found: true}
  - at: 2
    signal: done
  - expect: motion.b
    outcome: failure
)";

TEST(Script, ParsesSteps) {
  auto s = ParseScript(kScript, "t.yaml");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->steps.size(), 3u);
  EXPECT_EQ(s->steps[0].after_ns, 1'500'000'000);
  EXPECT_EQ(s->steps[0].result["found"], true);
  EXPECT_EQ(s->steps[1].event_type, "human_signal");
  EXPECT_EQ(s->steps[1].at_ns, 2'000'000'000);
  EXPECT_FALSE(s->steps[2].ok);
  EXPECT_EQ(s->steps[2].line, 10);
}

TEST(Script, ErrorsNameLineAndField) {
  auto s = ParseScript("steps:\n  - expect: a\n    after: soon\n", "x.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("x.yaml:3: steps[0].after"), std::string::npos)
      << s.status().message();
  s = ParseScript("steps:\n  - at: 1\n", "x.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("signal"), std::string::npos);
  EXPECT_FALSE(ParseScript("steps: 3\n", "x.yaml").ok());
  EXPECT_FALSE(ParseScript("[", "x.yaml").ok());
  EXPECT_FALSE(ParseScript("steps:\n  - expect: a\n    outcome: maybe\n", "x.yaml").ok());
}

TEST(Script, MatchesInOrderAndNamesBoth) {
  Matcher m(*ParseScript(kScript, "t.yaml"));
  auto bad = m.Match("3.0", "motion.b", nlohmann::json::object());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("request 3.0 motion.b"), std::string::npos)
      << bad.status().message();
  EXPECT_NE(bad.status().message().find("expect perception.a"), std::string::npos);
  auto wrong_args = m.Match("3.0", "perception.a", {{"target", "leg"}});
  EXPECT_FALSE(wrong_args.ok());
  auto ok = m.Match("3.0", "perception.a", {{"target", "top"}, {"extra", 1}});
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 0u);
  ASSERT_EQ(m.Missing().size(), 1u);
  EXPECT_NE(m.Missing()[0].find("motion.b"), std::string::npos);
  EXPECT_EQ(m.ConsumeEvent("done"), 1u);
  EXPECT_FALSE(m.ConsumeEvent("done").has_value());
  EXPECT_TRUE(m.Match("5.1", "motion.b", nlohmann::json::object()).ok());
  EXPECT_TRUE(m.Missing().empty());
  EXPECT_FALSE(m.Match("6.0", "motion.b", nlohmann::json::object()).ok());
}

}  // namespace
}  // namespace hrc::script
