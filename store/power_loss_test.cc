// store/power_loss_test.cc — issue 2, test 9: the store on MemFileSystem, power
// cut at a seeded random file operation. Of what was written since the last
// sync, an arbitrary subset of 512-byte sectors survives (the rest zeros or
// garbage); creates and renames not followed by a directory fsync may vanish.
// Over many seeded trials every acknowledged event survives and recovery never
// refuses.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <random>
#include <map>
#include <thread>

#include "store/file_system.h"
#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

using testing::PayloadFor;
using testing::ReadAll;
using testing::SmallOptions;

// One trial: `producers` threads append until the power goes; returns the acked seqs.
std::map<uint64_t, std::string> RunUntilPowerCut(MemFileSystem* fs, const Options& o,
                                                 std::mt19937_64* rng, int producers) {
  std::map<uint64_t, std::string> acked;  // seq → payload
  std::mutex mu;
  auto s = Store::Open(o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return acked;
  fs->CrashAfter(1 + (*rng)() % 120);
  std::vector<std::thread> ts;
  for (int p = 0; p < producers; ++p) {
    ts.emplace_back([&, p] {
      for (int i = 0; i < 400; ++i) {
        std::string payload = PayloadFor(static_cast<uint64_t>(p * 1000 + i), (i * 37 + p) % 300);
        Event e{static_cast<uint16_t>(p), 1, 0, payload};
        auto t = (*s)->Append({&e, 1});
        if (!t.ok()) return;
        if (!(*s)->WaitDurable(*t).ok()) return;
        std::lock_guard<std::mutex> l(mu);
        acked.emplace(*t, payload);
      }
    });
  }
  for (auto& t : ts) t.join();
  return acked;
}

TEST(PowerLoss, Test9_AcknowledgedEventsSurviveAndRecoveryNeverRefuses) {
  const char* soak = std::getenv("HRC_SOAK");
  const int kTrials = soak && *soak == '1' ? 3000 : 300;
  int with_cut = 0, with_acks = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::mt19937_64 rng(1000 + trial);
    MemFileSystem fs;
    ASSERT_TRUE(fs.MkDir("/d").ok());
    Options o = SmallOptions("/d", &fs);
    o.segment_bytes = 4096;  // rolls every ~12 records: crashes land inside rolls too
    // Sessions: each runs until a power cut; acknowledged seqs accumulate.
    std::map<uint64_t, std::string> acked;  // over all sessions of this trial
    for (int session = 0; session < 3; ++session) {
      auto got = RunUntilPowerCut(&fs, o, &rng, 1 + trial % 3);
      fs.PowerLoss(rng());
      auto s = Store::Open(o);
      ASSERT_TRUE(s.ok()) << "recovery refused after a power cut: " << s.status().ToString();
      if (!(*s)->recovery().cut.empty()) ++with_cut;
      auto recs = ReadAll(s->get());  // the reader checks seq continuity and CRCs
      for (size_t i = 0; i < recs.size(); ++i) ASSERT_EQ(recs[i].seq, i + 1);
      acked.insert(got.begin(), got.end());
      for (const auto& [seq, payload] : acked) {
        ASSERT_LE(seq, recs.size()) << "acknowledged seq " << seq << " lost; session " << session
                                    << ", recovery: " << (*s)->recovery().cut;
        ASSERT_EQ(recs[seq - 1].payload, payload) << "acknowledged seq " << seq << " changed";
      }
      with_acks += got.empty() ? 0 : 1;
    }
  }
  EXPECT_GT(with_acks, kTrials);  // most sessions acknowledged something before the cut
  EXPECT_GT(with_cut, 10);        // and torn tails were really produced and cut
}

}  // namespace
}  // namespace hrc::store
