// store/store.cc — Store::Open (lock, recovery, writer start), readers, snapshots.
#include "store/store.h"

#include <sys/random.h>

#include <algorithm>
#include <cstring>
#include <memory>

#include "store/file_system.h"
#include "store/record.h"
#include "store/recovery.h"
#include "store/segment.h"
#include "store/snapshot.h"
#include "store/writer.h"

namespace hrc::store {
namespace {

LogId NewLogId() {
  LogId id;
  size_t got = 0;
  while (got < id.bytes.size()) {
    ssize_t r = ::getrandom(id.bytes.data() + got, id.bytes.size() - got, 0);
    if (r > 0) got += static_cast<size_t>(r);
  }
  return id;
}

class StoreImpl;

class ReaderImpl final : public Reader {
 public:
  ReaderImpl(StoreImpl* store, uint64_t seq) : store_(store), next_(seq) {}
  Result<bool> Next(Record* out) override;

 private:
  Status OpenSegmentFor(uint64_t seq);
  // Makes [off, off+n) available in buf_ (reading from the file); false if the
  // file is shorter.
  Result<bool> Fill(uint64_t off, uint64_t n, bool refresh);
  std::span<const uint8_t> At(uint64_t off) const {
    return {reinterpret_cast<const uint8_t*>(buf_.get()) + (off - buf_off_),
            buf_len_ - (off - buf_off_)};
  }

  StoreImpl* const store_;
  uint64_t next_;
  std::unique_ptr<File> file_;
  std::string file_name_;
  uint64_t seg_first_ = 0;
  uint64_t off_ = 0;
  uint32_t chain_ = 0;
  // The read buffer: [buf_off_, buf_off_ + buf_len_) of the segment. Not zero-filled on
  // growth (a std::string's resize memset every 1 MiB refill, a quarter of replay's time).
  std::unique_ptr<char[]> buf_;
  uint64_t buf_cap_ = 0, buf_len_ = 0;
  uint64_t buf_off_ = 0;
  uint64_t durable_ = 0;  // the store's durable seq as last read; re-read when passed
};

class StoreImpl final : public Store {
 public:
  StoreImpl(const Options& o, FileSystem* fs) : options_(o), fs_(fs) {}

  Status Init() {
    std::string dir = options_.dir;
    if (!options_.read_only) {
      HRC_RETURN_IF_ERROR(fs_->MkDir(dir));
      auto lock = fs_->Lock(dir + "/LOCK");
      if (!lock.ok()) return lock.status();
      lock_ = std::move(*lock);
    }
    auto rec = Recover(fs_, dir, options_.max_payload_bytes, options_.read_only);
    if (!rec.ok()) return rec.status();
    report_ = rec->report;
    WriterStart start;
    start.log_id = rec->fresh ? NewLogId() : rec->log_id;
    log_id_ = start.log_id;
    start.segments = rec->segments;
    start.last_seq = rec->last_seq;
    start.last_chain = rec->fresh ? ChainSeed(log_id_) : rec->last_chain;
    start.tail_offset = rec->tail_offset;
    start.tail_capacity = rec->tail_capacity;
    if (options_.read_only) {
      segments_ = rec->segments;
      durable_ro_ = rec->last_seq;
      return Status::Ok();
    }
    std::string wal = dir + "/wal";
    if (rec->fresh) {
      SegmentHeader h{log_id_, 1, start.last_chain};
      auto f = CreateSegment(fs_, wal, h, options_.segment_bytes);
      if (f.ok()) {
        // Evidence for recovery that segment 1 exists (written after it does; an error
        // here only leaves weaker evidence, never false evidence).
        (void)WriteNewestSegment(fs_, wal, {log_id_, 1});
        start.tail = std::move(*f);
        start.segments.push_back(1);
        start.tail_offset = kSegmentHeaderSize;
        start.tail_capacity = options_.segment_bytes;
      } else if (f.status().code() == Code::kResourceExhausted) {
        start.health = {HealthState::kReadOnly,
                        ResourceExhausted("store is read-only: " + f.status().message())};
      } else {
        return f.status();
      }
    } else {
      auto f = fs_->Open(wal + "/" + SegmentName(rec->segments.back()), OpenMode::kReadWrite);
      if (!f.ok()) return f.status();
      start.tail = std::move(*f);
      if (rec->newest_recorded != rec->segments.back()) {
        // A log from before wal/NEWEST existed, or a crash between a roll and its update.
        (void)WriteNewestSegment(fs_, wal, {log_id_, rec->segments.back()});
      }
    }
    writer_ = std::make_unique<Writer>(fs_, wal, options_, std::move(start));
    return Status::Ok();
  }

