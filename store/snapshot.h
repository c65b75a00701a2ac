// store/snapshot.h — snapshot files `snap/<seq:020>-<key crc:08x>.snap`: a cache of
// the state at seq N with its hash; replay from it must equal replay from zero
// (docs/log-format.md, "Snapshot").
//
//   off size field
//    0   8   magic "HRCDSNP\x1a"
//    8   4   format version (1)
//   12   4   key length k
//   16   8   seq
//   24  16   log id
//   40  32   state hash
//   72   8   state length n
//   80   k   key
//  80+k  n   state bytes
//   ..   4   CRC32C of everything before
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "store/file_system.h"
#include "store/store.h"

namespace hrc::store {

std::string EncodeSnapshot(const Snapshot& s, const LogId& id);
// kDataLoss naming `file` if anything fails to check.
Status DecodeSnapshot(std::string_view bytes, const std::string& file, Snapshot* s, LogId* id);

// Writes snap_dir/<name> atomically and keeps the newest `keep` snapshot files.
Status WriteSnapshotFile(FileSystem* fs, const std::string& snap_dir, const Snapshot& s,
                         const LogId& id, size_t keep = 4);

// The newest snapshot in snap_dir that decodes, belongs to log `id`, has
// seq <= max_seq and key == key; nullopt if none.
Result<std::optional<Snapshot>> FindLatestSnapshot(FileSystem* fs, const std::string& snap_dir,
                                                   std::string_view key, const LogId& id,
                                                   uint64_t max_seq);

}  // namespace hrc::store
