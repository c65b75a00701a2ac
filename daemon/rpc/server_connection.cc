// daemon/rpc/server_connection.cc — one client connection: start and close, the outgoing
// queue (bounded notifications, dropping a slow subscriber), line and idle timers, writes;
// and the subscription sinks that feed it from backend threads (the top of server.cc).
#include <algorithm>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "daemon/rpc/server_internal.h"

namespace hrc::rpc {

void Connection::Start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->last_activity_ = SteadyClock::now();
    if (self->shared_->options.idle_timeout_ms > 0) {
      self->ArmIdle(std::chrono::milliseconds(self->shared_->options.idle_timeout_ms));
    }
    self->ReadMore();
  });
}

// Thread: any. Closes the connection on its strand.
void Connection::Close() {
  asio::post(strand_, [self = shared_from_this()] { self->DoClose(); });
}

// Thread: any backend thread, via a sink (REQUIRES the sink's mu_). A live notification,
// subject to the queue bound; false once closed or dropped.
bool Connection::EnqueueEvent(SubscriptionId sub, const Event& event, bool bounded) {
  std::string line = EventLine(sub, event);
  std::lock_guard lock(out_mu_);
  if (closed_ || dropping_) return false;
  if (bounded && queued_notifications_ >= shared_->options.subscriber_queue) {
    DropLocked(sub, std::to_string(queued_notifications_) +
                        " notifications queued unread (socket.subscriber_queue)");
    return false;
  }
  return EnqueueLocked(std::move(line), true);
}

// Thread: any (a sink whose history-phase buffer overflowed).
void Connection::Drop(SubscriptionId sub, const std::string& why) {
  std::lock_guard lock(out_mu_);
  DropLocked(sub, why);
}

size_t Connection::queued_notifications() {
  std::lock_guard lock(out_mu_);
  return queued_notifications_;
}

// Thread: any. Delivers the answer of control request `token` on the strand.
void Connection::DeliverControl(uint64_t token, CachedAnswer a) {
  asio::post(strand_, [self = shared_from_this(), token, a = std::move(a)] {
    auto it = self->pending_control_.find(token);
    if (it == self->pending_control_.end()) return;
    auto fn = std::move(it->second);
    self->pending_control_.erase(it);
    self->Guarded([&] { fn(a); });
    self->StartWrite();
  });
}

std::string Connection::EventLine(SubscriptionId sub, const Event& event) {
  std::string params = "{\"subscription\":" + std::to_string(sub) + ",\"event\":";
  params += event.json ? *event.json : std::string("null");
  params += '}';
  return EncodeNotification(kEventNotification, params);
}

bool Connection::Enqueue(std::string line, bool notification) {
  std::lock_guard lock(out_mu_);
  return EnqueueLocked(std::move(line), notification);
}

// REQUIRES: out_mu_ held. On the strand the caller flushes with StartWrite(); from other
// threads a kick is posted.
bool Connection::EnqueueLocked(std::string line, bool notification) {
  if (closed_) return false;
  line += '\n';
  out_bytes_ += line.size();
  if (notification) ++queued_notifications_;
  out_.push_back(Out{std::move(line), notification});
  if (!writing_ && !kick_posted_ && !strand_.running_in_this_thread()) {
    kick_posted_ = true;
    asio::post(strand_, [self = shared_from_this()] { self->Kick(); });
  }
  return true;
}

// REQUIRES: out_mu_ held. Slow subscriber: discard the unsent notifications, tell it, and
// close the connection after that line or after the grace period.
void Connection::DropLocked(SubscriptionId sub, const std::string& why) {
  if (closed_ || dropping_) return;
  dropping_ = true;
  shared_->dropped_subscribers++;
  std::deque<Out> kept;
  for (Out& o : out_) {
    if (o.notification) {
      --queued_notifications_;
      out_bytes_ -= o.data.size();
    } else {
      kept.push_back(std::move(o));
    }
  }
  out_.swap(kept);
  json params = {{"subscription", sub},
                 {"reason", "slow subscriber dropped: " + why},
                 {"queue_limit", shared_->options.subscriber_queue}};
  EnqueueLocked(EncodeNotification(kDroppedNotification, DumpJson(params)), false);
  asio::post(strand_, [self = shared_from_this()] { self->AfterDrop(); });
}

