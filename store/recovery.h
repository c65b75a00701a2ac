// store/recovery.h — what Open does before the writer starts: clean stray temp
// files, check every segment (header, log id, seq continuity, chain, records),
// cut a torn tail of the last segment (keeping the bytes as `*.broken`) and
// refuse anything else. Also the offline Verify and Repair of `hrcctl log`.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "store/file_system.h"
#include "store/segment.h"
#include "store/store.h"

namespace hrc::store {

struct RecoveredLog {
  bool fresh = true;  // no segment existed
  LogId log_id;
  std::vector<uint64_t> segments;  // first seqs, ascending
  uint64_t last_seq = 0;
  uint32_t last_chain = 0;
  uint64_t tail_offset = 0;                 // where the next record goes in the last segment
  uint64_t tail_capacity = 0;               // size of the last segment file
  std::optional<uint64_t> newest_recorded;  // first seq wal/NEWEST names, if it exists
  RecoveryReport report;
};

// REQUIRES: the directory lock is held unless read_only. With read_only nothing
// on disk changes (a torn tail is reported in report.cut but left in place).
Result<RecoveredLog> Recover(FileSystem* fs, const std::string& dir, uint32_t max_payload,
                             bool read_only);

// Writes bytes [from, to) of wal/name aside as wal/name.<from>.broken (atomically)
// and zeroes them in the segment, then syncs it. Returns the broken file's name.
Result<std::string> CutSegment(FileSystem* fs, const std::string& wal_dir, const std::string& name,
                               const std::string& contents, uint64_t from, uint64_t to);

}  // namespace hrc::store
