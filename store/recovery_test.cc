// store/recovery_test.cc — what open does with damaged logs.
// Issue 2 tests 2 (truncation sweep), 3 (zeroed sectors), 4 (bit flips),
// 6 (splice, reorder, duplicate, foreign segment), 7 (missing segment, seq gap,
// stray temp files).
#include "store/recovery.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "store/record.h"
#include "store/segment.h"
#include "store/store.h"
#include "store/test_util.h"

namespace hrc::store {
namespace {

namespace fs = std::filesystem;
using testing::AppendN;
using testing::PayloadFor;
using testing::ReadAll;
using testing::ReadFile;
using testing::SegmentFiles;
using testing::SmallOptions;
using testing::TempDir;
using testing::WriteFile;

constexpr size_t kLen = 40;  // 88-byte records
constexpr uint64_t kRec = RecordSize(kLen);

// A log of n records of kLen bytes: groups of 50 per sync, the last 5 one
// sync each, so every record but the last has a later one written after it was
// durable (the records' synced_seq hint), which is what lets open tell
// corruption from a torn write.
void MakeLog(const std::string& dir, int n) {
  auto s = Store::Open(SmallOptions(dir));
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  int bulk = std::max(0, n - 5);
  for (int done = 0; done < bulk;) {
    int k = std::min(50, bulk - done);
    std::vector<std::string> ps;
    for (int i = 0; i < k; ++i) ps.push_back(PayloadFor(done + i + 1, kLen));
    std::vector<Event> batch;
    for (const auto& p : ps) batch.push_back(Event{7, 1, 0, p});
    auto t = (*s)->Append(batch);
    ASSERT_TRUE(t.ok());
    ASSERT_TRUE((*s)->WaitDurable(*t).ok());
    done += k;
  }
  AppendN(s->get(), n - bulk, kLen);
}

void CopyDir(const std::string& from, const std::string& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
}

std::string SegPath(const std::string& dir, const std::string& name) {
  return dir + "/wal/" + name;
}

// Opens, checks records 1..n are there with the right payloads.
void ExpectPrefix(const std::string& dir, uint64_t n) {
  auto s = Store::Open(SmallOptions(dir));
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ((*s)->last_seq(), n);
  auto recs = ReadAll(s->get());
  ASSERT_EQ(recs.size(), n);
  for (uint64_t i = 0; i < n; ++i) ASSERT_EQ(recs[i].payload, PayloadFor(i + 1, kLen));
}

// Opens a damaged log; must refuse, name the file and an offset; same twice.
void ExpectRefused(const std::string& dir, const std::string& file, const std::string& what) {
  auto a = Store::Open(SmallOptions(dir));
  ASSERT_FALSE(a.ok()) << what;
  EXPECT_EQ(a.status().code(), Code::kDataLoss) << what;
  EXPECT_NE(a.status().message().find(file), std::string::npos)
      << what << ": " << a.status().message();
  EXPECT_NE(a.status().message().find("offset"), std::string::npos) << a.status().message();
  auto b = Store::Open(SmallOptions(dir));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(a.status().message(), b.status().message()) << "verdict must be stable";
}

// Issue 2, test 2: tear the last segment at every byte offset of its last two records
// (the bytes from there on read as zeros, as after a crash): open recovers the longest
// whole prefix, then keeps new appends. (Truncating the file instead is not a crash:
// issue 9, defect 8, below.)
TEST(Recovery, Test2_TearAtEveryOffsetOfLastTwoRecords) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  MakeLog(good, 30);
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 1u);
  uint64_t end = kSegmentHeaderSize + 30 * kRec;
  std::string work = base.path() + "/work";
  for (uint64_t cut = end - 2 * kRec; cut < end; ++cut) {
    CopyDir(good, work);
    std::string b = ReadFile(SegPath(work, segs[0]));
    std::fill(b.begin() + static_cast<std::ptrdiff_t>(cut), b.begin() + end, '\0');
    WriteFile(SegPath(work, segs[0]), b);
    uint64_t whole = (cut - kSegmentHeaderSize) / kRec;
    {
      auto s = Store::Open(SmallOptions(work));
      ASSERT_TRUE(s.ok()) << "cut at " << cut << ": " << s.status().ToString();
      ASSERT_EQ((*s)->last_seq(), whole) << "cut at " << cut;
      if (cut % kRec != kSegmentHeaderSize % kRec) {
        EXPECT_FALSE((*s)->recovery().cut.empty()) << "cut at " << cut;
      }
      std::vector<std::string> ps = {PayloadFor(whole + 1, kLen), PayloadFor(whole + 2, kLen)};
      std::vector<Event> batch = {{7, 1, 0, ps[0]}, {7, 1, 0, ps[1]}};
      auto t = (*s)->Append(batch);
      ASSERT_TRUE(t.ok());
      ASSERT_TRUE((*s)->WaitDurable(*t).ok());
    }
    ExpectPrefix(work, whole + 2);
  }
}

