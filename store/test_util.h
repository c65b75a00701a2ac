// store/test_util.h — helpers shared by the store's tests: temp directories,
// small-segment options, writing and reading back events.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "store/file_system.h"
#include "store/store.h"

namespace hrc::store::testing {

// A fresh directory under $TMPDIR (or /tmp), removed by the destructor.
// Memory-backed (/dev/shm, where fsync costs nothing) when `fast` and available:
// for sweeps that edit bytes on disk and do not depend on the disk's durability.
class TempDir {
 public:
  explicit TempDir(bool fast = false);
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir(TempDir&&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Options for tests: 64 KiB segments, 4 KiB max payload unless changed.
Options SmallOptions(const std::string& dir, FileSystem* fs = nullptr);

// Deterministic payload for seq (length `len`), so a read-back can be checked.
std::string PayloadFor(uint64_t seq, size_t len);

// Payload of seq in crash_loop_test: shared by the child and the checking parent.
inline std::string CrashPayload(uint64_t seq) {
  std::string p;
  std::string d = std::to_string(seq) + ";";
  while (p.size() < 8 + seq % 97) p += d;
  return p;
}

// Appends n events (payload PayloadFor(seq, len)), one Append+WaitDurable each.
void AppendN(Store* s, int n, size_t len);

// All durable records from seq 1.
std::vector<Record> ReadAll(Store* s);

// Names of the segment files in dir/wal, sorted.
std::vector<std::string> SegmentFiles(const std::string& dir);

std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& bytes);

}  // namespace hrc::store::testing