  Result<uint64_t> Append(std::span<const Event> batch) override {
    if (!writer_) return FailedPrecondition("Append on a store opened read_only");
    return writer_->Append(batch);
  }
  Status WaitDurable(uint64_t seq, std::optional<std::chrono::milliseconds> timeout) override {
    if (!writer_) {
      return seq <= durable_ro_ ? Status::Ok()
                                : FailedPrecondition("WaitDurable on a read_only store");
    }
    return writer_->WaitDurable(seq, timeout);
  }
  uint64_t durable_seq() const override { return writer_ ? writer_->durable_seq() : durable_ro_; }
  uint64_t last_seq() const override { return writer_ ? writer_->last_seq() : durable_ro_; }
  Result<std::unique_ptr<Reader>> ReadFrom(uint64_t seq) override {
    if (seq == 0) seq = 1;
    if (seq > durable_seq() + 1) {
      return NotFound("ReadFrom(" + std::to_string(seq) + "): the log is durable only up to seq " +
                      std::to_string(durable_seq()));
    }
    return std::unique_ptr<Reader>(new ReaderImpl(this, seq));
  }
  Status WriteSnapshot(const Snapshot& s) override {
    if (!writer_) return FailedPrecondition("WriteSnapshot on a read_only store");
    if (s.seq > durable_seq()) {
      return InvalidArgument("WriteSnapshot at seq " + std::to_string(s.seq) +
                             " above the durable seq " + std::to_string(durable_seq()));
    }
    if (options_.durability == Durability::kNone) {
      // With `none` the records are only written to the OS; a snapshot is durable evidence
      // that its seq was reached (docs/log-format.md, "Recovery"), so sync the segment that
      // holds it first (earlier segments were synced at their roll).
      auto segs = segments();
      auto it = std::upper_bound(segs.begin(), segs.end(), s.seq);
      if (it != segs.begin()) {
        auto f = fs_->Open(options_.dir + "/wal/" + SegmentName(*(it - 1)), OpenMode::kReadWrite);
        if (!f.ok()) return f.status();
        HRC_RETURN_IF_ERROR((*f)->Sync());
      }
    }
    std::lock_guard<std::mutex> l(snap_mu_);
    return WriteSnapshotFile(fs_, options_.dir + "/snap", s, log_id_);
  }
  Result<std::optional<Snapshot>> LatestSnapshot(std::string_view key) override {
    std::lock_guard<std::mutex> l(snap_mu_);
    return FindLatestSnapshot(fs_, options_.dir + "/snap", key, log_id_, durable_seq());
  }
  Health health() const override { return writer_ ? writer_->health() : Health{}; }
  Stats stats() const override {
    return writer_ ? Stats{writer_->syncs(), writer_->synced_events()} : Stats{};
  }
  const LogId& log_id() const override { return log_id_; }
  const RecoveryReport& recovery() const override { return report_; }

  std::vector<uint64_t> segments() const { return writer_ ? writer_->segments() : segments_; }
  FileSystem* fs() const { return fs_; }
  const Options& options() const { return options_; }

