// daemon/model/broken_test.cc — the corpus of broken model files in testdata/broken/: each
// must be refused with file:line:column and the expected text (what is wrong and what to
// change). Also: arbitrary junk is refused without a crash.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "daemon/model/model.h"

namespace hrc::model {
namespace {

struct Broken {
  const char* file;
  const char* where;  // "line:col"
  const char* text;   // a fragment of the message
};

const Broken kCorpus[] = {
    {"01_unknown_target.yaml", "9:17", "unknown state 'nowhere'"},
    {"02_duplicate_state.yaml", "8:9", "duplicate state id 'a'"},
    {"03_unreachable.yaml", "8:5", "state 'island' is unreachable"},
    {"04_no_way_to_final.yaml", "8:5", "no way from state 'trap' to a final state"},
    {"05_overlap.yaml", "11:9", "both enabled in state a on input go when n=2"},
    {"06_unknown_action.yaml", "8:17", "unknown action kind 'gripper.squeeze'"},
    {"07_undeclared_descriptor.yaml", "8:26", "unknown name 'legs_attached'"},
    {"08_type_error.yaml", "11:32", "cannot compare bool == int"},
    {"09_unknown_input.yaml", "7:24", "unknown input 'stop'"},
    {"10_missing_on_failure.yaml", "8:17", "must say what its failure does; add on_failure"},
    {"11_bad_duration.yaml", "8:17", "'10 parsecs' is not a duration"},
    {"12_undeclared_result_field.yaml", "13:44",
     "result.attached is not a declared field of the result of perception.verify_leg"},
    {"13_yaml_syntax.yaml", "8:7", "YAML syntax"},
    {"14_unknown_enum_value.yaml", "12:39", "'C' is neither a descriptor nor a value of side"},
    {"15_no_final.yaml", "1:1", "no top-level final state"},
    {"16_bad_initial_value.yaml", "6:43", "initial value must be an integer in 0..4"},
    {"17_unknown_key.yaml", "7:5", "unknown key 'transitons' in state"},
    {"18_set_update_type.yaml", "16:29", "the descriptor is set of position but the value is bool"},
    {"19_bad_initial_state.yaml", "5:10", "initial: 'start_here' is not a child"},
    {"20_two_else.yaml", "12:9", "two else: transitions for input go"},
};

TEST(BrokenModels, EachIsRefusedWithPositionAndReason) {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  std::string dir = std::string(src ? src : ".") + "/daemon/model/testdata/broken/";
  int n = 0;
  for (const Broken& b : kCorpus) {
    auto m = LoadModelFile(dir + b.file);
    ASSERT_FALSE(m.ok()) << b.file << " loaded";
    EXPECT_EQ(m.status().code(), Code::kInvalidArgument) << b.file;
    std::string want_pos = dir + b.file + ":" + b.where + ": ";
    const std::string msg = m.status().message();
    EXPECT_NE(msg.find(want_pos), std::string::npos) << b.file << ": " << msg;
    EXPECT_NE(msg.find(b.text), std::string::npos) << b.file << ": " << msg;
    ++n;
  }
  EXPECT_GE(n, 15);
}

TEST(BrokenModels, JunkIsAnErrorNotACrash) {
  const char* junk[] = {"",
                        "[",
                        "{{{{",
                        "- - - -",
                        "version: 1\nstates: 7",
                        "\x01\x02\xff",
                        "version: 1\nmodel: x\nstates:\n  - id: a\n    regions: 5\n",
                        "a: &x [*x]",
                        "version: 1\nmodel: m\nstates: [{id: a, transitions: "
                        "[{on: done.state.a, target: a}]}, {id: d, final: true}]"};
  for (const char* j : junk) {
    auto m = LoadModelText(j, "junk.yaml");
    EXPECT_FALSE(m.ok()) << j;
  }
  EXPECT_EQ(LoadModelFile("/nonexistent/model.yaml").status().code(), Code::kNotFound);
}

}  // namespace
}  // namespace hrc::model