// Issue 2, test 3: zeroed sectors in the last record: torn, handled as in test 2.
TEST(Recovery, Test3_ZeroedSectorsInLastRecordAreTorn) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  constexpr size_t kBig = 3000;
  {
    auto s = Store::Open(SmallOptions(good));
    ASSERT_TRUE(s.ok());
    AppendN(s->get(), 10, kLen);
    std::string p = PayloadFor(11, kBig);
    Event e{7, 1, 0, p};
    ASSERT_TRUE((*s)->WaitDurable(*(*s)->Append({&e, 1})).ok());
  }
  auto segs = SegmentFiles(good);
  uint64_t start = kSegmentHeaderSize + 10 * kRec, stop = start + RecordSize(kBig);
  std::string work = base.path() + "/work";
  int trials = 0;
  for (uint64_t sector = start / 512; sector * 512 < stop; ++sector) {
    uint64_t from = std::max<uint64_t>(sector * 512, start);
    CopyDir(good, work);
    std::string bytes = ReadFile(SegPath(work, segs[0]));
    for (uint64_t i = from; i < std::min<uint64_t>(sector * 512 + 512, stop); ++i) bytes[i] = 0;
    WriteFile(SegPath(work, segs[0]), bytes);
    {
      auto s = Store::Open(SmallOptions(work));
      ASSERT_TRUE(s.ok()) << "sector " << sector << ": " << s.status().ToString();
      EXPECT_EQ((*s)->last_seq(), 10u);
      EXPECT_FALSE((*s)->recovery().cut.empty());
      AppendN(s->get(), 2, kLen);
    }
    ExpectPrefix(work, 12);
    // The cut bytes were kept.
    bool broken = false;
    for (const auto& e : fs::directory_iterator(work + "/wal")) {
      broken = broken || e.path().extension() == ".broken";
    }
    EXPECT_TRUE(broken);
    ++trials;
  }
  EXPECT_GE(trials, 6);
}

// Issue 2, test 4: bit flips in sealed segments and in the last segment before
// its tail: open refuses, names file and offset, the same verdict twice.
TEST(Recovery, Test4_BitFlipsRefuseWithFileAndOffset) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  MakeLog(good, 1600);  // 64 KiB segments hold 744 records: three segments
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 3u);
  std::string work = base.path() + "/work";
  int trials = 0;
  for (size_t si = 0; si < segs.size(); ++si) {
    std::string orig = ReadFile(SegPath(good, segs[si]));
    bool last = si + 1 == segs.size();
    uint64_t records = last ? 1600 - 2 * 744 : 744;
    // Sealed: header, records and the zero space after them. Last: header and
    // every record but the last (the last one is the torn-write case).
    uint64_t limit = last ? kSegmentHeaderSize + (records - 1) * kRec : orig.size();
    for (uint64_t off = 0; off < limit; off += (off < 4096 ? 37 : 1999)) {
      CopyDir(good, work);
      std::string bytes = orig;
      bytes[off] = static_cast<char>(bytes[off] ^ (1 << (off % 8)));
      WriteFile(SegPath(work, segs[si]), bytes);
      ExpectRefused(work, segs[si], "flip at " + segs[si] + ":" + std::to_string(off));
      ++trials;
    }
  }
  EXPECT_GT(trials, 300);
}

TEST(Recovery, BitFlipInTheVeryLastRecordIsCutAsTorn) {
  TempDir base(/*fast=*/true);
  std::string dir = base.path() + "/d";
  MakeLog(dir, 20);
  auto segs = SegmentFiles(dir);
  std::string bytes = ReadFile(SegPath(dir, segs[0]));
  bytes[kSegmentHeaderSize + 19 * kRec + 50] ^= 4;
  WriteFile(SegPath(dir, segs[0]), bytes);
  ExpectPrefix(dir, 19);  // outside the crash model, documented in docs/log-format.md
}