// Strand. Tells the client why and closes it once that line is written (or after
// drop_grace_ms if it does not read).
void Connection::CloseWithError(const RpcError& e) {
  {
    std::lock_guard lock(out_mu_);
    if (closed_ || dropping_) return;
    dropping_ = true;
    EnqueueLocked(EncodeError(json(nullptr), e), false);
  }
  shared_->timed_out_total++;
  shared_->errors_total++;
  AfterDrop();
}

// Strand. Bytes arrived: a line in progress ends at a '\n'; bytes after the last '\n'
// begin one, which must end within line_timeout_ms.
void Connection::NoteBytes(const char* p, size_t n) {
  if (n == 0) return;
  last_activity_ = SteadyClock::now();
  const void* last_nl = ::memrchr(p, '\n', n);
  if (last_nl != nullptr) {
    partial_ = false;
    ++line_gen_;
    line_timer_.cancel();
    if (static_cast<const char*>(last_nl) + 1 < p + n) StartLine();
  } else if (!partial_) {
    StartLine();
  }
}

void Connection::StartLine() {
  partial_ = true;
  const int ms = shared_->options.line_timeout_ms;
  if (ms <= 0) return;
  const uint64_t gen = ++line_gen_;
  line_timer_.expires_after(std::chrono::milliseconds(ms));
  line_timer_.async_wait([self = shared_from_this(), gen, ms](const asio::error_code& ec) {
    if (ec || gen != self->line_gen_ || !self->partial_) return;
    self->CloseWithError(
        RpcError{kDeadlineExceeded, "no complete request line within " + std::to_string(ms) +
                                        " ms of its first byte (socket.line_timeout_ms); end each "
                                        "request with \"\\n\"; closing the connection"});
  });
}

void Connection::ArmIdle(std::chrono::milliseconds after) {
  idle_timer_.expires_after(after);
  idle_timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
    if (!ec) self->CheckIdle();
  });
}

// Strand. Idle: no request being answered, no subscription, nothing unwritten, and no
// byte received or answer written for idle_timeout_ms.
void Connection::CheckIdle() {
  if (closed_flag()) return;
  const auto limit = std::chrono::milliseconds(shared_->options.idle_timeout_ms);
  bool busy = inflight_ > 0 || !subs_.empty() || !pending_control_.empty();
  {
    std::lock_guard lock(out_mu_);
    busy = busy || writing_ || !out_.empty() || dropping_;
  }
  const auto since = SteadyClock::now() - last_activity_;
  if (!busy && since >= limit) {
    return CloseWithError(RpcError{
        kDeadlineExceeded,
        "idle for " + std::to_string(shared_->options.idle_timeout_ms) +
            " ms with no request and no subscription (socket.idle_timeout_ms); closing the "
            "connection, reconnect when needed"});
  }
  ArmIdle(busy ? limit
               : std::chrono::duration_cast<std::chrono::milliseconds>(limit - since) +
                     std::chrono::milliseconds(1));
}

// Strand.
void Connection::AfterDrop() {
  drop_timer_.expires_after(std::chrono::milliseconds(shared_->options.drop_grace_ms));
  drop_timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
    if (!ec) self->DoClose();
  });
  UnsubscribeAll();
  StartWrite();
  MaybeClose();
}

void Connection::Kick() {
  {
    std::lock_guard lock(out_mu_);
    kick_posted_ = false;
  }
  StartWrite();
}

