// store/file_system.h — every file call of the store goes through FileSystem, so
// tests can swap the POSIX implementation for MemFileSystem, which injects
// errors (EIO, ENOSPC) and simulates power loss (issue 2, test 9).
//
// Errors map errno to a Status code the store acts on: ENOSPC/EDQUOT →
// kResourceExhausted (disk full), ENOENT → kNotFound, EEXIST/EWOULDBLOCK →
// kAlreadyExists, EACCES/EPERM → kFailedPrecondition, anything else (EIO) → kDataLoss.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::store {

// An open file. [one thread at a time per File, except PRead which is thread-safe]
class File {
 public:
  File() = default;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  File(File&&) = delete;
  File& operator=(File&&) = delete;
  virtual ~File() = default;

  // Writes all n bytes at off (a short write is retried; an error is returned).
  virtual Status PWrite(uint64_t off, const void* data, size_t n) = 0;
  // Reads up to n bytes at off; returns how many (fewer only at end of file).
  virtual Result<size_t> PRead(uint64_t off, void* data, size_t n) = 0;
  virtual Status Sync() = 0;  // fdatasync
  // Reserves [0, size) so later writes there need no allocation (reads as zeros).
  virtual Status Allocate(uint64_t size) = 0;
  virtual Result<uint64_t> Size() = 0;
  virtual Status Truncate(uint64_t size) = 0;
};

// Held while a directory is locked; unlocks on destruction.
class FileLock {
 public:
  FileLock() = default;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  FileLock(FileLock&&) = delete;
  FileLock& operator=(FileLock&&) = delete;
  virtual ~FileLock() = default;
};

enum class OpenMode {
  kRead,       // existing file, read only
  kReadWrite,  // existing file
  kCreate,     // new empty file (truncates an existing one), read-write
};

// [thread-safe] Paths are plain strings ("dir/wal/x.seg").
class FileSystem {
 public:
  FileSystem() = default;
  FileSystem(const FileSystem&) = delete;
  FileSystem& operator=(const FileSystem&) = delete;
  FileSystem(FileSystem&&) = delete;
  FileSystem& operator=(FileSystem&&) = delete;
  virtual ~FileSystem() = default;

  virtual Result<std::unique_ptr<File>> Open(const std::string& path, OpenMode mode) = 0;
  virtual Status Rename(const std::string& from, const std::string& to) = 0;
  virtual Status Remove(const std::string& path) = 0;
  // Names (not paths) of the entries of dir, sorted.
  virtual Result<std::vector<std::string>> List(const std::string& dir) = 0;
  virtual Status SyncDir(const std::string& dir) = 0;  // makes creates/renames in dir durable
  virtual Status MkDir(const std::string& dir) = 0;    // ok if it exists
  // Exclusive, non-blocking; kAlreadyExists if held by anyone else.
  virtual Result<std::unique_ptr<FileLock>> Lock(const std::string& path) = 0;

  // The process-wide POSIX file system. Never null; lives forever.
  static FileSystem* Posix();
};

Status ErrnoStatus(int err, const std::string& what);

// Reads a whole file (kNotFound if missing).
Result<std::string> ReadWholeFile(FileSystem* fs, const std::string& path);

// A read buffer that grows without zero-filling and keeps its memory between reads, so
// scanning many same-sized segments maps and clears the pages once.
class ReadBuffer {
 public:
  std::span<const uint8_t> bytes() const {
    return {reinterpret_cast<const uint8_t*>(data_.get()), size_};
  }
  // Reads the whole file into the buffer (kNotFound if missing).
  Status ReadWholeFile(FileSystem* fs, const std::string& path);

 private:
  std::unique_ptr<char[]> data_;
  size_t capacity_ = 0, size_ = 0;
};
// Writes path atomically: path.tmp, write, fsync, rename, fsync of the directory.
Status WriteFileAtomic(FileSystem* fs, const std::string& dir, const std::string& name,
                       const std::string& bytes);

// In-memory file system with fault injection (tests only, but built into the
// library so tests in other folders can use it). The model of a crash:
// - data written since the file's last Sync is volatile: at PowerLoss each
//   512-byte sector of it independently survives or loses the bytes written to
//   it since the sync (they become zeros or garbage; bytes the sector held that
//   were already synced keep their value), and a size change may revert;
// - creates, renames and removes are volatile until SyncDir of their directory:
//   at PowerLoss a random prefix of each directory's pending operations survives.
// [thread-safe]
class MemFileSystem final : public FileSystem {
 public:
  MemFileSystem();
  MemFileSystem(const MemFileSystem&) = delete;
  MemFileSystem& operator=(const MemFileSystem&) = delete;
  MemFileSystem(MemFileSystem&&) = delete;
  MemFileSystem& operator=(MemFileSystem&&) = delete;
  ~MemFileSystem() override;

  Result<std::unique_ptr<File>> Open(const std::string& path, OpenMode mode) override;
  Status Rename(const std::string& from, const std::string& to) override;
  Status Remove(const std::string& path) override;
  Result<std::vector<std::string>> List(const std::string& dir) override;
  Status SyncDir(const std::string& dir) override;
  Status MkDir(const std::string& dir) override;
  Result<std::unique_ptr<FileLock>> Lock(const std::string& path) override;

  // Fault injection. An "operation" is any mutating call: PWrite, Sync, Allocate,
  // Truncate, Open(kCreate), Rename, Remove, SyncDir.
  enum class Op { kWrite, kSync, kAllocate, kRename, kSyncDir, kCreate };
  // The next `count` calls of op fail with errno err (EIO, ENOSPC).
  void FailNext(Op op, int err, int count = 1);
  // After `ops` more mutating operations the power is cut: that operation and
  // every later one fails with EIO and changes nothing until PowerLoss().
  void CrashAfter(uint64_t ops);
  bool crashed() const;
  // Applies the crash model above with a generator seeded by `seed`, then the
  // file system works again (as after a reboot). Open File objects must be gone.
  void PowerLoss(uint64_t seed);
  // Mutating operations so far (to pick CrashAfter points).
  uint64_t ops() const;
  // Test helpers: raw access to the current contents (no faults, no op count).
  Result<std::string> Peek(const std::string& path) const;
  void Poke(const std::string& path, const std::string& contents);

 private:
  struct Node;
  struct DirOp;
  class MemFile;
  class MemLock;
  Status Enter(Op op, bool mutating);  // REQUIRES mu_ held; counts, crashes, injects
  static std::string DirOf(const std::string& path);

  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Node>> entries_;          // GUARDED_BY(mu_) current
  std::map<std::string, std::shared_ptr<Node>> durable_entries_;  // GUARDED_BY(mu_)
  std::map<std::string, std::vector<DirOp>> pending_;             // GUARDED_BY(mu_) per dir
  std::set<std::string> dirs_;                                    // GUARDED_BY(mu_)
  std::set<std::string> locks_;                                   // GUARDED_BY(mu_)
  std::map<Op, std::pair<int, int>> fail_next_;                   // GUARDED_BY(mu_) err, count
  uint64_t ops_ = 0;                                              // GUARDED_BY(mu_)
  uint64_t crash_at_ = UINT64_MAX;                                // GUARDED_BY(mu_)
  bool crashed_ = false;                                          // GUARDED_BY(mu_)
};

}  // namespace hrc::store
