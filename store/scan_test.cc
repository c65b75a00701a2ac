// store/scan_test.cc — ForEachRecord and OpenReadOnly (store/scan.h).
#include "store/scan.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "store/test_util.h"

namespace hrc::store {
namespace {

using testing::AppendN;
using testing::PayloadFor;
using testing::SmallOptions;
using testing::TempDir;

constexpr size_t kLen = 100;

// A log of `n` records in `dir`, open for writing (it holds the directory lock).
std::unique_ptr<Store> WriteLog(const std::string& dir, int n) {
  auto s = Store::Open(SmallOptions(dir));
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  if (!s.ok()) return nullptr;
  AppendN(s->get(), n, kLen);
  return std::move(*s);
}

TEST(ForEachRecordTest, VisitsEveryDurableRecordFromTheGivenSeqInOrder) {
  TempDir d;
  auto s = WriteLog(d.path(), 30);
  ASSERT_NE(s, nullptr);
  std::vector<uint64_t> seqs;
  Status st = ForEachRecord(*s, 7, [&](const Record& r) {
    EXPECT_EQ(r.payload, PayloadFor(r.seq, kLen)) << "seq " << r.seq;
    seqs.push_back(r.seq);
    return true;
  });
  ASSERT_TRUE(st.ok()) << st.ToString();
  ASSERT_EQ(seqs.size(), 24u);
  for (size_t i = 0; i < seqs.size(); ++i) EXPECT_EQ(seqs[i], 7 + i);
}

TEST(ForEachRecordTest, StopsWhereTheVisitorSaysStop) {
  TempDir d;
  auto s = WriteLog(d.path(), 30);
  ASSERT_NE(s, nullptr);
  std::vector<uint64_t> seqs;
  int calls = 0;
  Status st = ForEachRecord(*s, 1, [&](const Record& r) {
    ++calls;
    if (r.seq > 5) return false;
    seqs.push_back(r.seq);
    return true;
  });
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(seqs, (std::vector<uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(calls, 6);  // nothing after the record it stopped at
}

TEST(ForEachRecordTest, ReturnsTheVisitorsErrorAndVisitsNothingAfterIt) {
  TempDir d;
  auto s = WriteLog(d.path(), 10);
  ASSERT_NE(s, nullptr);
  int visited = 0;
  Status st = ForEachRecord(*s, 1, [&](const Record& r) -> Result<bool> {
    ++visited;
    if (r.seq == 3) return InvalidArgument("seq 3 is bad");
    return true;
  });
  EXPECT_EQ(st.code(), Code::kInvalidArgument);
  EXPECT_EQ(st.message(), "seq 3 is bad");
  EXPECT_EQ(visited, 3);
}

TEST(ForEachRecordTest, FromTheDurableEndVisitsNothingAndPastItIsNotFound) {
  TempDir d;
  auto s = WriteLog(d.path(), 4);
  ASSERT_NE(s, nullptr);
  int visited = 0;
  auto count = [&](const Record&) {
    ++visited;
    return true;
  };
  EXPECT_TRUE(ForEachRecord(*s, 5, count).ok());
  EXPECT_EQ(visited, 0);
  EXPECT_EQ(ForEachRecord(*s, 6, count).code(), Code::kNotFound);
  EXPECT_EQ(visited, 0);
}

TEST(OpenReadOnlyTest, ReadsALogWhoseWriterHoldsTheLockEvenWhenAskedForAWritableOpen) {
  TempDir d;
  auto writer = WriteLog(d.path(), 12);
  ASSERT_NE(writer, nullptr);
  Options o = SmallOptions(d.path());
  o.read_only = false;  // OpenReadOnly opens read-only whatever the caller's options say
  auto log = OpenReadOnly(o, 10);
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  std::vector<uint64_t> seqs;
  Record r;
  while (true) {
    auto more = log->Next(&r);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    EXPECT_EQ(r.payload, PayloadFor(r.seq, kLen));
    seqs.push_back(r.seq);
  }
  EXPECT_EQ(seqs, (std::vector<uint64_t>{10, 11, 12}));
  // The writer is undisturbed: it appends on after the read-only view was taken.
  AppendN(writer.get(), 1, kLen);
  EXPECT_EQ(writer->last_seq(), 13u);
}

TEST(OpenReadOnlyTest, NamesTheDirectoryWhenTheLogDoesNotOpen) {
  TempDir d;
  {
    auto s = Store::Open(SmallOptions(d.path()));
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    AppendN(s->get(), 40, 3000);  // 64 KiB segments: more than one
  }
  const auto segs = testing::SegmentFiles(d.path());
  ASSERT_GE(segs.size(), 2u);
  // Damage inside the first segment (not a torn tail): the store refuses to open.
  const std::string first = d.path() + "/wal/" + segs.front();
  std::string bytes = testing::ReadFile(first);
  ASSERT_GT(bytes.size(), 2000u);
  bytes[2000] = static_cast<char>(bytes[2000] ^ 0x5a);
  testing::WriteFile(first, bytes);
  auto log = OpenReadOnly(SmallOptions(d.path()));
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().code(), Code::kDataLoss) << log.status().ToString();
  EXPECT_EQ(log.status().message().rfind("opening " + d.path(), 0), 0u) << log.status().ToString();
}

TEST(OpenReadOnlyTest, PastTheDurableEndIsNotFound) {
  TempDir d;
  { auto writer = WriteLog(d.path(), 3); }
  auto log = OpenReadOnly(SmallOptions(d.path()), 5);
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().code(), Code::kNotFound) << log.status().ToString();
}

}  // namespace
}  // namespace hrc::store
