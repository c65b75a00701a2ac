// store/writer_test.cc — appends, durability policies, group commit, errors.
// Issue 2 tests 1 (round trip across rolls) and 10 (EIO on fdatasync, ENOSPC).
#include "store/writer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <thread>

#include "store/file_system.h"
#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

using testing::PayloadFor;
using testing::ReadAll;
using testing::SmallOptions;
using testing::TempDir;

// Reopens the store of `o`: nothing cut by recovery, and exactly `sent` read back with
// seqs 1, 2, 3, ...
void ExpectReopenReadsBack(const Options& o, const std::vector<std::string>& sent) {
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)->last_seq(), sent.size());
  EXPECT_TRUE((*s)->recovery().cut.empty()) << (*s)->recovery().cut;
  auto recs = ReadAll(s->get());
  ASSERT_EQ(recs.size(), sent.size());
  for (size_t i = 0; i < recs.size(); ++i) {
    ASSERT_EQ(recs[i].seq, i + 1);
    ASSERT_EQ(recs[i].payload, sent[i]) << "seq " << i + 1;
  }
}

// Issue 2, test 1: payloads of 0, 1, max and max+1 bytes, across segment rolls;
// reopen and read back byte-identical.
TEST(Writer, Test1_RoundTripSizesAcrossRollsAndReopen) {
  for (uint32_t max : {4096u, 1u << 20}) {  // 1 MiB: a record larger than a 64 KiB segment
    TempDir dir;
    Options o = SmallOptions(dir.path());
    o.max_payload_bytes = max;
    std::vector<std::string> sent;
    {
      auto s = Store::Open(o);
      ASSERT_TRUE(s.ok()) << s.status().ToString();
      for (int round = 0; round < 40; ++round) {
        for (size_t len : {size_t{0}, size_t{1}, size_t{max}}) {
          if (max > 4096 && len == max && round % 10 != 0) continue;  // keep it small
          std::string p = PayloadFor(sent.size() + 1, len);
          Event e{static_cast<uint16_t>(round), static_cast<uint16_t>(len & 0xFFFF),
                  static_cast<int64_t>(round), p};
          auto t = (*s)->Append({&e, 1});
          ASSERT_TRUE(t.ok()) << t.status().ToString();
          sent.push_back(p);
        }
        std::string big(max + 1, 'x');
        Event e{1, 1, 1, big};
        auto t = (*s)->Append({&e, 1});
        ASSERT_FALSE(t.ok());
        EXPECT_EQ(t.status().code(), Code::kInvalidArgument);
        EXPECT_NE(t.status().message().find(std::to_string(max + 1)), std::string::npos);
      }
      ASSERT_TRUE((*s)->WaitDurable((*s)->last_seq()).ok());
      EXPECT_EQ((*s)->last_seq(), sent.size());
    }
    EXPECT_GE(testing::SegmentFiles(dir.path()).size(), 3u) << "expected segment rolls";
    ExpectReopenReadsBack(o, sent);
  }
}

// Appends are framed into chunks of at most 1 MiB (writer.cc): one batch of 3 MiB and a
// 1.5 MiB record make several chunks inside one segment and across a roll; all of it
// reads back byte-identical after a reopen, with nothing cut by recovery.
TEST(Writer, ChunksOfOneBatchAndOversizedRecordsRoundTrip) {
  TempDir dir;
  Options o = SmallOptions(dir.path());
  o.segment_bytes = 4u << 20;
  o.max_payload_bytes = 2u << 20;
  o.durability = Durability::kNone;
  std::vector<std::string> sent;
  {
    auto s = Store::Open(o);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    std::vector<std::string> payloads;
    for (int i = 0; i < 3000; ++i) payloads.push_back(PayloadFor(sent.size() + i + 1, 1000));
    std::vector<Event> batch;
    for (auto& p : payloads) batch.push_back(Event{7, 1, 0, p});
    auto t = (*s)->Append(batch);
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    sent.insert(sent.end(), payloads.begin(), payloads.end());
    for (size_t len : {size_t{1500} << 10, size_t{10}, size_t{1500} << 10, size_t{0}}) {
      std::string p = PayloadFor(sent.size() + 1, len);
      Event e{7, 2, 0, p};
      ASSERT_TRUE((*s)->Append({&e, 1}).ok());
      sent.push_back(p);
    }
    ASSERT_TRUE((*s)->WaitDurable((*s)->last_seq()).ok());
  }
  EXPECT_GE(testing::SegmentFiles(dir.path()).size(), 2u) << "expected a roll";
  ExpectReopenReadsBack(o, sent);
}

