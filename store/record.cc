// store/record.cc — record framing; layout in record.h and docs/log-format.md.
#include "store/record.h"

#include <bit>
#include <cstring>

#include "store/crc32c.h"

namespace hrc::store {

void Put16(uint8_t* p, uint16_t v) { std::memcpy(p, &v, 2); }  // little-endian hosts only
void Put32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
void Put64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }
uint16_t Get16(const uint8_t* p) {
  uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
uint32_t Get32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
uint64_t Get64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

static_assert(std::endian::native == std::endian::little, "the log format is little-endian");

namespace {
uint32_t HeaderCrc(const uint8_t* h) {
  return crc32c::Extend(crc32c::Value(h + 8, kRecordHeaderSize - 8), h, 4);
}
}  // namespace

uint32_t EncodeRecord(uint64_t seq, uint64_t synced_seq, const Event& e, uint32_t prev_chain,
                      std::string* out) {
  size_t n = e.payload.size();
  size_t start = out->size();
  out->resize(start + RecordSize(n));  // zero-filled: padding and reserved fields
  auto* h = reinterpret_cast<uint8_t*>(out->data() + start);
  Put32(h + 0, static_cast<uint32_t>(n));
  Put64(h + 8, seq);
  Put64(h + 16, static_cast<uint64_t>(e.wall_time_ns));
  Put64(h + 24, synced_seq);
  Put16(h + 32, e.type);
  Put16(h + 34, e.schema);
  h[36] = kRecordKindEvent;
  h[37] = 0;
  Put16(h + 38, 0);
  std::memcpy(h + kRecordHeaderSize, e.payload.data(), n);
  uint32_t chain = crc32c::Extend(crc32c::Extend(prev_chain, h + 8, 32), e.payload.data(), n);
  Put32(h + 40, chain);
  Put32(h + 44, 0);
  Put32(h + 4, HeaderCrc(h));
  return chain;
}

std::string_view DecodeErrorName(DecodeError e) {
  switch (e) {
    case DecodeError::kOk: return "ok";
    case DecodeError::kZero: return "unwritten (zero) space";
    case DecodeError::kTruncated: return "truncated record";
    case DecodeError::kHeaderCrc: return "record header CRC mismatch";
    case DecodeError::kKind: return "unknown record kind";
    case DecodeError::kReserved: return "reserved bits set";
    case DecodeError::kTooLong: return "payload length above the limit";
    case DecodeError::kPadding: return "nonzero padding";
    case DecodeError::kChainCrc: return "record CRC (chain) mismatch";
  }
  return "unknown";
}

DecodeError DecodeHeader(std::span<const uint8_t> bytes, uint32_t max_payload, RecordHeader* h) {
  if (bytes.size() < kRecordHeaderSize) {
    for (uint8_t b : bytes) {
      if (b != 0) return DecodeError::kTruncated;
    }
    return bytes.empty() ? DecodeError::kTruncated : DecodeError::kZero;
  }
  const uint8_t* p = bytes.data();
  bool zero = true;
  for (size_t i = 0; i < kRecordHeaderSize; ++i) zero = zero && p[i] == 0;
  if (zero) return DecodeError::kZero;
  if (HeaderCrc(p) != Get32(p + 4)) return DecodeError::kHeaderCrc;
  if (p[36] != kRecordKindEvent) return DecodeError::kKind;
  if (p[37] != 0 || Get16(p + 38) != 0 || Get32(p + 44) != 0) return DecodeError::kReserved;
  h->payload_len = Get32(p);
  if (h->payload_len > max_payload) return DecodeError::kTooLong;
  if (bytes.size() < RecordSize(h->payload_len)) return DecodeError::kTruncated;
  h->seq = Get64(p + 8);
  h->wall_time_ns = static_cast<int64_t>(Get64(p + 16));
  h->synced_seq = Get64(p + 24);
  h->type = Get16(p + 32);
  h->schema = Get16(p + 34);
  h->chain_crc = Get32(p + 40);
  return DecodeError::kOk;
}

DecodeError CheckBody(std::span<const uint8_t> bytes, const RecordHeader& h, uint32_t prev_chain) {
  const uint8_t* p = bytes.data();
  for (uint64_t i = kRecordHeaderSize + h.payload_len; i < RecordSize(h.payload_len); ++i) {
    if (p[i] != 0) return DecodeError::kPadding;
  }
  uint32_t chain =
      crc32c::Extend(crc32c::Extend(prev_chain, p + 8, 32), p + kRecordHeaderSize, h.payload_len);
  if (chain != h.chain_crc) return DecodeError::kChainCrc;
  return DecodeError::kOk;
}

}  // namespace hrc::store
