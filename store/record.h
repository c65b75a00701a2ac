// store/record.h — framing of one record in a segment (docs/log-format.md, "Record").
//
//   off size field
//    0   4   payload_len            u32 LE, <= max payload
//    4   4   header_crc             CRC32C of bytes [8,48) then [0,4)
//    8   8   seq                    u64, previous + 1
//   16   8   wall_time_ns           i64
//   24   8   synced_seq             u64, durable watermark when this record was written
//   32   2   type                   u16 (opaque to the store)
//   34   2   schema                 u16 (opaque to the store)
//   36   1   kind                   1 = event; anything else is rejected
//   37   1   flags                  0 (reserved bits; nonzero is rejected)
//   38   2   reserved               0
//   40   4   chain_crc              CRC32C(previous record's chain_crc, bytes [8,40) ++ payload)
//   44   4   reserved               0
//   48   n   payload, then zero padding to a multiple of 8
//
// The header CRC is checked before the length is trusted, so a hostile length
// can neither allocate nor read out of bounds. Decoding works on a byte span
// and never allocates.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "store/store.h"

namespace hrc::store {

inline constexpr size_t kRecordHeaderSize = 48;
inline constexpr uint8_t kRecordKindEvent = 1;

constexpr uint64_t Align8(uint64_t n) { return (n + 7) & ~uint64_t{7}; }
constexpr uint64_t RecordSize(uint64_t payload_len) {
  return kRecordHeaderSize + Align8(payload_len);
}

struct RecordHeader {
  uint32_t payload_len = 0;
  uint64_t seq = 0;
  int64_t wall_time_ns = 0;
  uint64_t synced_seq = 0;
  uint16_t type = 0;
  uint16_t schema = 0;
  uint32_t chain_crc = 0;
};

// Appends the framed record to *out and returns its chain CRC (the next record's
// `prev_chain`). The payload length must already be checked by the caller.
uint32_t EncodeRecord(uint64_t seq, uint64_t synced_seq, const Event& e, uint32_t prev_chain,
                      std::string* out);

enum class DecodeError {
  kOk = 0,
  kZero,         // 48 zero bytes: unwritten (preallocated) space, the end of the data
  kTruncated,    // fewer bytes left than the header or the record needs
  kHeaderCrc,    // header CRC mismatch
  kKind,         // unknown record kind
  kReserved,     // reserved bits or fields set
  kTooLong,      // payload_len above the limit
  kPadding,      // nonzero padding after the payload
  kChainCrc,     // payload or chain CRC mismatch
};
std::string_view DecodeErrorName(DecodeError e);

// Parses and checks the header at the start of `bytes` (its CRC, kind, reserved
// fields, length limit, and that the whole record fits in `bytes`).
DecodeError DecodeHeader(std::span<const uint8_t> bytes, uint32_t max_payload, RecordHeader* h);

// Checks the payload, padding and chain CRC of a record whose header decoded.
// REQUIRES: bytes.size() >= RecordSize(h.payload_len).
DecodeError CheckBody(std::span<const uint8_t> bytes, const RecordHeader& h, uint32_t prev_chain);

// The payload of a record whose header decoded, as a view into `bytes`.
inline std::string_view PayloadOf(std::span<const uint8_t> bytes, const RecordHeader& h) {
  return {reinterpret_cast<const char*>(bytes.data()) + kRecordHeaderSize, h.payload_len};
}

// Little-endian helpers shared with segment.cc and snapshot.cc.
void Put16(uint8_t* p, uint16_t v);
void Put32(uint8_t* p, uint32_t v);
void Put64(uint8_t* p, uint64_t v);
uint16_t Get16(const uint8_t* p);
uint32_t Get32(const uint8_t* p);
uint64_t Get64(const uint8_t* p);

}  // namespace hrc::store
