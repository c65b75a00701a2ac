// store/crash_loop_test.cc — issue 2, test 8: a child process appends with
// policy `always` and prints each acknowledged seq; the parent kill -9s it at
// seeded random moments (including during open and recovery), reopens, and
// checks that every acknowledged seq is present, with its bytes, and the log is
// gapless. 200 rounds by default, 2000 with HRC_SOAK=1.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <random>
#include <sstream>
#include <thread>

#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

struct RoundResult {
  uint64_t max_ack = 0;
  int acks = 0;
  std::string error;
};

// Starts the child and kill -9s it `delay_us` after it started (after_open =
// false: the kill may land in exec, open or recovery) or after it printed "open".
RoundResult RunAndKill(const std::string& child, const std::string& dir, int delay_us,
                       bool after_open) {
  RoundResult r;
  int fds[2];
  if (::pipe(fds) != 0) {
    r.error = "pipe failed";
    return r;
  }
  pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl(child.c_str(), child.c_str(), dir.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  if (after_open) {
    while (out.find('\n') == std::string::npos && (n = ::read(fds[0], buf, 1)) > 0) {
      out.append(buf, static_cast<size_t>(n));
    }
  }
  std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
  ::kill(pid, SIGKILL);
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) r.error = "child exited by itself (" + std::to_string(WEXITSTATUS(status)) + ")";
  std::istringstream in(out);
  std::string word;
  uint64_t v;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    ls >> word;
    // Only whole lines count: the child may be killed mid-write of a line.
    if (word == "ack" && (ls >> v) && in.good()) {
      r.max_ack = std::max(r.max_ack, v);
      ++r.acks;
    } else if (word == "error") {
      r.error = line;
    }
  }
  return r;
}

TEST(CrashLoop, Test8_KillNineNeverLosesAnAcknowledgedEvent) {
  const char* child = std::getenv("HRC_CRASH_CHILD");
  ASSERT_NE(child, nullptr) << "HRC_CRASH_CHILD must name the store_crash_child binary";
  const char* soak = std::getenv("HRC_SOAK");
  const int rounds = soak && *soak == '1' ? 2000 : 200;
  testing::TempDir dir;
  std::string data = dir.path() + "/data";
  std::mt19937_64 rng(20261214);
  uint64_t max_ack = 0;
  int total_acks = 0, rounds_with_acks = 0;
  for (int round = 0; round < rounds; ++round) {
    bool after_open = rng() % 4 != 0;
    int delay_us = static_cast<int>(rng() % (after_open ? 20000 : 30000));
    RoundResult r = RunAndKill(child, data, delay_us, after_open);
    ASSERT_TRUE(r.error.empty()) << "round " << round << ": " << r.error;
    max_ack = std::max(max_ack, r.max_ack);
    total_acks += r.acks;
    rounds_with_acks += r.acks > 0 ? 1 : 0;
    // Check with a read-only open (changes nothing; the next child recovers).
    Options o;
    o.dir = data;
    o.segment_bytes = 64 * 1024;
    o.max_payload_bytes = 4096;
    o.read_only = true;
    auto s = Store::Open(o);
    if (!s.ok() && s.status().code() == Code::kNotFound) continue;  // killed before mkdir
    ASSERT_TRUE(s.ok()) << "round " << round << ": " << s.status().ToString();
    ASSERT_GE((*s)->last_seq(), max_ack) << "round " << round << ": acknowledged seq lost";
    if (round % 20 == 19 || round + 1 == rounds) {  // full read-back now and then
      auto recs = testing::ReadAll(s->get());
      ASSERT_EQ(recs.size(), (*s)->last_seq());
      for (size_t i = 0; i < recs.size(); ++i) {
        ASSERT_EQ(recs[i].seq, i + 1);
        ASSERT_EQ(recs[i].payload, testing::CrashPayload(i + 1)) << "seq " << i + 1;
      }
    }
  }
  std::printf("crash loop: %d rounds, %d acknowledged batches, last acknowledged seq %llu, %d "
              "rounds with acks\n",
              rounds, total_acks, static_cast<unsigned long long>(max_ack), rounds_with_acks);
  EXPECT_GT(rounds_with_acks, rounds / 4) << "the kills came too early to test anything";
}

}  // namespace
}  // namespace hrc::store
