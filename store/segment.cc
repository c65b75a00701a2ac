// store/segment.cc — segment header, naming, atomic creation and record scan.
#include "store/segment.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "store/crc32c.h"

namespace hrc::store {
namespace {
constexpr uint8_t kMagic[8] = {'H', 'R', 'C', 'D', 'W', 'A', 'L', 0x1a};
}

uint32_t ChainSeed(const LogId& id) { return crc32c::Value(id.bytes.data(), id.bytes.size()); }

void EncodeSegmentHeader(const SegmentHeader& h, uint8_t out[kSegmentHeaderSize]) {
  std::memset(out, 0, kSegmentHeaderSize);
  std::memcpy(out, kMagic, 8);
  Put32(out + 8, kFormatVersion);
  Put32(out + 12, kSegmentHeaderSize);
  std::memcpy(out + 16, h.log_id.bytes.data(), 16);
  Put64(out + 32, h.first_seq);
  Put32(out + 40, h.prev_chain);
  Put64(out + 44, h.capacity);
  Put32(out + 60, crc32c::Value(out, 60));
}

Status DecodeSegmentHeader(std::span<const uint8_t> b, const std::string& file, SegmentHeader* h) {
  if (b.size() < kSegmentHeaderSize) {
    return DataLoss(file + " offset 0: segment header needs 64 bytes, file has " +
                    std::to_string(b.size()));
  }
  if (std::memcmp(b.data(), kMagic, 8) != 0) {
    return DataLoss(file +
                    " offset 0: expected magic \"HRCDWAL\\x1a\", found other bytes "
                    "(not an hrcd segment)");
  }
  uint32_t crc = Get32(b.data() + 60);
  if (crc32c::Value(b.data(), 60) != crc) {
    return DataLoss(file + " offset 60: segment header CRC mismatch");
  }
  if (uint32_t v = Get32(b.data() + 8); v != kFormatVersion) {
    return DataLoss(file + " offset 8: expected format version 1, found " + std::to_string(v));
  }
  if (uint32_t s = Get32(b.data() + 12); s != kSegmentHeaderSize) {
    return DataLoss(file + " offset 12: expected header size 64, found " + std::to_string(s));
  }
  std::memcpy(h->log_id.bytes.data(), b.data() + 16, 16);
  h->first_seq = Get64(b.data() + 32);
  h->prev_chain = Get32(b.data() + 40);
  h->capacity = Get64(b.data() + 44);
  return Status::Ok();
}

std::string SegmentName(uint64_t first_seq) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%020llu.seg", static_cast<unsigned long long>(first_seq));
  return buf;
}

std::optional<uint64_t> ParseSegmentName(std::string_view name) {
  if (name.size() != 24 || name.substr(20) != ".seg") return std::nullopt;
  uint64_t v = 0;
  for (size_t i = 0; i < 20; ++i) {
    char c = name[i];
    if (c < '0' || c > '9') return std::nullopt;
    uint64_t d = static_cast<uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) return std::nullopt;
    v = v * 10 + d;
  }
  return v;
}

Result<std::unique_ptr<File>> CreateSegment(FileSystem* fs, const std::string& wal_dir,
                                            const SegmentHeader& h, uint64_t size) {
  std::string name = SegmentName(h.first_seq);
  std::string tmp = wal_dir + "/" + name + ".tmp";
  auto f = fs->Open(tmp, OpenMode::kCreate);
  if (!f.ok()) return f.status();
  auto fail = [&](const Status& s) {
    f->reset();
    (void)fs->Remove(tmp);
    return s;
  };
  uint8_t hdr[kSegmentHeaderSize];
  SegmentHeader with_size = h;
  with_size.capacity = size;
  EncodeSegmentHeader(with_size, hdr);
  // Preallocate first: ENOSPC here means nothing of the log was written.
  if (Status s = (*f)->Allocate(size); !s.ok()) return fail(s);
  if (Status s = (*f)->PWrite(0, hdr, sizeof hdr); !s.ok()) return fail(s);
  if (Status s = (*f)->Sync(); !s.ok()) return fail(s);
  if (Status s = fs->Rename(tmp, wal_dir + "/" + name); !s.ok()) return fail(s);
  HRC_RETURN_IF_ERROR(fs->SyncDir(wal_dir));
  return std::move(*f);
}

std::string EncodeNewest(const NewestSegment& n) {
  std::string body = "hrcd newest segment\nlog " + n.log_id.Hex() + "\nfirst_seq " +
                     std::to_string(n.first_seq) + "\n";
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", crc32c::Value(body.data(), body.size()));
  return body + "crc " + crc + "\n";
}

Status WriteNewestSegment(FileSystem* fs, const std::string& wal_dir, const NewestSegment& n) {
  return WriteFileAtomic(fs, wal_dir, kNewestFile, EncodeNewest(n));
}