TEST(Writer, BatchIsAtomicAndConsecutive) {
  TempDir dir;
  auto s = Store::Open(SmallOptions(dir.path()));
  ASSERT_TRUE(s.ok());
  std::vector<std::string> payloads = {"a", "bb", "ccc"};
  std::vector<Event> batch;
  for (auto& p : payloads) batch.push_back(Event{1, 2, 3, p});
  auto t = (*s)->Append(batch);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, 3u);
  EXPECT_EQ((*s)->Append({}).status().code(), Code::kInvalidArgument);
  ASSERT_TRUE((*s)->WaitDurable(3).ok());
  auto recs = ReadAll(s->get());
  ASSERT_EQ(recs.size(), 3u);
  EXPECT_EQ(recs[2].payload, "ccc");
  EXPECT_EQ((*s)->WaitDurable(4).code(), Code::kInvalidArgument);
}

TEST(Writer, GroupCommitSharesSyncsAmongProducers) {
  TempDir dir;  // a real disk: fdatasync takes long enough for appends to pile up
  Options o = SmallOptions(dir.path());
  o.segment_bytes = 1 << 20;
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok());
  constexpr int kThreads = 8, kEach = 200;
  std::vector<std::thread> ts;
  std::atomic<int> bad{0};
  for (int t = 0; t < kThreads; ++t) {
    ts.emplace_back([&] {
      for (int i = 0; i < kEach; ++i) {
        Event e{1, 1, 1, "payload"};
        auto r = (*s)->Append({&e, 1});
        if (!r.ok() || !(*s)->WaitDurable(*r).ok()) ++bad;
        if ((*s)->durable_seq() < *r) ++bad;
      }
    });
  }
  for (auto& t : ts) t.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_EQ((*s)->durable_seq(), uint64_t{kThreads * kEach});
  EXPECT_EQ(ReadAll(s->get()).size(), size_t{kThreads * kEach});
  Stats st = (*s)->stats();
  EXPECT_EQ(st.synced_events, uint64_t{kThreads * kEach});
  EXPECT_LT(st.syncs, st.synced_events / 2) << "appends during a sync should share the next";
}

TEST(Writer, ReadersSeeOnlyDurableAndTail) {
  TempDir dir;
  auto s = Store::Open(SmallOptions(dir.path()));
  ASSERT_TRUE(s.ok());
  auto r = (*s)->ReadFrom(1);
  ASSERT_TRUE(r.ok());
  Record rec;
  auto more = (*r)->Next(&rec);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(*more);
  testing::AppendN(s->get(), 5, 10);
  for (uint64_t i = 1; i <= 5; ++i) {
    more = (*r)->Next(&rec);
    ASSERT_TRUE(more.ok() && *more) << more.status().ToString();
    EXPECT_EQ(rec.seq, i);
  }
  EXPECT_FALSE(*(*r)->Next(&rec));
  auto from3 = (*s)->ReadFrom(3);
  ASSERT_TRUE(from3.ok());
  ASSERT_TRUE(*(*from3)->Next(&rec));
  EXPECT_EQ(rec.seq, 3u);
  EXPECT_EQ((*s)->ReadFrom(7).status().code(), Code::kNotFound);
}

TEST(Writer, PoliciesBatchAndNoneBecomeDurable) {
  for (Durability d : {Durability::kBatch, Durability::kNone}) {
    TempDir dir;
    Options o = SmallOptions(dir.path());
    o.durability = d;
    o.batch_interval_ms = 5;
    o.batch_max_events = 10;
    {
      auto s = Store::Open(o);
      ASSERT_TRUE(s.ok());
      for (int i = 0; i < 25; ++i) {
        Event e{1, 1, i, "x"};
        ASSERT_TRUE((*s)->Append({&e, 1}).ok());
      }
      EXPECT_TRUE((*s)->WaitDurable(25, std::chrono::milliseconds(5000)).ok());
    }
    auto s = Store::Open(o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ((*s)->last_seq(), 25u);
  }
}

TEST(Writer, SecondOpenOfADirectoryIsRefusedByTheLock) {
  TempDir dir;
  auto a = Store::Open(SmallOptions(dir.path()));
  ASSERT_TRUE(a.ok());
  auto b = Store::Open(SmallOptions(dir.path()));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), Code::kAlreadyExists);
  EXPECT_NE(b.status().message().find("LOCK"), std::string::npos);
}

// Issue 2, test 10a: fdatasync fails once with EIO: nothing is acknowledged after
// it, the store stops, acknowledged data is intact after reopen.
TEST(Writer, Test10_FsyncEioIsFatal) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  Options o = SmallOptions("/d", &fs);
  {
    auto s = Store::Open(o);
    ASSERT_TRUE(s.ok());
    testing::AppendN(s->get(), 20, 50);
    fs.FailNext(MemFileSystem::Op::kSync, EIO);
    Event e{1, 1, 1, "lost?"};
    auto t = (*s)->Append({&e, 1});
    ASSERT_TRUE(t.ok());
    Status w = (*s)->WaitDurable(*t);
    EXPECT_EQ(w.code(), Code::kDataLoss) << w.ToString();
    EXPECT_EQ((*s)->durable_seq(), 20u);
    EXPECT_EQ((*s)->health().state, HealthState::kFailed);
    auto again = (*s)->Append({&e, 1});
    EXPECT_EQ(again.status().code(), Code::kDataLoss);
    EXPECT_EQ(ReadAll(s->get()).size(), 20u);  // reads still see the durable prefix
  }
  fs.PowerLoss(1);  // Linux may have dropped the dirty pages: anything unsynced is fair game
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  auto recs = ReadAll(s->get());
  ASSERT_GE(recs.size(), 20u);
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(recs[i].payload, PayloadFor(i + 1, 50));
}