void SwapRecords(std::string* b, uint64_t i, uint64_t j) {
  std::string a = b->substr(kSegmentHeaderSize + i * kRec, kRec);
  std::string c = b->substr(kSegmentHeaderSize + j * kRec, kRec);
  b->replace(kSegmentHeaderSize + i * kRec, kRec, c);
  b->replace(kSegmentHeaderSize + j * kRec, kRec, a);
}

// Issue 2, test 6: spliced, reordered, duplicated records; a segment of another log.
TEST(Recovery, Test6_SpliceReorderDuplicateForeignSegment) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good", other = base.path() + "/other";
  MakeLog(good, 1000);
  MakeLog(other, 1000);
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 2u);
  std::string work = base.path() + "/work";
  std::string s0 = ReadFile(SegPath(good, segs[0]));
  std::string s1 = ReadFile(SegPath(good, segs[1]));
  struct Case {
    std::string name;
    size_t seg;
    std::string bytes;
  };
  std::vector<Case> cases;
  {  // reordered: two records swapped, in a sealed and in the last segment
    std::string b = s0;
    SwapRecords(&b, 100, 101);
    cases.push_back({"reorder sealed", 0, b});
    b = s1;
    SwapRecords(&b, 10, 11);
    cases.push_back({"reorder last", 1, b});
  }
  {  // duplicated: record 50 written again over record 51; the last record repeated at the end
    std::string b = s0;
    b.replace(kSegmentHeaderSize + 51 * kRec, kRec, b.substr(kSegmentHeaderSize + 50 * kRec, kRec));
    cases.push_back({"duplicate", 0, b});
    b = s1;
    uint64_t n = 1000 - 744;
    b.replace(kSegmentHeaderSize + n * kRec, kRec,
              b.substr(kSegmentHeaderSize + (n - 1) * kRec, kRec));
    cases.push_back({"duplicate at the tail", 1, b});
  }
  {  // spliced: the same seq's record from another log (valid header, other chain)
    std::string o0 = ReadFile(SegPath(other, SegmentFiles(other)[0]));
    std::string b = s0;
    b.replace(kSegmentHeaderSize + 200 * kRec, kRec,
              o0.substr(kSegmentHeaderSize + 200 * kRec, kRec));
    cases.push_back({"splice from another log", 0, b});
  }
  {  // a whole segment of another log with the same name
    cases.push_back({"foreign segment", 1, ReadFile(SegPath(other, SegmentFiles(other)[1]))});
  }
  for (const auto& c : cases) {
    CopyDir(good, work);
    WriteFile(SegPath(work, segs[c.seg]), c.bytes);
    ExpectRefused(work, segs[c.seg], c.name);
    auto v = Verify(work);
    ASSERT_TRUE(v.ok());
    EXPECT_FALSE(v->ok()) << c.name;
  }
}

// Issue 2, test 7: missing middle segment and seq gap refused; stray temp files cleaned.
TEST(Recovery, Test7_MissingSegmentGapAndTempFiles) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  MakeLog(good, 1600);
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 3u);
  std::string work = base.path() + "/work";
  CopyDir(good, work);
  fs::remove(SegPath(work, segs[1]));
  ExpectRefused(work, segs[2], "missing middle segment");
  {
    auto a = Store::Open(SmallOptions(work));
    std::string want = "expected first seq " + std::to_string(*ParseSegmentName(segs[1]));
    EXPECT_NE(a.status().message().find(want), std::string::npos) << a.status().message();
  }
  // A gap inside a segment: record 300 removed, the rest shifted down.
  CopyDir(good, work);
  std::string b = ReadFile(SegPath(work, segs[0]));
  b.erase(kSegmentHeaderSize + 299 * kRec, kRec);
  b.append(kRec, '\0');
  WriteFile(SegPath(work, segs[0]), b);
  ExpectRefused(work, segs[0], "seq gap");
  {
    auto a = Store::Open(SmallOptions(work));
    EXPECT_NE(a.status().message().find("expected seq 300, found seq 301"), std::string::npos)
        << a.status().message();
  }
  // Stray temp files from a crash (a half-made segment, a half-written snapshot).
  CopyDir(good, work);
  WriteFile(work + "/wal/00000000000000001601.seg.tmp", "half");
  WriteFile(work + "/snap/00000000000000000010-00000000.snap.tmp", "half");
  {
    auto s = Store::Open(SmallOptions(work));
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ((*s)->last_seq(), 1600u);
    EXPECT_EQ((*s)->recovery().removed_temp.size(), 2u);
  }
  EXPECT_FALSE(fs::exists(work + "/wal/00000000000000001601.seg.tmp"));
  EXPECT_FALSE(fs::exists(work + "/snap/00000000000000000010-00000000.snap.tmp"));
}

