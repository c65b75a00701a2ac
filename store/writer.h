// store/writer.h — the single writer thread with group commit.
//
// Append (any thread) frames records into pending chunks (buffers of up to 1 MiB within
// one segment, recycled) under mu_ and returns at once; the writer thread takes
// everything pending, writes it with one pwrite per chunk, then (kAlways) one
// fdatasync, and moves the durable watermark. Appends that arrive during that fdatasync
// form the next group, taken as soon as the sync returns (no linger).
//
// Waking (docs/performance.md, "Store"): a waiter whose seq is not durable sleeps on one of
// two gates: the one of the writer pass that took its seq (or, if not taken yet, of the
// next pass). A pass that ends bumps its gate and wakes its sleepers with one futex call;
// they check the watermark without the mutex and return, so a sync neither wakes the
// producers of the next group nor makes 64 threads queue on mu_ to learn they are done.
//
// A write or sync error after bytes were written fails the store for good (kDataLoss);
// ENOSPC while creating a segment (nothing of it written) makes it read-only
// (kResourceExhausted, "disk full: ..."). A batch that does not fit in the rest of the
// segment but fits in a new one starts the new one, so a roll that fails refuses whole
// batches: nothing of a refused batch is in the log.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "store/file_system.h"
#include "store/segment.h"
#include "store/store.h"

namespace hrc::store {

struct WriterStart {
  LogId log_id;
  std::vector<uint64_t> segments;  // first seqs, ascending (may be empty)
  std::unique_ptr<File> tail;      // last segment opened read-write (null if none)
  uint64_t tail_offset = 0;
  uint64_t tail_capacity = 0;
  uint64_t last_seq = 0;
  uint32_t last_chain = 0;
  Health health;  // kReadOnly if the first segment could not be created
};

class Writer {
 public:
  // Starts the writer thread. `fs` must outlive the Writer.
  Writer(FileSystem* fs, std::string wal_dir, const Options& options, WriterStart start);
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  Writer(Writer&&) = delete;
  Writer& operator=(Writer&&) = delete;
  // Writes and syncs what is pending, then joins the thread.
  ~Writer();

  Result<uint64_t> Append(std::span<const Event> batch);  // [thread-safe]
  Status WaitDurable(uint64_t seq,
                     std::optional<std::chrono::milliseconds> timeout);  // [thread-safe]
  uint64_t durable_seq() const;                                          // [thread-safe]
  uint64_t last_seq() const;                                             // [thread-safe]
  Health health() const;                                                 // [thread-safe]
  std::vector<uint64_t> segments() const;  // [thread-safe] first seqs of the segments
  // Average events per sync so far (benchmarks). [thread-safe]
  uint64_t syncs() const;
  uint64_t synced_events() const;

 private:
  struct Chunk {
    bool roll = false;      // create a new segment before writing
    SegmentHeader header;   // when roll
    uint64_t capacity = 0;  // when roll
    uint64_t offset = 0;    // in its segment
    std::string bytes;
    uint64_t first_seq = 0, last_seq = 0;
  };
  void Run();
  void Fail(Status s);  // REQUIRES mu_ held
  // Bumps the gate of pass `gen` (both when `all`); REQUIRES mu_ held. Returns whether
  // anyone sleeps on it (the caller then calls WakeGates after unlocking).
  bool BumpGates(uint64_t gen, bool all);
  void WakeGates(uint64_t gen, bool all);

  struct Gate {
    std::atomic<uint32_t> word{0};
    std::atomic<uint32_t> sleepers{0};
  };

  FileSystem* const fs_;
  const std::string wal_dir_;
  const Options options_;
  const LogId log_id_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_;     // writer waits for chunks / stop
  std::condition_variable durable_cv_;  // WaitDurable waits for durable_
  std::condition_variable space_cv_;    // Append waits for pending_bytes_ to drop
  std::deque<Chunk> chunks_;            // GUARDED_BY(mu_)
  uint64_t pending_bytes_ = 0;          // GUARDED_BY(mu_)
  uint64_t tail_offset_ = 0;            // GUARDED_BY(mu_) end of framed data in the last segment
  uint64_t tail_capacity_ = 0;          // GUARDED_BY(mu_)
  uint64_t last_seq_ = 0;               // GUARDED_BY(mu_)
  uint32_t chain_ = 0;                  // GUARDED_BY(mu_)
  // Written under mu_; read without it (WaitDurable's fast path, durable_seq()).
  std::atomic<uint64_t> durable_{0};
  Gate gates_[2];            // gate of writer pass g: gates_[g % 2]
  uint64_t gen_ = 0;         // GUARDED_BY(mu_) writer passes begun
  bool in_pass_ = false;     // GUARDED_BY(mu_) a pass has taken work, not ended
  uint64_t taken_upto_ = 0;  // GUARDED_BY(mu_) last seq the current pass took
  // (taken_upto_ << 1) | (gen_ & 1), published at each pass's start, and last_seq_: what
  // kAlways's WaitDurable needs to pick its gate without the mutex.
  std::atomic<uint64_t> taken_{0};
  std::atomic<uint64_t> appended_{0};
  std::atomic<bool> unhealthy_{false};      // health_.state != kOk
  uint64_t synced_ = 0;                     // GUARDED_BY(mu_) covered by an fdatasync (hint field)
  Health health_;                           // GUARDED_BY(mu_)
  std::vector<uint64_t> segments_;          // GUARDED_BY(mu_)
  bool stop_ = false;                       // GUARDED_BY(mu_)
  bool writer_idle_ = false;                // GUARDED_BY(mu_)
  uint64_t syncs_ = 0, synced_events_ = 0;  // GUARDED_BY(mu_)
  // Emptied chunk buffers handed back by the writer thread, capacity kept, so framing
  // writes into memory that is already mapped instead of growing a fresh string (page
  // faults and reallocation copies were most of an append's cost). GUARDED_BY(mu_)
  std::vector<std::string> spare_;

  std::unique_ptr<File> file_;  // only the writer thread touches it after start
  std::thread thread_;
};

}  // namespace hrc::store