// Issue 2, test 10b: ENOSPC while rolling a segment (nothing written yet):
// read-only, appends refused with a clear status, reads served.
TEST(Writer, Test10_EnospcAtRollMakesReadOnly) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  Options o = SmallOptions("/d", &fs);
  o.segment_bytes = 4096;
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok());
  testing::AppendN(s->get(), 10, 200);  // 2480 bytes: fits in the first segment
  fs.FailNext(MemFileSystem::Op::kAllocate, ENOSPC);
  uint64_t last = 0;
  for (int i = 0; i < 20; ++i) {
    std::string p(200, 'z');
    Event e{1, 1, 1, p};
    auto t = (*s)->Append({&e, 1});
    if (!t.ok()) {
      EXPECT_EQ(t.status().code(), Code::kResourceExhausted) << t.status().ToString();
      break;
    }
    last = *t;
    if (!(*s)->WaitDurable(*t).ok()) break;
  }
  ASSERT_GT(last, 0u);
  Status w = (*s)->WaitDurable(last);
  EXPECT_EQ(w.code(), Code::kResourceExhausted) << w.ToString();
  Health h = (*s)->health();
  EXPECT_EQ(h.state, HealthState::kReadOnly);
  EXPECT_NE(h.status.message().find("disk full"), std::string::npos) << h.status.ToString();
  Event e{1, 1, 1, "no"};
  EXPECT_EQ((*s)->Append({&e, 1}).status().code(), Code::kResourceExhausted);
  uint64_t durable = (*s)->durable_seq();
  EXPECT_GE(durable, 10u);
  EXPECT_EQ(ReadAll(s->get()).size(), durable);
}

// Issue 9, defect 7: disk full at a roll refuses whole batches. A batch that does not fit
// in the rest of the segment starts the next one, so when that cannot be allocated nothing
// of the batch is durable or in the log (its first records used to be written and synced
// into the old segment while the caller was told it failed), and health says "disk full".
TEST(Writer, DiskFullAtRollRefusesTheWholeBatch) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  Options o = SmallOptions("/d", &fs);
  o.segment_bytes = 4096;
  {
    auto s = Store::Open(o);
    ASSERT_TRUE(s.ok());
    testing::AppendN(s->get(), 10, 200);  // 64 + 10 * 248 = 2544 bytes; 6 more would fit
    fs.FailNext(MemFileSystem::Op::kAllocate, ENOSPC);
    std::vector<std::string> ps(8, std::string(200, 'b'));
    std::vector<Event> batch;
    for (const auto& p : ps) batch.push_back(Event{1, 1, 1, p});
    auto t = (*s)->Append(batch);
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    Status w = (*s)->WaitDurable(*t);
    EXPECT_EQ(w.code(), Code::kResourceExhausted) << w.ToString();
    EXPECT_EQ((*s)->durable_seq(), 10u);
    Health h = (*s)->health();
    EXPECT_EQ(h.state, HealthState::kReadOnly);
    EXPECT_EQ(h.status.message().rfind("disk full: ", 0), 0u) << h.status.message();
    EXPECT_EQ(ReadAll(s->get()).size(), 10u);
  }
  auto s = Store::Open(o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)->last_seq(), 10u) << "records of the refused batch reached the log";
}

TEST(Writer, Test10_EnospcOnFirstSegmentOpensReadOnly) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  fs.FailNext(MemFileSystem::Op::kAllocate, ENOSPC);
  auto s = Store::Open(SmallOptions("/d", &fs));
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)->health().state, HealthState::kReadOnly);
  Event e{1, 1, 1, "no"};
  EXPECT_EQ((*s)->Append({&e, 1}).status().code(), Code::kResourceExhausted);
}

TEST(Writer, WriteErrorIsFatal) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/d").ok());
  auto s = Store::Open(SmallOptions("/d", &fs));
  ASSERT_TRUE(s.ok());
  testing::AppendN(s->get(), 3, 10);
  fs.FailNext(MemFileSystem::Op::kWrite, EIO);
  Event e{1, 1, 1, "x"};
  auto t = (*s)->Append({&e, 1});
  ASSERT_TRUE(t.ok());
  EXPECT_EQ((*s)->WaitDurable(*t).code(), Code::kDataLoss);
  EXPECT_EQ((*s)->durable_seq(), 3u);
}

}  // namespace
}  // namespace hrc::store