TEST(Recovery, VerifyReportsEveryProblemAndRepairCutsThem) {
  TempDir base(/*fast=*/true);
  std::string dir = base.path() + "/d";
  MakeLog(dir, 1600);
  auto segs = SegmentFiles(dir);
  std::string b0 = ReadFile(SegPath(dir, segs[0]));
  b0[kSegmentHeaderSize + 10 * kRec + 60] ^= 1;
  WriteFile(SegPath(dir, segs[0]), b0);
  std::string b1 = ReadFile(SegPath(dir, segs[1]));
  b1[kSegmentHeaderSize + 5 * kRec + 60] ^= 1;
  WriteFile(SegPath(dir, segs[1]), b1);
  auto v = Verify(dir);
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(v->ok());
  ASSERT_GE(v->problems.size(), 2u);
  EXPECT_EQ(v->problems[0].file, "wal/" + segs[0]);
  EXPECT_EQ(v->problems[0].offset, kSegmentHeaderSize + 10 * kRec);
  EXPECT_EQ(v->last_seq, 10u);
  auto cuts = Repair(dir);
  ASSERT_TRUE(cuts.ok()) << cuts.status().ToString();
  // Cut in segment 0, segments 1 and 2 moved aside, wal/NEWEST now names segment 0.
  EXPECT_EQ(cuts->size(), 4u);
  ExpectPrefix(dir, 10);
  auto v2 = Verify(dir);
  ASSERT_TRUE(v2.ok());
  EXPECT_TRUE(v2->ok());
  EXPECT_TRUE(v2->problems.empty());
}

// Issue 9, defect 8: durable evidence that acknowledged records are missing refuses the
// open (kDataLoss naming the file, the offset and the evidence) and fails verify; repair
// accepts the loss on the operator's word. Each of these opened silently before.

void ExpectDataLoss(const std::string& dir, const std::string& file, const std::string& evidence,
                    const std::string& what) {
  auto a = Store::Open(SmallOptions(dir));
  ASSERT_FALSE(a.ok()) << what << ": opened with last seq " << (*a)->last_seq();
  EXPECT_EQ(a.status().code(), Code::kDataLoss) << what;
  const std::string m = a.status().message();
  EXPECT_NE(m.find(file), std::string::npos) << what << ": " << m;
  EXPECT_NE(m.find("offset"), std::string::npos) << what << ": " << m;
  EXPECT_NE(m.find(evidence), std::string::npos) << what << ": " << m;
  EXPECT_NE(m.find("hrcctl log repair"), std::string::npos) << what << ": " << m;
  auto v = Verify(dir);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_FALSE(v->ok()) << what << ": verify says ok";
}

// Repairs dir, then opens it: it must end at `last` and take new appends.
void ExpectRepairedTo(const std::string& dir, uint64_t last) {
  auto cuts = Repair(dir);
  ASSERT_TRUE(cuts.ok()) << cuts.status().ToString();
  EXPECT_FALSE(cuts->empty());
  auto v = Verify(dir);
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->ok()) << (v->problems.empty() ? "" : v->problems[0].what);
  {
    auto s = Store::Open(SmallOptions(dir));
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ((*s)->last_seq(), last);
    AppendN(s->get(), 3, kLen);
  }
  auto s = Store::Open(SmallOptions(dir));
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ((*s)->last_seq(), last + 3);
}

