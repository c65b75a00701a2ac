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
  last_seq_ = synced_ = start.last_seq;
  durable_.store(start.last_seq);
  taken_upto_ = start.last_seq;
  taken_.store(start.last_seq << 1);
  appended_.store(start.last_seq);
  unhealthy_.store(start.health.state != HealthState::kOk);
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
  unhealthy_.store(true);
  health_.status = DataLoss("store failed, nothing after seq " + std::to_string(durable_) +
                            " is acknowledged; the next open recovers: " + s.ToString());
  durable_cv_.notify_all();
  space_cv_.notify_all();
}

bool Writer::BumpGates(uint64_t gen, bool all) {
  bool sleepers = false;
  for (int i = 0; i < 2; ++i) {
    if (!all && static_cast<uint64_t>(i) != gen % 2) continue;
    gates_[i].word.fetch_add(1, std::memory_order_release);
    sleepers = sleepers || gates_[i].sleepers.load() > 0;
  }
  return sleepers;
}

void Writer::WakeGates(uint64_t gen, bool all) {
  for (int i = 0; i < 2; ++i) {
    if (all || static_cast<uint64_t>(i) == gen % 2) gates_[i].word.notify_all();
  }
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
  // A batch that fits in a new segment but not in the rest of this one starts the new one
  // (the rest stays zeros), so a roll that fails (disk full) refuses the whole batch.
  const bool roll_first =
      tail_offset_ + bytes > tail_capacity_ && kSegmentHeaderSize + bytes <= options_.segment_bytes;
  for (size_t i = 0; i < batch.size(); ++i) {
    const Event& e = batch[i];
    uint64_t size = RecordSize(e.payload.size());
    const bool roll = (i == 0 && roll_first) || tail_offset_ + size > tail_capacity_;
    if (chunks_.empty() || roll || chunks_.back().bytes.size() + size > kChunkBytes) {
      Chunk c;
      if (roll) {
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
  appended_.store(ticket, std::memory_order_release);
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
  std::unique_lock<std::mutex> l(mu_);
  for (;;) {
    auto ready = [&] { return stop_ || !chunks_.empty(); };
    if (!ready()) {
      writer_idle_ = true;
      if (batch && written > synced_) {
        work_cv_.wait_until(l, last_sync + interval, ready);
      } else {
        work_cv_.wait(l, ready);
      }
      writer_idle_ = false;
    }
    if (!always && !stop_ && pending_bytes_ < kLingerBytes) {
      // kNone/kBatch have no fdatasync to gather a group behind: linger briefly so
      // one pwrite carries many appends instead of one wake-up per append. (kAlways
      // never lingers: what arrives during a sync is the next group.)
      work_cv_.wait_for(l, kLinger, [&] { return stop_ || pending_bytes_ >= kLingerBytes; });
    }
    if (health_.state == HealthState::kFailed) {
      chunks_.clear();
      pending_bytes_ = 0;
      space_cv_.notify_all();
      if (stop_) return;
      work_cv_.wait(l, [&] { return stop_ || !chunks_.empty(); });
      continue;
    }
    work.swap(chunks_);
    bool stopping = stop_ && work.empty();
    uint64_t taken = 0;
    for (const auto& c : work) taken += c.bytes.size();
    pending_bytes_ -= taken;
    const uint64_t gen = ++gen_;
    in_pass_ = true;
    taken_upto_ = last_seq_;
    taken_.store((taken_upto_ << 1) | (gen & 1));
    uint64_t synced_before = synced_;
    l.unlock();
    if (taken > 0) space_cv_.notify_all();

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
          synced_ = written;
          durable_.store(written);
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
        // Durable evidence that this segment exists (recovery refuses a log whose newest
        // segment is older); an error leaves older evidence, never wrong evidence.
        (void)WriteNewestSegment(fs_, wal_dir_, {log_id_, c.header.first_seq});
        std::lock_guard<std::mutex> g(mu_);
        segments_.push_back(c.header.first_seq);
      }
      err = file_->PWrite(c.offset, c.bytes.data(), c.bytes.size());
      if (!err.ok()) break;
      written = c.last_seq;
    }
    bool due = always ||
               (batch && (written - synced_before >= options_.batch_max_events ||
                          Clock::now() - last_sync >= interval || stopping)) ||
               (stopping && written > synced_before);
    bool did_sync = false;
    if (err.ok() && file_ && due && written > synced_before) {
      err = file_->Sync();
      last_sync = Clock::now();
      did_sync = err.ok();
    }
    l.lock();
    if (did_sync) {
      synced_events_ += written - synced_before;
      ++syncs_;
      synced_ = written;
    }
    for (auto& c : work) {
      if (spare_.size() >= kMaxSpares || c.bytes.capacity() > kMaxSpareCapacity) continue;
      c.bytes.clear();
      spare_.push_back(std::move(c.bytes));
    }
    work.clear();
    in_pass_ = false;
    if (!err.ok()) {
      if (read_only) {
        // Disk full before anything of the new segment was written: what was
        // durable stays served, nothing more is accepted.
        health_.state = HealthState::kReadOnly;
        unhealthy_.store(true);
        health_.status =
            ResourceExhausted(err.message() + "; appends after seq " + std::to_string(durable_) +
                              " are refused, reads are served; free space and restart");
        chunks_.clear();
        pending_bytes_ = 0;
        durable_cv_.notify_all();
        space_cv_.notify_all();
      } else {
        Fail(err);
      }
      BumpGates(gen, true);
      const bool stop = stop_;
      l.unlock();
      WakeGates(gen, true);
      if (stop) return;
      l.lock();
      continue;
    }
    durable_.store(always || batch ? synced_ : written);
    durable_cv_.notify_all();  // timed waiters only; no syscall when there are none
    if (BumpGates(gen, false)) {
      // Wake outside the lock, then look for the next group at once: the appends that
      // arrived during the sync are already pending.
      l.unlock();
      WakeGates(gen, false);
      l.lock();
    }
    if (stopping) return;
  }
}

Status Writer::WaitDurable(uint64_t seq, std::optional<std::chrono::milliseconds> timeout) {
  if (durable_.load(std::memory_order_acquire) >= seq) return Status::Ok();
  if (!timeout && options_.durability == Durability::kAlways &&
      seq <= appended_.load(std::memory_order_acquire)) {
    // Without the mutex (a producer then takes it once per append, in Append): with
    // kAlways every pass syncs all it took, so a seq taken by a pass that has ended is
    // durable (or the store failed), and one not yet taken is in the next pass.
    for (;;) {
      const uint64_t t = taken_.load();
      const bool taken = seq <= (t >> 1);
      Gate& g = gates_[(t & 1) ^ (taken ? 0 : 1)];
      const uint32_t word = g.word.load();
      g.sleepers.fetch_add(1);
      if (durable_.load() >= seq) {
        g.sleepers.fetch_sub(1);
        return Status::Ok();
      }
      if (taken_.load() != t) {  // a pass began meanwhile: pick again
        g.sleepers.fetch_sub(1);
        continue;
      }
      if (unhealthy_.load()) {  // failed or read-only: set before the gates are bumped
        g.sleepers.fetch_sub(1);
        std::lock_guard<std::mutex> l(mu_);
        return durable_ >= seq ? Status::Ok() : health_.status;
      }
      g.word.wait(word);
      g.sleepers.fetch_sub(1);
      if (durable_.load() >= seq) return Status::Ok();
    }
  }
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
    while (!done()) {
      // The pass that took seq ends its gate; one that has not taken it yet is the next.
      const bool current = in_pass_ && seq <= taken_upto_;
      Gate& g = gates_[(gen_ + (current ? 0 : 1)) % 2];
      const uint32_t word = g.word.load(std::memory_order_acquire);
      g.sleepers.fetch_add(1);
      l.unlock();
      g.word.wait(word, std::memory_order_acquire);
      g.sleepers.fetch_sub(1);
      if (durable_.load(std::memory_order_acquire) >= seq) return Status::Ok();
      l.lock();
    }
  }
  if (durable_ >= seq) return Status::Ok();
  return health_.status;
}

uint64_t Writer::durable_seq() const { return durable_.load(std::memory_order_acquire); }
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
