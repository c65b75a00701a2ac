// daemon/ctl/ctl_model_test.cc — the built `hrcctl model` end to end: with FILE it validates
// offline (summary, DOT graph, a broken file's file:line:col error and exit code); without
// FILE it asks the daemon and exits 3 when no daemon listens on the socket.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <regex>
#include <string>

#include "daemon/ctl/commands.h"

namespace hrc::ctl {
namespace {

struct CtlRun {
  int code = -1;
  std::string out;  // stdout only
  std::string all;  // stdout and stderr
};

std::string Source(const std::string& rel) {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  return std::string(src ? src : ".") + "/" + rel;
}

CtlRun Run(const std::string& cmd) {
  CtlRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// Runs hrcctl ARGS twice: stdout alone (out) and stdout+stderr (all).
CtlRun Hrcctl(const std::string& args) {
  const char* bin = std::getenv("HRC_BINARY_DIR");
  std::string exe = std::string(bin ? bin : ".") + "/daemon/ctl/hrcctl " + args;
  CtlRun r = Run(exe + " 2>/dev/null");
  CtlRun both = Run(exe + " 2>&1");
  EXPECT_EQ(r.code, both.code) << args;
  r.all = both.out;
  return r;
}

TEST(HrcctlModel, OfflineSummaryOfAGoodModel) {
  std::string file = Source("config/models/table_assembly.yaml");
  CtlRun r = Hrcctl("model " + file);
  ASSERT_EQ(r.code, kExitOk) << r.all;
  EXPECT_NE(r.out.find(file + ": ok"), std::string::npos) << r.out;
  for (const char* field : {"control states", "edges", "inputs", "actions (", "source sha256"}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << "\n" << r.out;
  }
  // Numbers are counted from the file, not fixed: each summary count is a positive integer.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(edges[^:]*: (\d+))"))) << r.out;
  EXPECT_GT(std::stoi(m[1]), 0);
}

TEST(HrcctlModel, OfflineDotIsAGraph) {
  CtlRun r = Hrcctl("model " + Source("config/models/table_assembly.yaml") + " --dot");
  ASSERT_EQ(r.code, kExitOk) << r.all;
  EXPECT_EQ(r.out.rfind("digraph", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("->"), std::string::npos);
  EXPECT_EQ(r.out.find_last_not_of(" \n"), r.out.rfind('}'));
}

TEST(HrcctlModel, BrokenFileFailsWithFileLineColumn) {
  std::string file = Source("daemon/model/testdata/broken/01_unknown_target.yaml");
  CtlRun r = Hrcctl("model " + file);
  EXPECT_EQ(r.code, kExitCheckFailed) << r.all;
  EXPECT_EQ(r.out.find(": ok"), std::string::npos) << r.out;
  std::regex where(std::regex_replace(file, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                   R"(:\d+:\d+)");
  EXPECT_TRUE(std::regex_search(r.all, where)) << r.all;
}

TEST(HrcctlModel, MissingFileIsAUsageError) {
  CtlRun r = Hrcctl("model " + Source("no/such/model.yaml"));
  EXPECT_EQ(r.code, kExitUsage) << r.all;
}

TEST(HrcctlModel, WithoutFileAsksTheDaemonAndSaysWhenItIsUnreachable) {
  CtlRun r = Hrcctl("model --socket /nonexistent/hrcd.sock");
  EXPECT_EQ(r.code, kExitUnreachable) << r.all;
  EXPECT_NE(r.all.find("/nonexistent/hrcd.sock"), std::string::npos) << r.all;
  CtlRun dot = Hrcctl("model --dot --socket /nonexistent/hrcd.sock");
  EXPECT_EQ(dot.code, kExitUnreachable) << dot.all;
}

TEST(HrcctlModel, DaemonModelIsGone) {
  CtlRun r = Hrcctl("daemon-model --socket /nonexistent/hrcd.sock");
  EXPECT_EQ(r.code, kExitUsage) << r.all;
}

}  // namespace
}  // namespace hrc::ctl
