// store/store.h — hrcd's append-only event log: the only source of truth about a cell.
//
// A data directory holds `wal/<first_seq:020>.seg` segment files (framing in
// docs/log-format.md), `snap/` snapshots and a `LOCK` file. One writer thread
// frames, writes and syncs records with group commit; readers see only records
// covered by a completed sync (the durable watermark). Open recovers: a torn
// tail of the last segment is cut (the bytes kept as `*.broken`), any other
// damage refuses to open with the file, byte offset, expected and found value.
//
// The store never interprets `type`, `schema` or the payload: it frames bytes.
// It reads no clock for records (wall time comes from the caller); the only
// randomness is the log id drawn once when a new log is created.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::store {

class FileSystem;  // store/file_system.h: POSIX, or a fault-injecting one for tests.

enum class Durability {
  kAlways,  // an append is durable only after the fdatasync that covers it (default)
  kBatch,   // fdatasync every batch_interval_ms or batch_max_events, whichever first
  kNone,    // never fdatasync; durable = written to the OS (lost on power failure)
};

struct Options {
  // Data directory; created if missing. Required.
  std::string dir;
  // Default: kAlways. kBatch and kNone are explicit, weaker choices.
  Durability durability = Durability::kAlways;
  // kBatch only. Default: 10 ms.
  int batch_interval_ms = 10;
  // kBatch only. Default: 1024 events.
  uint32_t batch_max_events = 1024;
  // Largest payload Append accepts; a reader also refuses larger records. Default: 1 MiB.
  uint32_t max_payload_bytes = 1u << 20;
  // Preallocated size of a segment; a record that does not fit starts the next
  // one (a segment grows to hold a single record larger than this).
  // Default: 64 MiB. Tests use 64 KiB.
  uint64_t segment_bytes = 64ull << 20;
  // Append blocks while more than this many framed bytes wait for the writer.
  // Default: 64 MiB.
  uint64_t max_pending_bytes = 64ull << 20;
  // File calls go through this; nullptr = the real POSIX file system. Not owned;
  // must outlive the Store and every Reader.
  FileSystem* fs = nullptr;
  // Open without taking the lock or starting the writer, and change nothing on
  // disk: a torn tail is reported in recovery() but not cut; Append is refused.
  // For `hrcctl log dump` and tools reading a live daemon's directory. Default: false.
  bool read_only = false;
};

// One event handed to Append. `payload` is copied before Append returns.
struct Event {
  uint16_t type = 0;          // the daemon's record type (input/derived/meta); opaque here
  uint16_t schema = 0;        // payload schema version; opaque here
  int64_t wall_time_ns = 0;   // for people; the fold never reads it
  std::string_view payload;   // at most Options::max_payload_bytes
};

// One record read back.
struct Record {
  uint64_t seq = 0;  // 1, 2, 3, ... with no gaps
  int64_t wall_time_ns = 0;
  uint16_t type = 0;
  uint16_t schema = 0;
  std::string payload;
};

// 16 random bytes naming one log; every segment header carries it.
struct LogId {
  std::array<uint8_t, 16> bytes{};
  std::string Hex() const;
  friend bool operator==(const LogId&, const LogId&) = default;
};

enum class HealthState {
  kOk,
  kReadOnly,  // disk full before anything was written: appends refused, reads served
  kFailed,    // write/sync error after bytes were written: nothing more is acknowledged
};

struct Health {
  HealthState state = HealthState::kOk;
  Status status;  // ok, or why (kResourceExhausted "disk full: ...", kDataLoss "...")
};

// What Open found and did. `cut` is empty unless a torn tail was cut (or, with
// read_only, would be cut on the next writable open).
struct RecoveryReport {
  uint64_t first_seq = 0;  // 0 for an empty log
  uint64_t last_seq = 0;
  uint32_t segments = 0;
  std::string cut;                       // "wal/…seg: cut 123 bytes at offset 4096 (…)"
  std::vector<std::string> removed_temp;  // stray temp files removed (paths relative to dir)
};

// Counters for benchmarks and `daemon.status`.
struct Stats {
  uint64_t syncs = 0;          // fdatasyncs completed by the writer
  uint64_t synced_events = 0;  // events they covered (synced_events / syncs = group size)
};

struct Snapshot {
  std::string key;                      // caller's key (model hash, schema, daemon version)
  uint64_t seq = 0;                     // the state covers records 1..seq
  std::array<uint8_t, 32> state_hash{};  // SHA-256 of the canonical state at seq (caller's)
  std::string bytes;                    // opaque state
};