 private:
  const Options options_;
  FileSystem* const fs_;
  std::unique_ptr<FileLock> lock_;
  LogId log_id_;
  RecoveryReport report_;
  std::vector<uint64_t> segments_;  // read_only
  uint64_t durable_ro_ = 0;         // read_only
  std::mutex snap_mu_;              // serialises snapshot writes and lookups
  std::unique_ptr<Writer> writer_;  // destroyed first (declared last)
};

constexpr uint64_t kReadChunk = 1 << 20;

Result<bool> ReaderImpl::Fill(uint64_t off, uint64_t n, bool refresh) {
  if (!refresh && off >= buf_off_ && off + n <= buf_off_ + buf_len_) return true;
  uint64_t want = std::max<uint64_t>(n, kReadChunk);
  if (want > buf_cap_) {
    buf_ = std::make_unique_for_overwrite<char[]>(want);
    buf_cap_ = want;
  }
  buf_len_ = 0;
  auto got = file_->PRead(off, buf_.get(), want);
  if (!got.ok()) return got.status();
  buf_len_ = *got;
  buf_off_ = off;
  return *got >= n;
}

Status ReaderImpl::OpenSegmentFor(uint64_t seq) {
  auto segs = store_->segments();
  auto it = std::upper_bound(segs.begin(), segs.end(), seq);
  if (it == segs.begin()) return NotFound("no segment holds seq " + std::to_string(seq));
  seg_first_ = *(it - 1);
  file_name_ = "wal/" + SegmentName(seg_first_);
  auto f = store_->fs()->Open(store_->options().dir + "/" + file_name_, OpenMode::kRead);
  if (!f.ok()) return f.status();
  file_ = std::move(*f);
  buf_len_ = 0;
  buf_off_ = 0;
  auto ok = Fill(0, kSegmentHeaderSize, true);
  if (!ok.ok()) return ok.status();
  SegmentHeader h;
  HRC_RETURN_IF_ERROR(
      DecodeSegmentHeader(At(0).subspan(0, std::min<size_t>(buf_len_, 64)), file_name_, &h));
  off_ = kSegmentHeaderSize;
  chain_ = h.prev_chain;
  return Status::Ok();
}

Result<bool> ReaderImpl::Next(Record* out) {
  if (next_ > durable_) {
    durable_ = store_->durable_seq();
    if (next_ > durable_) return false;
  }
  const uint32_t max = store_->options().max_payload_bytes;
  // Each pass returns, skips one record while positioning, or switches segment (once).
  bool switched = false;
  for (;;) {
    if (!file_) {
      HRC_RETURN_IF_ERROR(OpenSegmentFor(next_));
    }
    RecordHeader h;
    DecodeError e = DecodeError::kTruncated;
    for (int attempt = 0; attempt < 2; ++attempt) {
      auto have = Fill(off_, kRecordHeaderSize, attempt > 0);
      if (!have.ok()) return have.status();
      if (!*have) break;
      // Usually the buffer holds the whole record and one decode does; kTruncated means
      // the header is fine and the body runs past the buffer: read it and decode again.
      e = DecodeHeader(At(off_), max, &h);
      if (e == DecodeError::kTruncated) {
        auto body = Fill(off_, RecordSize(Get32(At(off_).data())), false);
        if (!body.ok()) return body.status();
        e = DecodeHeader(At(off_), max, &h);
      }
      if (e == DecodeError::kOk) break;
    }
    if (e == DecodeError::kOk && h.seq < next_) {  // positioning: skip earlier records
      if (CheckBody(At(off_), h, chain_) != DecodeError::kOk) {
        return DataLoss(file_name_ + " offset " + std::to_string(off_) + ": record seq " +
                        std::to_string(h.seq) + " fails its CRC");
      }
      chain_ = h.chain_crc;
      off_ += RecordSize(h.payload_len);
      continue;
    }
    if (e == DecodeError::kOk && h.seq == next_) {
      if (DecodeError b = CheckBody(At(off_), h, chain_); b != DecodeError::kOk) {
        return DataLoss(file_name_ + " offset " + std::to_string(off_) + ": record seq " +
                        std::to_string(h.seq) + ": " + std::string(DecodeErrorName(b)));
      }
      out->seq = h.seq;
      out->wall_time_ns = h.wall_time_ns;
      out->type = h.type;
      out->schema = h.schema;
      out->payload.assign(PayloadOf(At(off_), h));
      chain_ = h.chain_crc;
      off_ += RecordSize(h.payload_len);
      ++next_;
      return true;
    }
    // Not here: the record must start the next segment.
    auto segs = store_->segments();
    bool next_segment = std::binary_search(segs.begin(), segs.end(), next_) && seg_first_ != next_;
    if (!next_segment || switched) {
      return DataLoss(file_name_ + " offset " + std::to_string(off_) + ": expected durable seq " +
                      std::to_string(next_) + ", found " +
                      (e == DecodeError::kOk ? "seq " + std::to_string(h.seq)
                                             : std::string(DecodeErrorName(e))));
    }
    file_.reset();
    switched = true;
  }
}

}  // namespace

Result<std::unique_ptr<Store>> Store::Open(const Options& options) {
  if (options.dir.empty()) return InvalidArgument("store: Options::dir is empty");
  if (options.segment_bytes < 4096) {
    return InvalidArgument("store: segment_bytes " + std::to_string(options.segment_bytes) +
                           " is below the minimum 4096");
  }
  if (options.durability == Durability::kBatch &&
      (options.batch_interval_ms <= 0 || options.batch_max_events == 0)) {
    return InvalidArgument(
        "store: batch durability needs batch_interval_ms > 0 and "
        "batch_max_events > 0");
  }
  FileSystem* fs = options.fs ? options.fs : FileSystem::Posix();
  auto s = std::make_unique<StoreImpl>(options, fs);
  if (Status st = s->Init(); !st.ok()) return st.Prefixed("opening store " + options.dir);
  return std::unique_ptr<Store>(std::move(s));
}

}  // namespace hrc::store
