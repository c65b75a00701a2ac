// store/crash_child.cc — helper of crash_loop_test (issue 2, test 8): opens the
// store in argv[1] with policy `always`, then appends batches of 1-3 events
// forever, printing "ack <seq>" after each WaitDurable. The test kill -9s it.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "store/store.h"
#include "store/test_util.h"

namespace {
void Say(const std::string& line) {
  std::string l = line + "\n";
  const char* p = l.data();
  size_t n = l.size();
  while (n > 0) {
    ssize_t w = ::write(1, p, n);
    if (w <= 0) return;
    p += w;
    n -= static_cast<size_t>(w);
  }
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: store_crash_child DIR\n");
    return 2;
  }
  hrc::store::Options o;
  o.dir = argv[1];
  o.segment_bytes = 64 * 1024;
  o.max_payload_bytes = 4096;
  auto s = hrc::store::Store::Open(o);
  if (!s.ok()) {
    Say("error " + s.status().ToString());
    return 1;
  }
  Say("open " + std::to_string((*s)->last_seq()));
  for (uint64_t round = 0;; ++round) {
    uint64_t next = (*s)->last_seq() + 1;
    int k = 1 + static_cast<int>(round % 3);
    std::vector<std::string> payloads;
    for (int i = 0; i < k; ++i) payloads.push_back(hrc::store::testing::CrashPayload(next + i));
    std::vector<hrc::store::Event> batch;
    for (const auto& p : payloads) batch.push_back({1, 1, 0, p});
    auto t = (*s)->Append(batch);
    if (!t.ok() || *t != next + k - 1) {
      Say("error append");
      return 1;
    }
    if (!(*s)->WaitDurable(*t).ok()) {
      Say("error wait");
      return 1;
    }
    Say("ack " + std::to_string(*t));
  }
}