// Reads records in seq order, only up to the durable watermark at each call.
// After Next returns false it may be called again later to pick up records that
// became durable since (tailing). [one thread at a time] The Store must outlive it.
class Reader {
 public:
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  Reader(Reader&&) = delete;
  Reader& operator=(Reader&&) = delete;
  virtual ~Reader() = default;

  // true and *out filled; false when no durable record is left; kDataLoss if a
  // record fails its checks (the store verified it at open, so that is new damage).
  virtual Result<bool> Next(Record* out) = 0;

 protected:
  Reader() = default;
};

class Store {
 public:
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;
  Store(Store&&) = delete;
  Store& operator=(Store&&) = delete;
  // Stops the writer after it wrote (and, for kAlways/kBatch, synced) what was appended.
  virtual ~Store() = default;

  // Opens or creates the log in options.dir, runs recovery, takes the directory
  // lock (kAlreadyExists if another process holds it) and starts the writer.
  // Refuses with kDataLoss on damage that is not a torn tail.
  static Result<std::unique_ptr<Store>> Open(const Options& options);

  // Assigns consecutive seqs to the batch (atomically: no other append
  // interleaves) and returns the last one: a durability ticket. Does not wait for
  // I/O (it may block on max_pending_bytes). kInvalidArgument for an empty batch
  // or an oversized payload (nothing appended); kResourceExhausted when read-only
  // (disk full); kDataLoss after a write/sync failure. [thread-safe]
  virtual Result<uint64_t> Append(std::span<const Event> batch) = 0;

  // Blocks until durable_seq() >= seq. kDeadlineExceeded on timeout; the store's
  // health status if it failed or went read-only before covering seq;
  // kInvalidArgument if seq > last_seq(). [thread-safe]
  virtual Status WaitDurable(uint64_t seq,
                             std::optional<std::chrono::milliseconds> timeout = std::nullopt) = 0;

  // Highest seq covered by a completed sync (kNone: a completed write). [thread-safe]
  virtual uint64_t durable_seq() const = 0;
  // Highest seq assigned by Append (>= durable_seq()). [thread-safe]
  virtual uint64_t last_seq() const = 0;

  // A reader positioned at `seq` (1 = from the start). kNotFound if seq >
  // durable_seq() + 1. [thread-safe]
  virtual Result<std::unique_ptr<Reader>> ReadFrom(uint64_t seq) = 0;

  // Writes snapshot atomically (temp, fsync, rename, dir fsync). REQUIRES
  // snapshot.seq <= durable_seq() (kInvalidArgument otherwise). Older snapshots
  // are kept (the newest few) so a corrupt newest one falls back. [thread-safe]
  virtual Status WriteSnapshot(const Snapshot& snapshot) = 0;

  // The newest snapshot that validates (CRC, log id, seq <= last durable seq) and
  // whose key equals `key`; nullopt if none (replay from zero). Snapshots that fail
  // validation are skipped, never returned. [thread-safe]
  virtual Result<std::optional<Snapshot>> LatestSnapshot(std::string_view key) = 0;

  virtual Health health() const = 0;           // [thread-safe]
  virtual Stats stats() const = 0;             // [thread-safe]
  virtual const LogId& log_id() const = 0;      // fixed at open [thread-safe]
  virtual const RecoveryReport& recovery() const = 0;  // fixed at open [thread-safe]

 protected:
  Store() = default;
};

// Offline checks for `hrcctl log`. Neither takes the lock nor needs a Store.

struct Problem {
  std::string file;    // relative to dir, e.g. "wal/00000000000000000001.seg"
  uint64_t offset = 0;
  std::string what;    // "expected seq 17, found 19"
  bool torn_tail = false;  // a crash artefact open would cut, not corruption
};

struct VerifyReport {
  LogId log_id;
  uint64_t first_seq = 0;
  uint64_t last_seq = 0;  // last seq of the valid prefix
  uint64_t records = 0;
  std::vector<Problem> problems;  // every problem found, in file order
  bool ok() const;  // no problem other than a torn tail
};

// Scans every segment of dir; reports every problem (not only the first).
// The error status is only for I/O failures (unreadable directory).
Result<VerifyReport> Verify(const std::string& dir, FileSystem* fs = nullptr);

// Cuts the log at its first problem, whatever it is: the bytes from there to the
// end of that segment and every later segment are moved aside as `*.broken`
// files. Returns one line per cut ("wal/…seg: cut bytes [4096, 8192) → …broken").
// The only operation that ever drops records beyond a torn tail. Takes the lock.
Result<std::vector<std::string>> Repair(const std::string& dir, FileSystem* fs = nullptr);

}  // namespace hrc::store
