// store/hrcctl_log_test.cc — `hrcctl log verify|dump|repair` on a good and a
// damaged log: exit codes and what they print.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

struct CtlRun {
  int code = -1;
  std::string out;
};

CtlRun Hrcctl(const std::string& args) {
  const char* bin = std::getenv("HRC_BINARY_DIR");
  std::string cmd = std::string(bin ? bin : ".") + "/daemon/ctl/hrcctl " + args + " 2>&1";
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

void MakeLog(const std::string& dir, int n) {
  Options o = testing::SmallOptions(dir);
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok());
  for (int i = 1; i <= n; ++i) {
    std::string p = "{\"i\":" + std::to_string(i) + "}";
    Event e{3, 1, 1000 + i, p};
    auto t = (*s)->Append({&e, 1});
    ASSERT_TRUE(t.ok());
    // One sync per record: later records then prove earlier ones were durable,
    // so damage before the last one is corruption, not a torn tail.
    ASSERT_TRUE((*s)->WaitDurable(*t).ok());
  }
}

TEST(HrcctlLog, VerifyGoodAndDamagedLogs) {
  testing::TempDir t(/*fast=*/true);
  std::string dir = t.path() + "/d";
  MakeLog(dir, 50);
  CtlRun good = Hrcctl("log verify " + dir);
  EXPECT_EQ(good.code, 0) << good.out;
  EXPECT_NE(good.out.find("ok: 50 valid records"), std::string::npos) << good.out;

  std::string seg = dir + "/wal/" + testing::SegmentFiles(dir)[0];
  std::string bytes = testing::ReadFile(seg);
  bytes[64 + 10 * 56 + 20] ^= 0x08;  // inside record 11 (56-byte records)
  testing::WriteFile(seg, bytes);
  CtlRun bad = Hrcctl("log verify " + dir);
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("CORRUPT: " + seg + " offset 624"), std::string::npos) << bad.out;
  CtlRun js = Hrcctl("log verify --json " + dir);
  EXPECT_EQ(js.code, 1);
  EXPECT_NE(js.out.find("\"ok\":false"), std::string::npos) << js.out;

  CtlRun missing = Hrcctl("log verify " + t.path() + "/nothing-here");
  EXPECT_EQ(missing.code, 2) << missing.out;

  // dump refuses the damaged log (exit 1); repair cuts it and says what it cut.
  EXPECT_EQ(Hrcctl("log dump " + dir).code, 1);
  CtlRun rep = Hrcctl("log repair " + dir);
  EXPECT_EQ(rep.code, 0) << rep.out;
  EXPECT_NE(rep.out.find("cut bytes [624, "), std::string::npos) << rep.out;
  // The repair is recorded after the cut: an operator_repair record (0x0304) at seq 11.
  EXPECT_NE(rep.out.find("recorded: operator_repair at seq 11"), std::string::npos) << rep.out;
  EXPECT_NE(rep.out.find("ends at seq 11"), std::string::npos) << rep.out;
  EXPECT_EQ(Hrcctl("log verify " + dir).code, 0);
}

// Issue 9, defect 8: verify exits 1 when durable evidence shows acknowledged records are
// missing (it exited 0 and called a truncation a torn tail "never acknowledged"); repair
// accepts the loss, records it, and the log then verifies and opens.
TEST(HrcctlLog, VerifyFailsOnMissingRecordsAndRepairRecordsTheCut) {
  testing::TempDir t(/*fast=*/true);
  std::string dir = t.path() + "/d";
  MakeLog(dir, 50);
  std::string seg = dir + "/wal/" + testing::SegmentFiles(dir)[0];
  ASSERT_EQ(::truncate(seg.c_str(), 64 + 30 * 56 + 20), 0);  // inside record 31
  CtlRun bad = Hrcctl("log verify " + dir);
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("CORRUPT: " + seg + " offset 1744"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("truncated"), std::string::npos) << bad.out;
  EXPECT_EQ(bad.out.find("were never acknowledged\nok"), std::string::npos) << bad.out;
  CtlRun rep = Hrcctl("log repair " + dir);
  EXPECT_EQ(rep.code, 0) << rep.out;
  EXPECT_NE(rep.out.find("extended from"), std::string::npos) << rep.out;
  EXPECT_NE(rep.out.find("recorded: operator_repair at seq 31"), std::string::npos) << rep.out;
  EXPECT_EQ(Hrcctl("log verify " + dir).code, 0);
  CtlRun dump = Hrcctl("log dump --json --canonical --from 31 " + dir);
  EXPECT_EQ(dump.code, 0) << dump.out;
  EXPECT_NE(dump.out.find("\"tool\":\"hrcctl log repair\""), std::string::npos) << dump.out;
  EXPECT_NE(dump.out.find("\"type\":772"), std::string::npos) << dump.out;
  EXPECT_EQ(Hrcctl("log repair " + dir).out.find("nothing to repair") == std::string::npos, false);
}

TEST(HrcctlLog, CanonicalDumpsOfTheSameInputsAreEqual) {
  testing::TempDir t(/*fast=*/true);
  MakeLog(t.path() + "/a", 20);
  MakeLog(t.path() + "/b", 20);
  CtlRun a = Hrcctl("log dump --json --canonical " + t.path() + "/a");
  CtlRun b = Hrcctl("log dump --json --canonical " + t.path() + "/b");
  ASSERT_EQ(a.code, 0) << a.out;
  EXPECT_EQ(a.out, b.out);  // different log ids, same records
  EXPECT_NE(a.out.find("{\"payload\":{\"i\":20},\"schema\":1,\"seq\":20,\"type\":3}"),
            std::string::npos)
      << a.out;
  CtlRun full_a = Hrcctl("log dump " + t.path() + "/a");
  CtlRun full_b = Hrcctl("log dump " + t.path() + "/b");
  EXPECT_NE(full_a.out, full_b.out);  // the non-canonical dump names the log id
  EXPECT_NE(full_a.out.find("wall_time_ns=1020"), std::string::npos) << full_a.out;
}

}  // namespace
}  // namespace hrc::store
