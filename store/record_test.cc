// store/record_test.cc — record framing; issue 2 test 5 (hostile headers are
// rejected before any large allocation).
#include "store/record.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "store/crc32c.h"

// Largest single allocation, to show that a hostile length never reaches an
// allocator. Not under ASan, which owns operator new.
#if defined(__SANITIZE_ADDRESS__)
#define HRC_COUNT_ALLOCS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HRC_COUNT_ALLOCS 0
#endif
#endif
#ifndef HRC_COUNT_ALLOCS
#define HRC_COUNT_ALLOCS 1
#endif

#if HRC_COUNT_ALLOCS
#if defined(__GNUC__) && !defined(__clang__)
// GCC flags free() in a replaced operator delete as a mismatch; it is the pair of our malloc.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
static std::atomic<size_t> g_max_alloc{0};
void* operator new(size_t n) {
  size_t m = g_max_alloc.load();
  while (n > m && !g_max_alloc.compare_exchange_weak(m, n)) {
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
#endif

namespace hrc::store {
namespace {

std::span<const uint8_t> B(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// Recomputes the header CRC after a test edited header fields.
void Reseal(std::string* r) {
  auto* h = reinterpret_cast<uint8_t*>(r->data());
  uint32_t c = crc32c::Extend(crc32c::Value(h + 8, kRecordHeaderSize - 8), h, 4);
  Put32(h + 4, c);
}

TEST(Record, EncodeDecodeRoundTripAndAlignment) {
  for (size_t len : {0, 1, 7, 8, 9, 100, 4096}) {
    std::string payload(len, 'x');
    for (size_t i = 0; i < len; ++i) payload[i] = static_cast<char>(i * 7);
    std::string out;
    Event e{0xBEEF, 3, -42, payload};
    uint32_t chain = EncodeRecord(17, 16, e, 0x1234, &out);
    ASSERT_EQ(out.size() % 8, 0u);
    ASSERT_EQ(out.size(), RecordSize(len));
    RecordHeader h;
    ASSERT_EQ(DecodeHeader(B(out), 4096, &h), DecodeError::kOk);
    EXPECT_EQ(h.payload_len, len);
    EXPECT_EQ(h.seq, 17u);
    EXPECT_EQ(h.synced_seq, 16u);
    EXPECT_EQ(h.wall_time_ns, -42);
    EXPECT_EQ(h.type, 0xBEEF);
    EXPECT_EQ(h.schema, 3);
    EXPECT_EQ(h.chain_crc, chain);
    EXPECT_EQ(CheckBody(B(out), h, 0x1234), DecodeError::kOk);
    EXPECT_EQ(CheckBody(B(out), h, 0x1235), DecodeError::kChainCrc);  // chained
    EXPECT_EQ(PayloadOf(B(out), h), payload);
  }
}

TEST(Record, ZeroAndTruncated) {
  std::string zeros(48, '\0');
  RecordHeader h;
  EXPECT_EQ(DecodeHeader(B(zeros), 100, &h), DecodeError::kZero);
  std::string out;
  std::string payload(40, 'p');
  EncodeRecord(1, 0, Event{1, 1, 1, payload}, 0, &out);
  for (size_t cut = 1; cut < out.size(); ++cut) {
    EXPECT_EQ(DecodeHeader(B(out.substr(0, cut)), 100, &h), DecodeError::kTruncated) << cut;
  }
}

// Issue 2, test 5: hostile headers.
TEST(Record, Test5_HostileLengthRejectedBeforeAllocation) {
  std::string out;
  EncodeRecord(1, 0, Event{1, 1, 1, "abc"}, 0, &out);
  Put32(reinterpret_cast<uint8_t*>(out.data()), 0xFFFFFFFFu);
  RecordHeader h;
#if HRC_COUNT_ALLOCS
  g_max_alloc = 0;
#endif
  // Without a fresh CRC the length is not even looked at.
  EXPECT_EQ(DecodeHeader(B(out), 1u << 20, &h), DecodeError::kHeaderCrc);
  // With a forged CRC the length is checked against the limit.
  Reseal(&out);
  EXPECT_EQ(DecodeHeader(B(out), 1u << 20, &h), DecodeError::kTooLong);
#if HRC_COUNT_ALLOCS
  EXPECT_LT(g_max_alloc.load(), 1024u);
#endif
}

TEST(Record, Test5_UnknownKindAndReservedBits) {
  for (int field : {36, 37, 38, 39, 44, 45, 46, 47}) {
    std::string out;
    EncodeRecord(1, 0, Event{1, 1, 1, "abc"}, 0, &out);
    out[field] = static_cast<char>(field == 36 ? 2 : 0x40);
    RecordHeader h;
    EXPECT_EQ(DecodeHeader(B(out), 100, &h), DecodeError::kHeaderCrc) << field;
    Reseal(&out);
    EXPECT_EQ(DecodeHeader(B(out), 100, &h),
              field == 36 ? DecodeError::kKind : DecodeError::kReserved)
        << field;
  }
}

TEST(Record, NonzeroPaddingRejected) {
  std::string out;
  EncodeRecord(1, 0, Event{1, 1, 1, "abc"}, 0, &out);
  out[48 + 5] = 1;
  RecordHeader h;
  ASSERT_EQ(DecodeHeader(B(out), 100, &h), DecodeError::kOk);
  EXPECT_EQ(CheckBody(B(out), h, 0), DecodeError::kPadding);
}

TEST(Record, EveryBitFlipIsDetected) {
  std::string payload(21, 'q');
  std::string good;
  EncodeRecord(5, 4, Event{2, 2, 99, payload}, 77, &good);
  for (size_t i = 0; i < good.size() * 8; ++i) {
    std::string bad = good;
    bad[i / 8] = static_cast<char>(bad[i / 8] ^ (1 << (i % 8)));
    RecordHeader h;
    DecodeError e = DecodeHeader(B(bad), 100, &h);
    if (e == DecodeError::kOk) e = CheckBody(B(bad), h, 77);
    EXPECT_NE(e, DecodeError::kOk) << "bit " << i;
  }
}

}  // namespace
}  // namespace hrc::store
