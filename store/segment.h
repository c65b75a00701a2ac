// store/segment.h — one segment file `wal/<first_seq:020>.seg`: its 64-byte header,
// its name, its atomic creation, and the scan that checks its records
// (docs/log-format.md, "Segment").
//
//   off size field
//    0   8   magic "HRCDWAL\x1a"
//    8   4   format version (1)
//   12   4   header size (64)
//   16  16   log id
//   32   8   first seq of this segment
//   40   4   chain CRC of the previous segment's last record (first segment: CRC32C of the log id)
//   44   8   preallocated size of the file (0 in segments written before this field existed)
//   52   8   reserved, zero
//   60   4   CRC32C of bytes [0,60)
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "store/file_system.h"
#include "store/record.h"
#include "store/store.h"

namespace hrc::store {

inline constexpr size_t kSegmentHeaderSize = 64;
inline constexpr uint32_t kFormatVersion = 1;

struct SegmentHeader {
  LogId log_id;
  uint64_t first_seq = 0;
  uint32_t prev_chain = 0;
  // The size the file was preallocated to when it was created (CreateSegment sets it):
  // segments never shrink in the crash model, so a file shorter than this was truncated
  // and lost records (docs/log-format.md, "Recovery"). 0 = not recorded (older segments).
  uint64_t capacity = 0;
};

// The chain CRC the first record of a log continues from.
uint32_t ChainSeed(const LogId& id);

void EncodeSegmentHeader(const SegmentHeader& h, uint8_t out[kSegmentHeaderSize]);
// kDataLoss naming `file` and the field if the header is short, has another
// magic, version or size, or fails its CRC.
Status DecodeSegmentHeader(std::span<const uint8_t> bytes, const std::string& file,
                           SegmentHeader* h);

std::string SegmentName(uint64_t first_seq);  // "00000000000000000001.seg"
// The first seq a segment file name encodes; nullopt if it is not a segment name.
std::optional<uint64_t> ParseSegmentName(std::string_view name);

// Creates wal_dir/SegmentName(h.first_seq) via a temp file: preallocate `size` bytes,
// header (with capacity = size), fdatasync, rename, fsync of wal_dir. kResourceExhausted (and no
// file left behind) if the disk is full. Returns the open, writable file.
Result<std::unique_ptr<File>> CreateSegment(FileSystem* fs, const std::string& wal_dir,
                                            const SegmentHeader& h, uint64_t size);

// wal/NEWEST: which segment was the newest when it was created, written atomically (temp,
// fsync, rename, dir fsync) after each new segment exists durably. A log whose newest
// segment is older than this lost its newest segment(s) (docs/log-format.md, "Recovery").
inline constexpr char kNewestFile[] = "NEWEST";
struct NewestSegment {
  LogId log_id;
  uint64_t first_seq = 0;
};
std::string EncodeNewest(const NewestSegment& n);
Status WriteNewestSegment(FileSystem* fs, const std::string& wal_dir, const NewestSegment& n);
// nullopt if wal_dir/NEWEST does not exist; kDataLoss naming the file if it does not parse.
Result<std::optional<NewestSegment>> ReadNewestSegment(FileSystem* fs, const std::string& wal_dir);

// What a scan of one segment's bytes found.
struct SegmentScan {
  uint64_t end = kSegmentHeaderSize;  // offset just past the last good record
  uint64_t records = 0;
  uint64_t last_seq = 0;    // first_seq - 1 if no record
  uint32_t last_chain = 0;  // chain CRC of the last good record (prev_chain if none)
  bool damaged = false;     // something other than zeros follows `end`
  uint64_t damage_offset = 0;
  std::string damage;    // "expected seq 5, found 9" / "record header CRC mismatch ..."
  bool corrupt = false;  // damaged and it cannot be a torn tail (see classification)
  std::string why_corrupt;
  uint64_t data_end = 0;  // one past the last nonzero byte (for the cut range)
};

// Checks every record of a segment's bytes against the header's first seq and
// chain. Calls on_record for each good record (may be empty). Damage is a torn
// tail only if this is the last segment, the bad spot is not a whole valid
// header with the wrong seq, and no valid record header after it carries a
// synced_seq >= the seq expected at the damage (such a record was written after
// that seq was durable, so the damage hit acknowledged data).
using RecordFn =
    std::function<void(const RecordHeader&, std::string_view payload, uint64_t offset)>;
SegmentScan ScanSegment(std::span<const uint8_t> bytes, const SegmentHeader& h,
                        uint32_t max_payload, bool last_segment, const RecordFn& on_record);

}  // namespace hrc::store
