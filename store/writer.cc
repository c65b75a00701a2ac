// store/writer.cc — group commit; see writer.h.
#include "store/writer.h"

#include "store/record.h"

namespace hrc::store {
namespace {
constexpr uint64_t kLingerBytes = 256 * 1024;
constexpr auto kLinger = std::chrono::microseconds(200);
// Chunks are cut at kChunkBytes (a record larger than that gets a chunk of its own), so a
// producer far ahead of the writer fills a queue of bounded buffers, not one growing one.
// A new chunk's buffer starts with room for a whole chunk; the writer hands emptied
// buffers back (spare_), keeping at most kMaxSpares of up to kMaxSpareCapacity each.
constexpr size_t kChunkBytes = 1u << 20;
constexpr size_t kChunkReserve = kChunkBytes;
constexpr size_t kMaxSpareCapacity = 8u << 20;
constexpr size_t kMaxSpares = 4;
}  // namespace

Writer::Writer(FileSystem* fs, std::string wal_dir, const Options& options, WriterStart start)
    : fs_(fs), wal_dir_(std::move(wal_dir)), options_(options), log_id_(start.log_id) {
  tail_offset_ = start.tail_offset;
  tail_capacity_ = start.tail_capacity;
  last_seq_ = durable_ = synced_ = start.last_seq;
  chain_ = start.last_chain;
  health_ = start.health;
  segments_ = std::move(start.segments);
  file_ = std::move(start.tail);
  thread_ = std::thread([this] { Run(); });
}

Writer::~Writer() {
  {
    std::lock_guard<std::mutex> l(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  thread_.join();
}

void Writer::Fail(Status s) {
  if (health_.state == HealthState::kFailed) return;
  health_.state = HealthState::kFailed;
  health_.status = DataLoss("store failed, nothing after seq " + std::to_string(durable_) +
                            " is acknowledged; the next open recovers: " + s.ToString());
  durable_cv_.notify_all();
  space_cv_.notify_all();
}

Result<uint64_t> Writer::Append(std::span<const Event> batch) {
  if (batch.empty()) return InvalidArgument("Append: empty batch");
  uint64_t bytes = 0;
  for (size_t i = 0; i < batch.size(); ++i) {
    if (batch[i].payload.size() > options_.max_payload_bytes) {
      return InvalidArgument("Append: event " + std::to_string(i) + " of the batch has a " +
                             std::to_string(batch[i].payload.size()) +
                             "-byte payload, above max_payload_bytes " +
                             std::to_string(options_.max_payload_bytes));
    }
    bytes += RecordSize(batch[i].payload.size());
  }
  std::unique_lock<std::mutex> l(mu_);
  space_cv_.wait(l, [&] {
    return health_.state != HealthState::kOk || pending_bytes_ == 0 ||
           pending_bytes_ + bytes <= options_.max_pending_bytes;
  });
  if (health_.state != HealthState::kOk) return health_.status;
  for (const Event& e : batch) {
    uint64_t size = RecordSize(e.payload.size());
    if (chunks_.empty() || tail_offset_ + size > tail_capacity_ ||
        chunks_.back().bytes.size() + size > kChunkBytes) {
      Chunk c;
      if (tail_offset_ + size > tail_capacity_) {
        c.roll = true;
        c.header = {log_id_, last_seq_ + 1, chain_};
        c.capacity = std::max<uint64_t>(options_.segment_bytes, kSegmentHeaderSize + size);
        tail_offset_ = kSegmentHeaderSize;
        tail_capacity_ = c.capacity;
      }
      c.offset = tail_offset_;
      c.first_seq = last_seq_ + 1;
      if (!spare_.empty()) {
        c.bytes = std::move(spare_.back());
        spare_.pop_back();
      } else {
        c.bytes.reserve(kChunkReserve);
      }
      chunks_.push_back(std::move(c));
    }
    Chunk& c = chunks_.back();
    ++last_seq_;
    chain_ = EncodeRecord(last_seq_, synced_, e, chain_, &c.bytes);
    c.last_seq = last_seq_;
    tail_offset_ += size;
  }
  pending_bytes_ += bytes;
  uint64_t ticket = last_seq_;
  bool wake = writer_idle_;
  l.unlock();
  if (wake) work_cv_.notify_one();
  return ticket;
}

void Writer::Run() {
  using Clock = std::chrono::steady_clock;
  const bool always = options_.durability == Durability::kAlways;
  const bool batch = options_.durability == Durability::kBatch;
  const auto interval = std::chrono::milliseconds(options_.batch_interval_ms);
  auto last_sync = Clock::now();
  uint64_t written = 0;  // last seq written (not necessarily synced)
  {
    std::lock_guard<std::mutex> l(mu_);
    written = durable_;
  }
  std::deque<Chunk> work;
  for (;;) {
    std::unique_lock<std::mutex> l(mu_);
    auto ready = [&] { return stop_ || !chunks_.empty(); };
    writer_idle_ = true;
    if (batch && written > synced_) {
      work_cv_.wait_until(l, last_sync + interval, ready);
    } else {
      work_cv_.wait(l, ready);
    }
    writer_idle_ = false;
    if (!always && !stop_ && pending_bytes_ < kLingerBytes) {
      // kNone/kBatch have no fdatasync to gather a group behind: linger briefly so
      // one pwrite carries many appends instead of one wake-up per append.
      work_cv_.wait_for(l, kLinger, [&] { return stop_ || pending_bytes_ >= kLingerBytes; });
    }
    if (health_.state == HealthState::kFailed) {
      chunks_.clear();
      pending_bytes_ = 0;
      space_cv_.notify_all();
      if (stop_) return;
      continue;
    }
    work.swap(chunks_);
    bool stopping = stop_ && work.empty();
    uint64_t taken = 0;
    for (const auto& c : work) taken += c.bytes.size();
    pending_bytes_ -= taken;
    uint64_t synced_before = synced_;
    l.unlock();
    space_cv_.notify_all();

    Status err;
    bool read_only = false;
    for (auto& c : work) {
      if (c.roll) {
        // Seal the current segment before the next one exists (recovery relies on it).
        if (file_ && written > synced_before) {
          err = file_->Sync();
          if (!err.ok()) break;
          synced_before = written;
          std::lock_guard<std::mutex> g(mu_);
          synced_events_ += written - synced_;
          synced_ = durable_ = written;
          ++syncs_;
          durable_cv_.notify_all();
        }
        auto f = CreateSegment(fs_, wal_dir_, c.header, c.capacity);
        if (!f.ok()) {
          err = f.status();
          read_only = err.code() == Code::kResourceExhausted;
          break;
        }
        file_ = std::move(*f);
        std::lock_guard<std::mutex> g(mu_);
        segments_.push_back(c.header.first_seq);
      }
      err = file_->PWrite(c.offset, c.bytes.data(), c.bytes.size());
      if (!err.ok()) break;
      written = c.last_seq;
    }
    bool due = always || (batch && (written - synced_before >= options_.batch_max_events ||
                                    Clock::now() - last_sync >= interval || stopping)) ||
               (stopping && written > synced_before);
    if (err.ok() && file_ && due && written > synced_before) {
      err = file_->Sync();
      last_sync = Clock::now();
      if (err.ok()) {
        std::lock_guard<std::mutex> g(mu_);
        synced_events_ += written - synced_before;
        ++syncs_;
        synced_ = written;
      }
    }
    l.lock();
    for (auto& c : work) {
      if (spare_.size() >= kMaxSpares || c.bytes.capacity() > kMaxSpareCapacity) continue;
      c.bytes.clear();
      spare_.push_back(std::move(c.bytes));
    }
    work.clear();
    if (!err.ok()) {
      if (read_only) {
        // Disk full before anything of the new segment was written: what was
        // durable stays served, nothing more is accepted.
        health_.state = HealthState::kReadOnly;
        health_.status = ResourceExhausted(
            "store is read-only: " + err.message() + "; appends after seq " +
            std::to_string(durable_) + " are refused, reads are served; free space and restart");
        chunks_.clear();
        pending_bytes_ = 0;
        durable_cv_.notify_all();
        space_cv_.notify_all();
      } else {
        Fail(err);
      }
      if (stop_) return;
      continue;
    }
    durable_ = always || batch ? synced_ : written;
    durable_cv_.notify_all();
    if (stopping) return;
  }
}

Status Writer::WaitDurable(uint64_t seq, std::optional<std::chrono::milliseconds> timeout) {
  std::unique_lock<std::mutex> l(mu_);
  if (seq > last_seq_) {
    return InvalidArgument("WaitDurable(" + std::to_string(seq) + "): seq above last appended " +
                           std::to_string(last_seq_));
  }
  auto done = [&] { return durable_ >= seq || health_.state != HealthState::kOk; };
  if (timeout) {
    if (!durable_cv_.wait_for(l, *timeout, done)) {
      return Status(Code::kDeadlineExceeded, "WaitDurable(" + std::to_string(seq) +
                                                 "): not durable after " +
                                                 std::to_string(timeout->count()) + " ms");
    }
  } else {
    durable_cv_.wait(l, done);
  }
  if (durable_ >= seq) return Status::Ok();
  return health_.status;
}

uint64_t Writer::durable_seq() const {
  std::lock_guard<std::mutex> l(mu_);
  return durable_;
}
uint64_t Writer::last_seq() const {
  std::lock_guard<std::mutex> l(mu_);
  return last_seq_;
}
Health Writer::health() const {
  std::lock_guard<std::mutex> l(mu_);
  return health_;
}
std::vector<uint64_t> Writer::segments() const {
  std::lock_guard<std::mutex> l(mu_);
  return segments_;
}
uint64_t Writer::syncs() const {
  std::lock_guard<std::mutex> l(mu_);
  return syncs_;
}
uint64_t Writer::synced_events() const {
  std::lock_guard<std::mutex> l(mu_);
  return synced_events_;
}

}  // namespace hrc::store
