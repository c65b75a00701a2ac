// store/snapshot_test.cc — snapshots. Issue 2 test 11: a crash at each step of
// writing a snapshot, and a corrupt newest snapshot: lookup falls back to the
// previous one, with the same state.
#include "store/snapshot.h"

#include <gtest/gtest.h>

#include "store/file_system.h"
#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

using testing::AppendN;
using testing::SmallOptions;

Snapshot Make(const std::string& key, uint64_t seq, char fill) {
  Snapshot s;
  s.key = key;
  s.seq = seq;
  s.state_hash.fill(static_cast<uint8_t>(fill));
  s.bytes = std::string(100 + seq, fill);
  return s;
}

void ExpectSame(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.state_hash, b.state_hash);
  EXPECT_EQ(a.bytes, b.bytes);
}

TEST(Snapshot, EncodeDecodeAndEveryCorruptionIsRejected) {
  LogId id;
  id.bytes.fill(3);
  Snapshot s = Make("model:abc", 42, 'q');
  std::string b = EncodeSnapshot(s, id);
  Snapshot out;
  LogId oid;
  ASSERT_TRUE(DecodeSnapshot(b, "x", &out, &oid).ok());
  ExpectSame(s, out);
  EXPECT_EQ(oid, id);
  for (size_t i = 0; i < b.size(); i += 3) {
    std::string bad = b;
    bad[i] = static_cast<char>(bad[i] ^ 0x10);
    EXPECT_FALSE(DecodeSnapshot(bad, "x", &out, &oid).ok()) << i;
  }
  for (size_t n = 0; n < b.size(); n += 7) {
    EXPECT_FALSE(DecodeSnapshot(b.substr(0, n), "x", &out, &oid).ok()) << n;
  }
}

TEST(Snapshot, NewestMatchingKeyWinsAndSeqAboveLogIsSkipped) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  auto s = Store::Open(SmallOptions("/d", &fs));
  ASSERT_TRUE(s.ok());
  AppendN(s->get(), 20, 10);
  ASSERT_TRUE((*s)->WriteSnapshot(Make("k1", 5, 'a')).ok());
  ASSERT_TRUE((*s)->WriteSnapshot(Make("k2", 10, 'b')).ok());
  ASSERT_TRUE((*s)->WriteSnapshot(Make("k1", 15, 'c')).ok());
  EXPECT_EQ((*s)->WriteSnapshot(Make("k1", 21, 'd')).code(), Code::kInvalidArgument);
  auto k1 = (*s)->LatestSnapshot("k1");
  ASSERT_TRUE(k1.ok() && k1->has_value());
  ExpectSame(**k1, Make("k1", 15, 'c'));
  auto k2 = (*s)->LatestSnapshot("k2");
  ASSERT_TRUE(k2.ok() && k2->has_value());
  EXPECT_EQ((*k2)->seq, 10u);
  auto none = (*s)->LatestSnapshot("other");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
}

// Issue 2, test 11a: power cut at each file operation of WriteSnapshot.
TEST(Snapshot, Test11_CrashAtEachStepFallsBackOrFindsTheNewOne) {
  const Snapshot old_snap = Make("key", 5, 'o');
  const Snapshot new_snap = Make("key", 10, 'n');
  bool completed = false;
  for (uint64_t step = 0; !completed && step < 50; ++step) {
    SCOPED_TRACE("crash after " + std::to_string(step) + " operations");
    for (uint64_t seed = 0; seed < 8; ++seed) {
      MemFileSystem fs;
      ASSERT_TRUE(fs.MkDir("/d").ok());
      Options o = SmallOptions("/d", &fs);
      bool ok = false;
      {
        auto s = Store::Open(o);
        ASSERT_TRUE(s.ok());
        AppendN(s->get(), 12, 10);
        ASSERT_TRUE((*s)->WriteSnapshot(old_snap).ok());
        fs.CrashAfter(step);
        ok = (*s)->WriteSnapshot(new_snap).ok();
      }
      if (ok) completed = true;
      fs.PowerLoss(seed * 7919 + step);
      auto s = Store::Open(o);
      ASSERT_TRUE(s.ok()) << s.status().ToString();
      auto got = (*s)->LatestSnapshot("key");
      ASSERT_TRUE(got.ok());
      ASSERT_TRUE(got->has_value()) << "the old snapshot was durable and must be found";
      if (ok) {
        ExpectSame(**got, new_snap);  // acknowledged: must survive
      } else if ((*got)->seq == 5) {
        ExpectSame(**got, old_snap);
      } else {
        ExpectSame(**got, new_snap);
      }
    }
  }
  EXPECT_TRUE(completed) << "WriteSnapshot never finished within 50 operations";
}

// Issue 9, defect 8: a snapshot is durable evidence that its seq was reached (a later
// open refuses a log that ends before it), so with policy `none` writing one first syncs
// the records it covers: a power loss after it never leaves it beyond the log's end.
TEST(Snapshot, PolicyNoneSyncsTheRecordsASnapshotCovers) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    MemFileSystem fs;
    ASSERT_TRUE(fs.MkDir("/d").ok());
    Options o = SmallOptions("/d", &fs);
    o.durability = Durability::kNone;
    {
      auto s = Store::Open(o);
      ASSERT_TRUE(s.ok());
      AppendN(s->get(), 40, 10);
      ASSERT_TRUE((*s)->WriteSnapshot(Make("key", 40, 's')).ok());
      fs.CrashAfter(0);  // the power goes before the store's own shutdown sync
    }
    fs.PowerLoss(seed);
    auto s = Store::Open(o);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ((*s)->last_seq(), 40u);
  }
}

// Issue 2, test 11b: a corrupt newest snapshot: falls back to the older one.
TEST(Snapshot, Test11_CorruptNewestFallsBack) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  auto s = Store::Open(SmallOptions("/d", &fs));
  ASSERT_TRUE(s.ok());
  AppendN(s->get(), 12, 10);
  ASSERT_TRUE((*s)->WriteSnapshot(Make("key", 5, 'o')).ok());
  ASSERT_TRUE((*s)->WriteSnapshot(Make("key", 10, 'n')).ok());
  auto names = fs.List("/d/snap");
  ASSERT_TRUE(names.ok());
  ASSERT_EQ(names->size(), 2u);
  std::string newest = "/d/snap/" + names->back();
  std::string bytes = *fs.Peek(newest);
  bytes[bytes.size() / 2] ^= 0x01;
  fs.Poke(newest, bytes);
  auto got = (*s)->LatestSnapshot("key");
  ASSERT_TRUE(got.ok() && got->has_value());
  ExpectSame(**got, Make("key", 5, 'o'));
  fs.Poke(newest, bytes.substr(0, 10));  // truncated
  got = (*s)->LatestSnapshot("key");
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ((*got)->seq, 5u);
}

TEST(Snapshot, KeepsOnlyTheNewestFew) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  auto s = Store::Open(SmallOptions("/d", &fs));
  ASSERT_TRUE(s.ok());
  AppendN(s->get(), 10, 10);
  for (uint64_t q = 1; q <= 10; ++q) ASSERT_TRUE((*s)->WriteSnapshot(Make("k", q, 'x')).ok());
  auto names = fs.List("/d/snap");
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(names->size(), 4u);
}

}  // namespace
}  // namespace hrc::store
