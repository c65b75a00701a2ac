// store/segment_test.cc — segment header, names, creation, scan.
#include "store/segment.h"

#include <gtest/gtest.h>

#include <cerrno>

#include "store/file_system.h"

namespace hrc::store {
namespace {

std::span<const uint8_t> B(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

SegmentHeader Header() {
  SegmentHeader h;
  for (size_t i = 0; i < 16; ++i) h.log_id.bytes[i] = static_cast<uint8_t>(i + 1);
  h.first_seq = 101;
  h.prev_chain = 0xDEADBEEF;
  return h;
}

TEST(Segment, HeaderRoundTripAndEveryByteChecked) {
  uint8_t raw[kSegmentHeaderSize];
  EncodeSegmentHeader(Header(), raw);
  std::string b(reinterpret_cast<char*>(raw), sizeof raw);
  SegmentHeader h;
  ASSERT_TRUE(DecodeSegmentHeader(B(b), "f", &h).ok());
  EXPECT_EQ(h.first_seq, 101u);
  EXPECT_EQ(h.prev_chain, 0xDEADBEEFu);
  EXPECT_EQ(h.log_id, Header().log_id);
  for (size_t i = 0; i < b.size(); ++i) {
    std::string bad = b;
    bad[i] ^= 0x20;
    Status s = DecodeSegmentHeader(B(bad), "wal/x.seg", &h);
    EXPECT_EQ(s.code(), Code::kDataLoss) << i;
    EXPECT_NE(s.message().find("wal/x.seg offset"), std::string::npos) << s.message();
  }
  EXPECT_FALSE(DecodeSegmentHeader(B(b.substr(0, 63)), "f", &h).ok());
}

TEST(Segment, Names) {
  EXPECT_EQ(SegmentName(1), "00000000000000000001.seg");
  EXPECT_EQ(ParseSegmentName("00000000000000000001.seg"), 1u);
  EXPECT_EQ(ParseSegmentName("18446744073709551615.seg"), UINT64_MAX);
  EXPECT_FALSE(ParseSegmentName("99999999999999999999.seg"));  // overflow
  EXPECT_FALSE(ParseSegmentName("0000000000000000001.seg"));
  EXPECT_FALSE(ParseSegmentName("00000000000000000001.seg.tmp"));
  EXPECT_FALSE(ParseSegmentName("0000000000000000000a.seg"));
}

TEST(Segment, CreateIsAtomicAndPreallocated) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/w").ok());
  auto f = CreateSegment(&fs, "/w", Header(), 8192);
  ASSERT_TRUE(f.ok());
  auto names = fs.List("/w");
  ASSERT_EQ(*names, std::vector<std::string>{SegmentName(101)});
  auto c = fs.Peek("/w/" + SegmentName(101));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->size(), 8192u);
  f->reset();
  fs.PowerLoss(1);  // header, size and name were all synced
  c = fs.Peek("/w/" + SegmentName(101));
  ASSERT_TRUE(c.ok());
  SegmentHeader h;
  EXPECT_TRUE(DecodeSegmentHeader(B(*c), "f", &h).ok());
}

TEST(Segment, CreateOnFullDiskLeavesNothing) {
  MemFileSystem fs;
  ASSERT_TRUE(fs.MkDir("/w").ok());
  fs.FailNext(MemFileSystem::Op::kAllocate, ENOSPC);
  auto f = CreateSegment(&fs, "/w", Header(), 8192);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().code(), Code::kResourceExhausted);
  EXPECT_TRUE(fs.List("/w")->empty());
}

TEST(Segment, ScanFindsRecordsAndClassifiesDamage) {
  uint8_t raw[kSegmentHeaderSize];
  SegmentHeader hdr = Header();
  EncodeSegmentHeader(hdr, raw);
  std::string b(reinterpret_cast<char*>(raw), sizeof raw);
  uint32_t chain = hdr.prev_chain;
  for (uint64_t q = 101; q < 111; ++q) {
    chain = EncodeRecord(q, q - 1, Event{1, 1, 1, "payload"}, chain, &b);
  }
  size_t end = b.size();
  b.resize(4096, '\0');
  int seen = 0;
  SegmentScan s = ScanSegment(B(b), hdr, 100, true,
                              [&](const RecordHeader&, std::string_view p, uint64_t) {
                                EXPECT_EQ(p, "payload");
                                ++seen;
                              });
  EXPECT_FALSE(s.damaged);
  EXPECT_EQ(seen, 10);
  EXPECT_EQ(s.last_seq, 110u);
  EXPECT_EQ(s.end, end);
  EXPECT_EQ(s.last_chain, chain);
  // Garbage after the last record of the last segment: torn.
  std::string t = b;
  t[end + 3] = 9;
  s = ScanSegment(B(t), hdr, 100, true, nullptr);
  EXPECT_TRUE(s.damaged);
  EXPECT_FALSE(s.corrupt);
  EXPECT_EQ(s.damage_offset, end);
  // The same in a sealed segment: corrupt.
  s = ScanSegment(B(t), hdr, 100, false, nullptr);
  EXPECT_TRUE(s.corrupt);
  // Damage to record 5 with later records written after it was durable: corrupt.
  t = b;
  t[kSegmentHeaderSize + 4 * RecordSize(7) + 50] ^= 1;
  s = ScanSegment(B(t), hdr, 100, true, nullptr);
  EXPECT_TRUE(s.corrupt) << s.damage;
  EXPECT_NE(s.why_corrupt.find("written after seq 105"), std::string::npos) << s.why_corrupt;
}

}  // namespace
}  // namespace hrc::store