Result<std::optional<NewestSegment>> ReadNewestSegment(FileSystem* fs, const std::string& wal_dir) {
  auto b = ReadWholeFile(fs, wal_dir + "/" + kNewestFile);
  if (!b.ok()) {
    if (b.status().code() == Code::kNotFound) return std::optional<NewestSegment>();
    return b.status();
  }
  auto bad = [&](const std::string& why) {
    return DataLoss(std::string("wal/") + kNewestFile + " offset 0: " + why +
                    " (it is written atomically, so this is not a crash artefact; "
                    "`hrcctl log repair` rewrites it)");
  };
  size_t crc_at = b->rfind("crc ");
  if (crc_at == std::string::npos || b->size() != crc_at + 13 || b->back() != '\n') {
    return bad("expected \"hrcd newest segment\" lines ending with a crc line, found " +
               std::to_string(b->size()) + " other bytes");
  }
  NewestSegment n;
  unsigned long crc = std::strtoul(b->substr(crc_at + 4, 8).c_str(), nullptr, 16);
  if (crc32c::Value(b->data(), crc_at) != crc) return bad("CRC mismatch");
  unsigned long long seq = 0;
  char hex[33] = {0};
  if (std::sscanf(b->c_str(), "hrcd newest segment\nlog %32[0-9a-f]\nfirst_seq %llu\n", hex,
                  &seq) != 2 ||
      std::strlen(hex) != 32) {
    return bad("fields do not parse");
  }
  for (size_t i = 0; i < 16; ++i) {
    n.log_id.bytes[i] =
        static_cast<uint8_t>(std::strtoul(std::string(hex + 2 * i, 2).c_str(), nullptr, 16));
  }
  n.first_seq = seq;
  return std::optional<NewestSegment>(n);
}

namespace {
// The offset of the first nonzero byte at or after `from`, or b.size(): eight bytes at a
// time (a preallocated segment's tail is tens of MiB of zeros).
uint64_t FirstNonZero(std::span<const uint8_t> b, uint64_t from) {
  uint64_t i = from;
  for (; i + 8 <= b.size(); i += 8) {
    uint64_t w;
    std::memcpy(&w, b.data() + i, 8);
    if (w != 0) break;
  }
  while (i < b.size() && b[i] == 0) ++i;
  return i;
}
}  // namespace

SegmentScan ScanSegment(std::span<const uint8_t> b, const SegmentHeader& h, uint32_t max_payload,
                        bool last_segment, const RecordFn& on_record) {
  SegmentScan s;
  s.last_seq = h.first_seq - 1;
  s.last_chain = h.prev_chain;
  uint64_t off = kSegmentHeaderSize;
  uint64_t expect = h.first_seq;
  bool valid_header_wrong_seq = false;
  while (off < b.size()) {
    RecordHeader rh;
    auto rest = b.subspan(off);
    DecodeError e = DecodeHeader(rest, max_payload, &rh);
    if (e == DecodeError::kZero) {
      uint64_t nz = FirstNonZero(b, off);
      if (nz == b.size()) break;  // clean end: only preallocated zeros follow
      s.damaged = true;
      s.damage_offset = off;
      s.damage = "nonzero bytes at offset " + std::to_string(nz) +
                 " after the last record (expected zeros, seq " + std::to_string(expect) +
                 " or nothing)";
      break;
    }
    if (e == DecodeError::kOk && rh.seq != expect) {
      s.damaged = true;
      s.damage_offset = off;
      s.damage = "expected seq " + std::to_string(expect) + ", found seq " + std::to_string(rh.seq);
      valid_header_wrong_seq = true;
      break;
    }
    if (e == DecodeError::kOk) e = CheckBody(rest, rh, s.last_chain);
    if (e != DecodeError::kOk) {
      s.damaged = true;
      s.damage_offset = off;
      s.damage = "expected record seq " + std::to_string(expect) + ", found " +
                 std::string(DecodeErrorName(e));
      if (e == DecodeError::kTooLong) {
        s.damage +=
            " (" + std::to_string(Get32(rest.data())) + " > " + std::to_string(max_payload) + ")";
      }
      // A header whose CRC holds but whose fields are invalid was written that way.
      valid_header_wrong_seq =
          e == DecodeError::kKind || e == DecodeError::kReserved || e == DecodeError::kTooLong;
      break;
    }
    if (on_record) on_record(rh, PayloadOf(rest, rh), off);
    ++s.records;
    s.last_seq = rh.seq;
    s.last_chain = rh.chain_crc;
    off += RecordSize(rh.payload_len);
    ++expect;
  }
  s.end = std::min<uint64_t>(off, b.size());
  if (!s.damaged) {
    s.data_end = s.end;
    return s;
  }
  s.end = s.damage_offset;
  s.data_end = b.size();
  while (s.data_end > s.end && b[s.data_end - 1] == 0) --s.data_end;
  if (!last_segment) {
    s.corrupt = true;
    s.why_corrupt = "damage in a sealed segment (a later segment exists)";
    return s;
  }
  if (valid_header_wrong_seq) {
    s.corrupt = true;
    s.why_corrupt = "a record header with a valid CRC but wrong contents cannot come from a crash";
    return s;
  }
  // Is any record after the damage one that was written after seq `expect` was durable?
  for (uint64_t p = s.damage_offset + 8; p + kRecordHeaderSize <= b.size(); p += 8) {
    if (Get64(b.data() + p) == 0) continue;  // a valid header's first 8 bytes hold its CRC
    RecordHeader rh;
    DecodeError e = DecodeHeader(b.subspan(p, kRecordHeaderSize + 0), UINT32_MAX, &rh);
    if (e != DecodeError::kOk && e != DecodeError::kTruncated) continue;
    if (e == DecodeError::kTruncated) {
      // Header valid but record longer than 48 bytes: re-read the fields.
      rh.seq = Get64(b.data() + p + 8);
      rh.synced_seq = Get64(b.data() + p + 24);
    }
    if (rh.synced_seq >= expect) {
      s.corrupt = true;
      s.why_corrupt = "a valid record (seq " + std::to_string(rh.seq) + " at offset " +
                      std::to_string(p) + ") was written after seq " + std::to_string(expect) +
                      " was durable";
      return s;
    }
  }
  return s;
}

}  // namespace hrc::store