TEST(DataLoss, TruncationInsideAcknowledgedRecordsIsRefusedThenRepaired) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  MakeLog(good, 300);
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 1u);
  const uint64_t end = kSegmentHeaderSize + 300 * kRec;
  std::string work = base.path() + "/work";
  // 20 truncations spread over the acknowledged records (mid-record and on boundaries),
  // and one just past the last record (no record lost, but the file shrank).
  std::vector<uint64_t> cuts;
  for (int i = 0; i < 20; ++i)
    cuts.push_back(kSegmentHeaderSize + (end - kSegmentHeaderSize) * i / 20 + (i % 2) * 13);
  cuts.push_back(end);
  for (uint64_t cut : cuts) {
    CopyDir(good, work);
    ASSERT_EQ(::truncate(SegPath(work, segs[0]).c_str(), static_cast<off_t>(cut)), 0);
    ExpectDataLoss(work, segs[0], "truncated", "truncated at " + std::to_string(cut));
  }
  // Repair cuts the partial record and accepts the end.
  CopyDir(good, work);
  uint64_t cut = kSegmentHeaderSize + 100 * kRec + 20;
  ASSERT_EQ(::truncate(SegPath(work, segs[0]).c_str(), static_cast<off_t>(cut)), 0);
  ExpectRepairedTo(work, 100);
}

TEST(DataLoss, DeletingTheLastOfThreeSegmentsIsRefusedThenRepaired) {
  TempDir base(/*fast=*/true);
  std::string good = base.path() + "/good";
  MakeLog(good, 1600);
  auto segs = SegmentFiles(good);
  ASSERT_EQ(segs.size(), 3u);
  std::string work = base.path() + "/work";
  CopyDir(good, work);
  fs::remove(SegPath(work, segs[2]));
  ExpectDataLoss(work, segs[2], "missing", "last of three segments deleted");
  uint64_t last = *ParseSegmentName(segs[2]) - 1;
  ExpectRepairedTo(work, last);
  // Every segment deleted: refused too (not a fresh log).
  CopyDir(good, work);
  for (const auto& s : segs) fs::remove(SegPath(work, s));
  ExpectDataLoss(work, segs[2], "no segment", "every segment deleted");
}

TEST(DataLoss, SnapshotBeyondTheEndIsRefusedThenRepaired) {
  TempDir base(/*fast=*/true);
  std::string dir = base.path() + "/d";
  MakeLog(dir, 30);
  {
    auto s = Store::Open(SmallOptions(dir));
    ASSERT_TRUE(s.ok());
    Snapshot snap;
    snap.key = "k";
    snap.seq = 30;
    snap.bytes = "state";
    ASSERT_TRUE((*s)->WriteSnapshot(snap).ok());
  }
  // The last five records zeroed in place (full-size file): alone that is a torn tail,
  // silently cut; the snapshot at seq 30 proves they were durable.
  auto segs = SegmentFiles(dir);
  std::string b = ReadFile(SegPath(dir, segs[0]));
  uint64_t from = kSegmentHeaderSize + 25 * kRec;
  std::fill(b.begin() + static_cast<std::ptrdiff_t>(from),
            b.begin() + static_cast<std::ptrdiff_t>(kSegmentHeaderSize + 30 * kRec), '\0');
  WriteFile(SegPath(dir, segs[0]), b);
  ExpectDataLoss(dir, "snap/00000000000000000030-", "a snapshot of this log at seq 30",
                 "snapshot beyond the end");
  ExpectRepairedTo(dir, 25);
  bool moved_aside = false;
  for (const auto& e : fs::directory_iterator(dir + "/snap")) {
    std::string n = e.path().filename().string();
    moved_aside = moved_aside || n.find(".broken") != std::string::npos;
  }
  EXPECT_TRUE(moved_aside) << "the snapshot beyond the end is kept as *.broken";
}

TEST(DataLoss, RealTornTailIsStillCutSilentlyAndOldLogsGetEvidence) {
  TempDir base(/*fast=*/true);
  std::string dir = base.path() + "/d";
  MakeLog(dir, 30);
  auto segs = SegmentFiles(dir);
  // The last record half-written (its second half zeros), as a crash leaves it.
  std::string b = ReadFile(SegPath(dir, segs[0]));
  uint64_t from = kSegmentHeaderSize + 29 * kRec + kRec / 2;
  std::fill(b.begin() + static_cast<std::ptrdiff_t>(from),
            b.begin() + static_cast<std::ptrdiff_t>(kSegmentHeaderSize + 30 * kRec), '\0');
  WriteFile(SegPath(dir, segs[0]), b);
  // A log written before wal/NEWEST existed opens and gets one.
  fs::remove(dir + "/wal/NEWEST");
  {
    auto s = Store::Open(SmallOptions(dir));
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ((*s)->last_seq(), 29u);
    EXPECT_FALSE((*s)->recovery().cut.empty());
  }
  EXPECT_TRUE(fs::exists(dir + "/wal/NEWEST"));
}

}  // namespace
}  // namespace hrc::store