void Connection::StartWrite() {
  std::lock_guard lock(out_mu_);
  if (writing_ || closed_ || out_.empty()) return;
  writing_ = true;
  wbatch_.clear();
  while (!out_.empty() && wbatch_.size() < 256) {
    wbatch_.push_back(std::move(out_.front()));
    out_.pop_front();
  }
  std::vector<asio::const_buffer> bufs;
  bufs.reserve(wbatch_.size());
  for (const Out& o : wbatch_) bufs.push_back(asio::buffer(o.data));
  asio::async_write(socket_, bufs, [self = shared_from_this()](const asio::error_code& ec, size_t) {
    self->WriteDone(ec);
  });
}

void Connection::WriteDone(const asio::error_code& ec) {
  {
    std::lock_guard lock(out_mu_);
    writing_ = false;
    for (const Out& o : wbatch_) {
      out_bytes_ -= o.data.size();
      if (o.notification) --queued_notifications_;
    }
    wbatch_.clear();
  }
  if (ec) {
    DoClose();
    return;
  }
  last_activity_ = SteadyClock::now();
  PumpHistory();
  StartWrite();
  if (MaybeClose()) return;
  ProcessInput();
  StartWrite();
  ReadMore();
}

// Strand. Closes a dropped subscriber once its final line is written, and a peer that
// shut its sending side once every answer is written (unless it still subscribes).
bool Connection::MaybeClose() {
  bool close = false;
  {
    std::lock_guard lock(out_mu_);
    bool flushed = !writing_ && out_.empty();
    close = flushed && (dropping_ ||
                        (read_eof_ && inflight_ == 0 && subs_.empty() && pending_control_.empty()));
  }
  if (close) DoClose();
  return close;
}

void Connection::UnsubscribeAll() {
  for (auto& [id, sink] : subs_) {
    sink->Close();
    shared_->backend->Unsubscribe(id);
    shared_->subscribers--;
  }
  subs_.clear();
  history_.clear();
}

// Strand (or after the threads are joined).
void Connection::DoClose() {
  {
    std::lock_guard lock(out_mu_);
    if (closed_) return;
    closed_ = true;
    out_.clear();
  }
  UnsubscribeAll();
  shared_->CloseLane(lane_);
  pending_control_.clear();  // their callbacks hold only weak references
  asio::error_code ignored;
  drop_timer_.cancel();
  line_timer_.cancel();
  idle_timer_.cancel();
  socket_.shutdown(stream_protocol::socket::shutdown_both, ignored);
  socket_.close(ignored);
  shared_->clients--;
  std::lock_guard lock(shared_->conns_mu);
  shared_->conns.erase(id_);
}

bool SubscriberSink::OnEvent(const Event& event) {
  std::lock_guard lock(mu_);
  if (closed_) return false;
  auto conn = conn_.lock();  // released before mu_ (Close() is a barrier)
  if (!conn) {
    closed_ = true;
    return false;
  }
  if (!history_done_) {
    if (pending_.size() >= bound_) {
      closed_ = true;
      pending_.clear();
      conn->Drop(
          id(), std::to_string(bound_) + " live events arrived while the history was still unread");
      return false;
    }
    pending_.push_back(event);
    return true;
  }
  if (!conn->EnqueueEvent(id(), event)) closed_ = true;
  return !closed_;
}

bool SubscriberSink::TryFinishHistory(uint64_t last_history_seq) {
  std::lock_guard lock(mu_);
  if (closed_) return true;
  auto conn = conn_.lock();
  if (!conn) return true;
  if (conn->queued_notifications() + pending_.size() > bound_) return false;
  history_done_ = true;
  for (const Event& e : pending_) {
    if (e.seq <= last_history_seq) continue;
    if (!conn->EnqueueEvent(id(), e, /*bounded=*/false)) {
      closed_ = true;
      break;
    }
  }
  pending_.clear();
  return true;
}

}  // namespace hrc::rpc
