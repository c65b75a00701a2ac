// daemon/rpc/server.cc — JSON-RPC 2.0 over a Unix domain socket (docs/protocol.md).
//
// Structure: one asio io_context run by ServerOptions::threads threads. Each connection has
// a strand; every socket operation and every piece of per-connection state that is not
// behind Connection::out_mu_ is touched only on that strand. Backend threads reach a
// connection through two doors only, both of which lock out_mu_ and post to the strand:
// Enqueue() (control answers arriving from any thread) and the subscription sinks' OnEvent.
// Nothing a backend thread does can block on a socket: a full queue drops the subscriber.
//
// Lifetime: state that a late backend callback may touch (io_context, options, stats, the
// request_id cache) lives in a shared `Shared` object that connections co-own, so a control
// answer that arrives after Server::Stop() finds a closed connection and does nothing.
//
// Control requests (docs/protocol.md "Limits and configuration"): a socket thread never
// calls Backend::Control. It puts the request in its connection's lane; one control thread
// takes one request from each lane in turn (round robin over the connections that have
// one waiting), at most max_control_inflight_per_client per connection and
// max_control_inflight in all at the backend. So reads are answered on the socket threads
// whatever the controls do, and one connection's flood cannot take the others' turns.
//
// Timeouts: a line must end within line_timeout_ms of its first byte; a connection with
// nothing going on for idle_timeout_ms is closed; both get an error line saying why first.
#include "daemon/rpc/server.h"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <asio.hpp>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "daemon/rpc/request.h"

namespace hrc::rpc {
namespace {

using asio::local::stream_protocol;
using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

constexpr size_t kReadChunk = 64 * 1024;

std::string Errno(int e) { return std::strerror(e); }

// ---- request_id answer cache (backend.h, Backend::Control) -------------------------------

struct CachedAnswer {
  bool is_error = false;
  std::string result_json;  // when !is_error
  RpcError error;           // when is_error
};

using AnswerFn = std::function<void(const CachedAnswer&)>;

class DedupCache {
 public:
  explicit DedupCache(size_t capacity) : capacity_(capacity) {}
  DedupCache(const DedupCache&) = delete;
  DedupCache& operator=(const DedupCache&) = delete;

  // Returns true if `key` is new: the caller must run the request and call Finish(). Else
  // `answer` is called (now, or when the first request finishes) with the first answer.
  bool Begin(const std::string& key, const std::string& fingerprint, AnswerFn answer) {
    std::unique_lock lock(mu_);
    auto it = map_.find(key);
    if (it == map_.end()) {
      Entry e;
      e.fingerprint = fingerprint;
      e.lru = lru_.end();  // in flight: not in the LRU list until answered
      map_.emplace(key, std::move(e));
      return true;
    }
    Entry& e = it->second;
    if (e.fingerprint != fingerprint) {
      lock.unlock();
      answer(CachedAnswer{true, "",
                          RpcError{kInvalidParams, "request_id \"" + key +
                                                       "\" was already used for a different "
                                                       "request (" +
                                                       e.fingerprint.substr(0, 200) +
                                                       "); use a fresh request_id"}});
      return false;
    }
    if (e.done) lru_.splice(lru_.begin(), lru_, e.lru);
    if (e.done) {
      CachedAnswer a = e.answer;
      lock.unlock();
      answer(a);
    } else {
      e.waiters.push_back(std::move(answer));
    }
    return false;
  }

  // Records the answer of the first request for `key` and answers its waiters. An error
  // means nothing was appended, so it is not cached: a later retry runs again.
  void Finish(const std::string& key, const CachedAnswer& answer) {
    std::vector<AnswerFn> waiters;
    {
      std::lock_guard lock(mu_);
      auto it = map_.find(key);
      if (it == map_.end()) return;
      if (it->second.done) return;  // answered already (cannot happen: one Finish per Begin)
      waiters = std::move(it->second.waiters);
      if (answer.is_error) {
        map_.erase(it);
      } else {
        it->second.done = true;
        it->second.answer = answer;
        lru_.push_front(key);
        it->second.lru = lru_.begin();
        Evict();
      }
    }
    for (auto& w : waiters) w(answer);
  }

 private:
  struct Entry {
    std::string fingerprint;
    bool done = false;
    CachedAnswer answer;
    std::vector<AnswerFn> waiters;
    std::list<std::string>::iterator lru;  // valid once done
  };
  // REQUIRES: mu_ held. Keeps at most capacity_ answered entries, dropping the coldest.
  // In-flight entries are not in lru_ (their number is bounded by the clients' in-flight
  // limits), so this is O(1) per call however many are in flight.
  void Evict() {
    while (lru_.size() > capacity_) {
      map_.erase(lru_.back());
      lru_.pop_back();
    }
  }
  const size_t capacity_;
  std::mutex mu_;
  std::list<std::string> lru_;                  // GUARDED_BY(mu_) answered, most recent first
  std::unordered_map<std::string, Entry> map_;  // GUARDED_BY(mu_)
};

// ---- control lanes (the fair turn of control requests) ----------------------------------

struct PendingControl {
  ControlRequest request;
  std::string key;   // request_id, "" when none (then not in the DedupCache)
  AnswerFn deliver;  // any thread; answers the connection (if it is still there)
};

// One connection's control requests, guarded by Shared::ctl_mu.
struct ControlLane {
  std::deque<PendingControl> waiting;
  size_t inflight = 0;   // at the backend
  bool in_ring = false;  // queued in Shared::ring
  bool closed = false;   // the connection is gone: nothing more is dispatched
};

}  // namespace

// ---- shared state ---------------------------------------------------------------------------

class Connection;
using Strand = asio::strand<asio::io_context::executor_type>;

// What connections and late backend callbacks share. The io_context is NOT here: it belongs
// to Server::Impl, so destroying the Server destroys every queued handler (and with them
// the connections) without a reference cycle.
struct Shared {
  Shared(ServerOptions o, Backend* b)
      : options(std::move(o)), backend(b), dedup(options.dedup_entries) {}
  std::weak_ptr<Shared> self;  // set once after make_shared, for the control callbacks
  ServerOptions options;
  Backend* backend;  // outlives the Server (server.h)
  ParseLimits limits;
  DedupCache dedup;
  std::atomic<uint64_t> clients{0}, subscribers{0}, accepted_total{0}, refused_total{0},
      requests_total{0}, errors_total{0}, dropped_subscribers{0}, timed_out_total{0};

  // The control turn (see the top of this file).
  std::mutex ctl_mu;
  std::condition_variable ctl_cv;
  std::deque<std::shared_ptr<ControlLane>> ring;  // GUARDED_BY(ctl_mu) lanes with a turn due
  size_t ctl_inflight = 0;                        // GUARDED_BY(ctl_mu)
  size_t ctl_waiting = 0;                         // GUARDED_BY(ctl_mu)
  bool ctl_stop = false;                          // GUARDED_BY(ctl_mu)

  // REQUIRES: ctl_mu held.
  void MaybeRingLocked(const std::shared_ptr<ControlLane>& lane) {
    if (!lane->closed && !lane->in_ring && !lane->waiting.empty() &&
        lane->inflight < options.max_control_inflight_per_client) {
      lane->in_ring = true;
      ring.push_back(lane);
      ctl_cv.notify_one();
    }
  }

  // Any thread. Queues `p` on its connection's lane; when the connection or the server is
  // going away it is answered at once with an error instead (nothing was appended).
  void SubmitControl(const std::shared_ptr<ControlLane>& lane, PendingControl p) {
    {
      std::lock_guard lock(ctl_mu);
      if (!ctl_stop && !lane->closed) {
        lane->waiting.push_back(std::move(p));
        ++ctl_waiting;
        MaybeRingLocked(lane);
        return;
      }
    }
    CachedAnswer a{true, "",
                   RpcError{kShuttingDown,
                            "the server is closing this connection; "
                            "nothing was appended, retry"}};
    if (!p.key.empty()) dedup.Finish(p.key, a);
    p.deliver(a);
  }

  // The connection closed: its waiting requests are never sent. A request_id among them is
  // released with an error (nothing was appended), so a retry elsewhere runs again.
  void CloseLane(const std::shared_ptr<ControlLane>& lane) {
    std::deque<PendingControl> dropped;
    {
      std::lock_guard lock(ctl_mu);
      lane->closed = true;
      dropped.swap(lane->waiting);
      ctl_waiting -= dropped.size();
    }
    for (PendingControl& p : dropped) {
      if (!p.key.empty()) {
        dedup.Finish(p.key, CachedAnswer{true, "",
                                         RpcError{kUnavailable,
                                                  "the connection that sent this request_id "
                                                  "closed before it reached the core; nothing "
                                                  "was appended, retry"}});
      }
    }
  }

  // The control thread: round robin over the lanes with a request waiting.
  void ControlLoop() {
    for (;;) {
      std::shared_ptr<ControlLane> lane;
      PendingControl p;
      {
        std::unique_lock lock(ctl_mu);
        ctl_cv.wait(lock, [&] {
          return ctl_stop || (!ring.empty() && ctl_inflight < options.max_control_inflight);
        });
        if (ctl_stop) return;
        lane = std::move(ring.front());
        ring.pop_front();
        lane->in_ring = false;
        if (lane->closed || lane->waiting.empty()) continue;
        p = std::move(lane->waiting.front());
        lane->waiting.pop_front();
        --ctl_waiting;
        ++lane->inflight;
        ++ctl_inflight;
        MaybeRingLocked(lane);  // its next one goes to the back of the turn
      }
      SendControl(std::move(lane), std::move(p));
    }
  }

  void SendControl(std::shared_ptr<ControlLane> lane, PendingControl p) {
    std::weak_ptr<Shared> weak_self = self;
    auto finished = std::make_shared<std::atomic<bool>>(false);
    auto done = [weak_self, lane, key = p.key, deliver = p.deliver,
                 finished](Result<ControlReply> result) {
      if (finished->exchange(true)) return;  // Backend contract: once; be safe anyway
      CachedAnswer a = result.ok() ? CachedAnswer{false, DumpJson(ControlReplyJson(*result)), {}}
                                   : CachedAnswer{true, "",
                                                  RpcError{ErrorCodeFor(result.status().code()),
                                                           result.status().message()}};
      auto shared = weak_self.lock();
      if (shared) {
        if (!key.empty()) shared->dedup.Finish(key, a);  // and its retries
        std::lock_guard lock(shared->ctl_mu);
        --lane->inflight;
        --shared->ctl_inflight;
        shared->MaybeRingLocked(lane);
        shared->ctl_cv.notify_one();
      }
      deliver(a);
    };
    try {
      backend->Control(std::move(p.request), done);
    } catch (const std::exception& e) {
      done(Status(Code::kInternal, std::string("backend threw: ") + e.what()));
    }
  }

  // Backend threads take this to turn a weak Connection into a strong one; Stop() sets
  // `dead` under it, after which no backend thread can hold a connection.
  std::mutex life_mu;
  bool dead = false;  // GUARDED_BY(life_mu)

  std::mutex conns_mu;
  std::map<uint64_t, std::shared_ptr<Connection>> conns;  // GUARDED_BY(conns_mu)
  uint64_t next_conn_id = 1;                              // GUARDED_BY(conns_mu)

  bool UidAllowed(uid_t uid) const {
    return std::find(options.allowed_uids.begin(), options.allowed_uids.end(), uid) !=
           options.allowed_uids.end();
  }
};

// ---- one subscription -------------------------------------------------------------------

class SubscriberSink : public EventSink {
 public:
  SubscriberSink(std::weak_ptr<Connection> conn, size_t bound)
      : conn_(std::move(conn)), bound_(bound) {}
  bool OnEvent(const Event& event) override;

  // Strand of the connection. Ends the history phase if the buffered live events fit the
  // socket queue (else returns false: try again after a write). Buffered events with seq >
  // `last_history_seq` go to the socket queue, later ones straight there.
  bool TryFinishHistory(uint64_t last_history_seq);
  // Strand. After it returns, no OnEvent holds the connection (a barrier on mu_).
  void Close() {
    std::lock_guard lock(mu_);
    closed_ = true;
    pending_.clear();
  }
  void set_id(SubscriptionId id) { id_.store(id); }
  SubscriptionId id() const { return id_.load(); }

 private:
  const std::weak_ptr<Connection> conn_;
  const size_t bound_;
  std::atomic<SubscriptionId> id_{0};
  std::mutex mu_;              // serialises OnEvent with TryFinishHistory and Close
  bool closed_ = false;        // GUARDED_BY(mu_)
  bool history_done_ = false;  // GUARDED_BY(mu_)
  std::deque<Event> pending_;  // GUARDED_BY(mu_) live events held during the history phase
};

// ---- one client connection ----------------------------------------------------------------

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<Shared> shared, Strand strand, stream_protocol::socket socket,
             uint64_t id, PeerCred peer)
      : shared_(std::move(shared)),
        strand_(std::move(strand)),
        socket_(std::move(socket)),
        drop_timer_(strand_),
        line_timer_(strand_),
        idle_timer_(strand_),
        id_(id),
        peer_(peer),
        lane_(std::make_shared<ControlLane>()) {}
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void Start() {
    asio::post(strand_, [self = shared_from_this()] {
      self->last_activity_ = SteadyClock::now();
      if (self->shared_->options.idle_timeout_ms > 0) {
        self->ArmIdle(std::chrono::milliseconds(self->shared_->options.idle_timeout_ms));
      }
      self->ReadMore();
    });
  }

  // Thread: any. Closes the connection on its strand.
  void Close() {
    asio::post(strand_, [self = shared_from_this()] { self->DoClose(); });
  }

  // Thread: any backend thread, via a sink (REQUIRES the sink's mu_). A live notification,
  // subject to the queue bound; false once closed or dropped.
  bool EnqueueEvent(SubscriptionId sub, const Event& event, bool bounded = true) {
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
  void Drop(SubscriptionId sub, const std::string& why) {
    std::lock_guard lock(out_mu_);
    DropLocked(sub, why);
  }

  size_t queued_notifications() {
    std::lock_guard lock(out_mu_);
    return queued_notifications_;
  }

  // Thread: any. Delivers the answer of control request `token` on the strand.
  void DeliverControl(uint64_t token, CachedAnswer a) {
    asio::post(strand_, [self = shared_from_this(), token, a = std::move(a)] {
      auto it = self->pending_control_.find(token);
      if (it == self->pending_control_.end()) return;
      auto fn = std::move(it->second);
      self->pending_control_.erase(it);
      self->Guarded([&] { fn(a); });
      self->StartWrite();
    });
  }

 private:
  struct Out {
    std::string data;
    bool notification;
  };
  struct HistoryCursor {
    std::shared_ptr<SubscriberSink> sink;
    uint64_t next;   // next seq to read
    uint64_t until;  // Subscription::after_seq
    bool exhausted = false;
  };
  // Collects the answers of one line (a single request or a batch).
  struct Reply {
    bool batch = false;
    size_t remaining = 0;
    std::vector<std::optional<std::string>> parts;
  };
  using Answer = std::function<void(const CachedAnswer&)>;

  static std::string EventLine(SubscriptionId sub, const Event& event) {
    std::string params = "{\"subscription\":" + std::to_string(sub) + ",\"event\":";
    params += event.json ? *event.json : std::string("null");
    params += '}';
    return EncodeNotification(kEventNotification, params);
  }

  // Runs `fn`, turning an exception thrown by a backend into an internal error instead of
  // letting it kill a socket thread.
  template <typename Fn>
  void Guarded(Fn&& fn) {
    try {
      fn();
    } catch (const std::exception& e) {
      shared_->errors_total++;
      Enqueue(EncodeError(json(nullptr),
                          RpcError{kInternalError, std::string("internal error: ") + e.what()}),
              false);
    }
  }

  // ---- outgoing queue ----

  bool Enqueue(std::string line, bool notification) {
    std::lock_guard lock(out_mu_);
    return EnqueueLocked(std::move(line), notification);
  }

  // REQUIRES: out_mu_ held. On the strand the caller flushes with StartWrite(); from other
  // threads a kick is posted.
  bool EnqueueLocked(std::string line, bool notification) {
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
  void DropLocked(SubscriptionId sub, const std::string& why) {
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
  void CloseWithError(const RpcError& e) {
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
  void NoteBytes(const char* p, size_t n) {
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

  void StartLine() {
    partial_ = true;
    const int ms = shared_->options.line_timeout_ms;
    if (ms <= 0) return;
    const uint64_t gen = ++line_gen_;
    line_timer_.expires_after(std::chrono::milliseconds(ms));
    line_timer_.async_wait([self = shared_from_this(), gen, ms](const asio::error_code& ec) {
      if (ec || gen != self->line_gen_ || !self->partial_) return;
      self->CloseWithError(RpcError{kDeadlineExceeded,
                                    "no complete request line within " + std::to_string(ms) +
                                        " ms of its first byte (socket.line_timeout_ms); end each "
                                        "request with \"\\n\"; closing the connection"});
    });
  }

  void ArmIdle(std::chrono::milliseconds after) {
    idle_timer_.expires_after(after);
    idle_timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
      if (!ec) self->CheckIdle();
    });
  }

  // Strand. Idle: no request being answered, no subscription, nothing unwritten, and no
  // byte received or answer written for idle_timeout_ms.
  void CheckIdle() {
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
  void AfterDrop() {
    drop_timer_.expires_after(std::chrono::milliseconds(shared_->options.drop_grace_ms));
    drop_timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
      if (!ec) self->DoClose();
    });
    UnsubscribeAll();
    StartWrite();
    MaybeClose();
  }

  // ---- reading (strand) ----

  void ReadMore() {
    if (closed_flag() || read_pending_ || read_eof_ || paused()) return;
    read_pending_ = true;
    // A separate buffer: inbuf_ stays consistent for ProcessInput() while the read is pending.
    socket_.async_read_some(
        asio::buffer(rbuf_.data(), rbuf_.size()),
        [self = shared_from_this()](const asio::error_code& ec, size_t n) {
          self->read_pending_ = false;
          self->inbuf_.insert(self->inbuf_.end(), self->rbuf_.data(), self->rbuf_.data() + n);
          self->NoteBytes(self->rbuf_.data(), n);
          if (ec == asio::error::eof) {
            self->read_eof_ = true;  // answer what was sent, then close (MaybeClose)
          } else if (ec) {
            self->DoClose();
            return;
          }
          self->ProcessInput();
          self->StartWrite();
          self->ReadMore();
          self->MaybeClose();
        });
  }

  bool paused() {
    if (inflight_ >= shared_->options.max_inflight_per_client) return true;
    std::lock_guard lock(out_mu_);
    return dropping_ || out_bytes_ > 2 * shared_->options.max_line_bytes + kReadChunk;
  }

  bool closed_flag() {
    std::lock_guard lock(out_mu_);
    return closed_;
  }

  // Handles every complete line in inbuf_ (from consumed_) while not paused.
  void ProcessInput() {
    if (processing_) return;
    processing_ = true;
    const size_t max_line = shared_->options.max_line_bytes;
    while (!closed_flag() && !paused()) {
      const char* begin = inbuf_.data() + consumed_;
      size_t avail = inbuf_.size() - consumed_;
      const char* nl = avail ? static_cast<const char*>(std::memchr(begin, '\n', avail)) : nullptr;
      if (discarding_) {
        if (nl == nullptr) {
          consumed_ = inbuf_.size();
          break;
        }
        consumed_ += (nl - begin) + 1;
        discarding_ = false;
        continue;
      }
      if (nl == nullptr) {
        if (avail > max_line || (read_eof_ && avail > 0)) {
          if (avail > max_line) {
            // Too long and still no newline: answer now, skip the rest of this line.
            discarding_ = true;
            SendError(json(nullptr),
                      RpcError{kLimitExceeded, "request line longer than the limit of " +
                                                   std::to_string(max_line) +
                                                   " bytes (socket.max_line_bytes); skipped"});
            consumed_ = inbuf_.size();
          } else {
            // The peer closed its side after a last line without '\n': take it.
            std::string last(begin, avail);
            consumed_ = inbuf_.size();
            HandleLine(last);
          }
        }
        break;
      }
      std::string_view line(begin, nl - begin);
      consumed_ += line.size() + 1;
      if (line.empty() || line == "\r") continue;
      HandleLine(line);
    }
    if (consumed_ == inbuf_.size()) {
      inbuf_.clear();
      consumed_ = 0;
    } else if (consumed_ > kReadChunk) {
      inbuf_.erase(inbuf_.begin(), inbuf_.begin() + consumed_);
      consumed_ = 0;
    }
    processing_ = false;
  }

  void SendError(const json& id, const RpcError& e) {
    shared_->errors_total++;
    Enqueue(EncodeError(id, e), false);
  }

  void HandleLine(std::string_view line) {
    ParsedMessage msg = ParseMessage(line, shared_->limits);
    auto reply = std::make_shared<Reply>();
    reply->batch = msg.batch;
    reply->remaining = msg.items.size();
    reply->parts.resize(msg.items.size());
    ++inflight_;
    for (size_t i = 0; i < msg.items.size(); ++i) {
      Item& item = msg.items[i];
      // Strand only; called exactly once per item.
      Answer answer = [this, reply, i, id = item.id,
                       note = item.notification](const CachedAnswer& a) {
        if (!note) {
          if (a.is_error) {
            shared_->errors_total++;
            reply->parts[i] = EncodeError(id, a.error);
          } else {
            reply->parts[i] = EncodeResult(id, a.result_json);
          }
        }
        shared_->requests_total++;
        if (--reply->remaining == 0) FinishReply(*reply);
      };
      if (!item.request) {
        answer(CachedAnswer{true, "", item.error});
        continue;
      }
      try {
        Dispatch(*item.request, answer);
      } catch (const std::exception& e) {
        // A backend threw from a synchronous method; Control answers cannot throw here.
        answer(CachedAnswer{true, "",
                            RpcError{kInternalError, std::string("internal error: ") + e.what()}});
      }
    }
  }

  // Strand. The last answer of a line is in: queue the reply, maybe resume reading.
  void FinishReply(const Reply& reply) {
    --inflight_;
    std::string out;
    size_t n = 0;
    for (const auto& p : reply.parts) {
      if (!p) continue;
      if (n++ > 0) out += ',';
      out += *p;
    }
    if (n > 0) Enqueue(reply.batch ? "[" + out + "]" : std::move(out), false);
    if (!processing_) {
      ProcessInput();
      ReadMore();
      MaybeClose();
    }
  }

  static CachedAnswer FromStatus(const Status& s) {
    return CachedAnswer{true, "", RpcError{ErrorCodeFor(s.code()), s.message()}};
  }
  static CachedAnswer FromText(const Result<JsonText>& r) {
    if (!r.ok()) return FromStatus(r.status());
    if (*r == nullptr) {
      return CachedAnswer{true, "", RpcError{kInternalError, "backend returned no result"}};
    }
    return CachedAnswer{false, **r, {}};
  }

  // Strand. Calls `answer` exactly once, on the strand (now, or later for control methods).
  void Dispatch(const Request& r, const Answer& answer) {
    Backend& b = *shared_->backend;
    switch (r.info->method) {
      case Method::kDaemonStatus: {
        Result<json> s = b.Status();
        if (!s.ok()) return answer(FromStatus(s.status()));
        json j = std::move(*s);
        if (!j.is_object()) j = json{{"backend", std::move(j)}};
        j["protocol_version"] = kProtocolVersion;
        const ServerOptions& o = shared_->options;
        size_t ctl_inflight = 0, ctl_waiting = 0;
        {
          std::lock_guard lock(shared_->ctl_mu);
          ctl_inflight = shared_->ctl_inflight;
          ctl_waiting = shared_->ctl_waiting;
        }
        j["server"] = {{"clients", shared_->clients.load()},
                       {"subscribers", shared_->subscribers.load()},
                       {"requests_total", shared_->requests_total.load()},
                       {"errors_total", shared_->errors_total.load()},
                       {"dropped_subscribers", shared_->dropped_subscribers.load()},
                       {"refused_total", shared_->refused_total.load()},
                       {"timed_out_total", shared_->timed_out_total.load()},
                       {"controls_in_flight", ctl_inflight},
                       {"controls_queued", ctl_waiting},
                       {"limits",
                        {{"max_line_bytes", o.max_line_bytes},
                         {"max_depth", o.max_depth},
                         {"max_batch", o.max_batch},
                         {"max_clients", o.max_clients},
                         {"reserved_clients", o.reserved_clients},
                         {"max_inflight_per_client", o.max_inflight_per_client},
                         {"max_control_inflight_per_client", o.max_control_inflight_per_client},
                         {"max_control_inflight", o.max_control_inflight},
                         {"line_timeout_ms", o.line_timeout_ms},
                         {"idle_timeout_ms", o.idle_timeout_ms},
                         {"subscriber_queue", o.subscriber_queue},
                         {"max_range_limit", o.max_range_limit}}}};
        return answer(CachedAnswer{false, DumpJson(j), {}});
      }
      case Method::kStateGet:
        return answer(FromText(b.StateGet()));
      case Method::kStateAt:
        return answer(FromText(b.StateAt(r.seq)));
      case Method::kModelGet:
        return answer(FromText(b.ModelGet(r.format)));
      case Method::kPluginsList:
        return answer(FromText(b.PluginsList()));
      case Method::kEventsRange: {
        Result<std::vector<Event>> ev = b.EventsRange(r.from, r.to, r.limit);
        if (!ev.ok()) return answer(FromStatus(ev.status()));
        std::string out = "{\"events\":[";
        for (size_t i = 0; i < ev->size(); ++i) {
          if (i) out += ',';
          out += (*ev)[i].json ? *(*ev)[i].json : std::string("null");
        }
        out += "],\"next\":";
        if (!ev->empty() && ev->size() >= r.limit && ev->back().seq < r.to) {
          out += std::to_string(ev->back().seq + 1);
        } else {
          out += "null";
        }
        out += '}';
        return answer(CachedAnswer{false, std::move(out), {}});
      }
      case Method::kEventsSubscribe:
        return Subscribe(r, answer);
      case Method::kEventsUnsubscribe: {
        auto it = subs_.find(r.subscription);
        if (it == subs_.end()) {
          return answer(
              CachedAnswer{true, "",
                           RpcError{kNotFound, "no subscription " + std::to_string(r.subscription) +
                                                   " on this connection"}});
        }
        std::shared_ptr<SubscriberSink> sink = it->second;
        sink->Close();
        b.Unsubscribe(it->first);
        subs_.erase(it);
        std::erase_if(history_, [&](const HistoryCursor& h) { return h.sink == sink; });
        shared_->subscribers--;
        return answer(CachedAnswer{false, "{\"unsubscribed\":true}", {}});
      }
      case Method::kHumanSignal:
      case Method::kCellPause:
      case Method::kCellResume:
      case Method::kCellAbort:
      case Method::kRunNew:
        return Control(r, answer);
    }
    answer(CachedAnswer{true, "", RpcError{kInternalError, "unhandled method"}});
  }

  // Returns a function any thread may call once with the answer for `token`.
  std::function<void(const CachedAnswer&)> ControlCallback(uint64_t token) {
    std::weak_ptr<Connection> weak = weak_from_this();
    std::weak_ptr<Shared> weak_shared = shared_;
    return [weak, weak_shared, token](const CachedAnswer& a) {
      auto shared = weak_shared.lock();
      if (!shared) return;
      std::lock_guard lock(shared->life_mu);
      if (shared->dead) return;
      if (auto conn = weak.lock()) conn->DeliverControl(token, a);
    };
  }

  void Control(const Request& r, const Answer& answer) {
    if (!shared_->UidAllowed(peer_.uid)) {
      std::string allowed;
      for (uid_t u : shared_->options.allowed_uids) {
        allowed += (allowed.empty() ? "" : ", ") + std::to_string(u);
      }
      return answer(CachedAnswer{
          true, "",
          RpcError{kPermissionDenied, std::string(r.info->name) +
                                          " is a control method; peer uid " +
                                          std::to_string(peer_.uid) +
                                          " is not in socket.allowed_uids [" + allowed + "]"}});
    }
    uint64_t token = next_token_++;
    pending_control_[token] = answer;
    auto deliver = ControlCallback(token);
    ControlRequest req;
    req.method = r.info->method;
    req.params = r.control_params;
    req.request_id = r.request_id;
    req.peer = peer_;
    std::string key;
    if (r.request_id) {
      key = *r.request_id;
      // The method is part of the fingerprint: a request_id reused for another method or
      // other params is refused (docs/protocol.md "Idempotency").
      std::string fingerprint = std::string(r.info->name) + " " + DumpJson(r.control_params);
      if (!shared_->dedup.Begin(key, fingerprint, deliver)) return;  // answered or joined
    }
    // The control thread sends it to the backend in this connection's turn.
    shared_->SubmitControl(lane_, PendingControl{std::move(req), std::move(key), deliver});
  }

  void Subscribe(const Request& r, const Answer& answer) {
    auto sink =
        std::make_shared<SubscriberSink>(weak_from_this(), shared_->options.subscriber_queue);
    Result<Subscription> sub = shared_->backend->Subscribe(sink);
    if (!sub.ok()) return answer(FromStatus(sub.status()));
    sink->set_id(sub->id);
    subs_[sub->id] = sink;
    shared_->subscribers++;
    json result = {{"subscription", sub->id}, {"after_seq", sub->after_seq}};
    result["from"] = r.subscribe_from ? *r.subscribe_from : sub->after_seq + 1;
    answer(CachedAnswer{false, DumpJson(result), {}});
    if (r.subscribe_from && *r.subscribe_from <= sub->after_seq) {
      history_.push_back(HistoryCursor{sink, *r.subscribe_from, sub->after_seq});
    } else {
      history_.push_back(HistoryCursor{sink, 0, sub->after_seq, true});
    }
    PumpHistory();
  }

  // Strand. Sends history pages while the socket queue has room, so a long history goes at
  // the subscriber's pace and never trips the drop bound; then hands over to live events.
  void PumpHistory() {
    const size_t bound = shared_->options.subscriber_queue;
    const uint64_t page =
        std::max<uint64_t>(1, std::min<uint64_t>(shared_->options.max_range_limit, bound / 2));
    while (!history_.empty()) {
      {
        std::lock_guard lock(out_mu_);
        if (closed_ || dropping_) return;
      }
      HistoryCursor& h = history_.front();
      if (h.exhausted) {
        if (!h.sink->TryFinishHistory(h.until)) return;  // retried after a write completes
        history_.pop_front();
        continue;
      }
      if (queued_notifications() + page > bound) return;
      Result<std::vector<Event>> ev = Status(Code::kInternal, "backend threw");
      try {
        ev = shared_->backend->EventsRange(h.next, h.until, page);
      } catch (const std::exception& e) {
        ev = Status(Code::kInternal, std::string("backend threw: ") + e.what());
      }
      if (!ev.ok()) {
        Drop(h.sink->id(), "reading history at seq " + std::to_string(h.next) +
                               " failed: " + ev.status().ToString());
        return;
      }
      uint64_t last = h.next;
      for (const Event& e : *ev) {
        Enqueue(EventLine(h.sink->id(), e), true);
        last = e.seq;
      }
      if (ev->empty() || last >= h.until) {
        h.exhausted = true;
      } else {
        h.next = last + 1;
      }
    }
  }

  // ---- writing (strand) ----

  void Kick() {
    {
      std::lock_guard lock(out_mu_);
      kick_posted_ = false;
    }
    StartWrite();
  }

  void StartWrite() {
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
    asio::async_write(
        socket_, bufs,
        [self = shared_from_this()](const asio::error_code& ec, size_t) { self->WriteDone(ec); });
  }

  void WriteDone(const asio::error_code& ec) {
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
  bool MaybeClose() {
    bool close = false;
    {
      std::lock_guard lock(out_mu_);
      bool flushed = !writing_ && out_.empty();
      close =
          flushed &&
          (dropping_ || (read_eof_ && inflight_ == 0 && subs_.empty() && pending_control_.empty()));
    }
    if (close) DoClose();
    return close;
  }

  void UnsubscribeAll() {
    for (auto& [id, sink] : subs_) {
      sink->Close();
      shared_->backend->Unsubscribe(id);
      shared_->subscribers--;
    }
    subs_.clear();
    history_.clear();
  }

 public:
  // Strand (or after the threads are joined).
  void DoClose() {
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

 private:
  const std::shared_ptr<Shared> shared_;
  Strand strand_;
  stream_protocol::socket socket_;
  asio::steady_timer drop_timer_;
  asio::steady_timer line_timer_;  // line_timeout_ms of the line in progress
  asio::steady_timer idle_timer_;  // idle_timeout_ms
  const uint64_t id_;
  const PeerCred peer_;
  const std::shared_ptr<ControlLane> lane_;  // this connection's control requests

  // Strand only.
  std::array<char, kReadChunk> rbuf_;  // the pending read's buffer
  std::vector<char> inbuf_;            // bytes read and not yet consumed (from consumed_)
  size_t consumed_ = 0;
  bool discarding_ = false;  // skipping the rest of an oversized line
  bool read_pending_ = false;
  bool read_eof_ = false;
  bool processing_ = false;  // inside ProcessInput (answers must not re-enter it)
  bool partial_ = false;     // bytes of an unfinished line have arrived
  uint64_t line_gen_ = 0;    // invalidates a line timer whose line has ended
  SteadyClock::time_point last_activity_ = SteadyClock::now();  // last byte in or answer out
  size_t inflight_ = 0;  // lines whose reply is not yet queued
  uint64_t next_token_ = 1;
  std::map<uint64_t, Answer> pending_control_;
  std::map<SubscriptionId, std::shared_ptr<SubscriberSink>> subs_;
  std::deque<HistoryCursor> history_;

  std::mutex out_mu_;
  std::deque<Out> out_;              // GUARDED_BY(out_mu_)
  std::vector<Out> wbatch_;          // GUARDED_BY(out_mu_) being written
  size_t out_bytes_ = 0;             // GUARDED_BY(out_mu_) in out_ and wbatch_
  size_t queued_notifications_ = 0;  // GUARDED_BY(out_mu_) in out_ and wbatch_
  bool writing_ = false;             // GUARDED_BY(out_mu_)
  bool kick_posted_ = false;         // GUARDED_BY(out_mu_)
  bool closed_ = false;              // GUARDED_BY(out_mu_)
  bool dropping_ = false;            // GUARDED_BY(out_mu_)
};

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

// ---- the server -----------------------------------------------------------------------------

class Server::Impl {
 public:
  explicit Impl(std::shared_ptr<Shared> s)
      : shared_(std::move(s)), accept_strand_(asio::make_strand(io_)), acceptor_(io_) {}
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() { Stop(); }

  Status Bind() {
    const std::string& path = shared_->options.path;
    if (path.empty() || path.size() >= sizeof(sockaddr_un{}.sun_path)) {
      return InvalidArgument("socket.path \"" + path + "\" must be 1.." +
                             std::to_string(sizeof(sockaddr_un{}.sun_path) - 1) + " bytes");
    }
    struct stat st {};
    if (lstat(path.c_str(), &st) == 0) {
      if (!S_ISSOCK(st.st_mode)) {
        return Status(Code::kAlreadyExists,
                      path + " exists and is not a socket; remove it or set another socket.path");
      }
      int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
      if (fd < 0) return Internal("socket(): " + Errno(errno));
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::memcpy(addr.sun_path, path.c_str(), path.size());
      int rc = ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
      int err = errno;
      ::close(fd);
      if (rc == 0) {
        return Status(Code::kAlreadyExists, "another process (another hrcd?) answers on " + path +
                                                "; stop it or set another socket.path");
      }
      if (err != ECONNREFUSED) {
        return Unavailable("cannot probe the existing socket " + path + ": " + Errno(err));
      }
      // Nobody listens: a stale file left by a daemon that was killed.
      if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
        return Unavailable("cannot remove the stale socket " + path + ": " + Errno(errno));
      }
    }
    asio::error_code ec;
    stream_protocol::endpoint ep(path);
    acceptor_.open(ep.protocol(), ec);
    if (!ec) acceptor_.bind(ep, ec);
    if (ec) return Unavailable("cannot bind " + path + ": " + ec.message());
    // Not listening yet, so nobody can connect before the mode is right.
    if (::chmod(path.c_str(), shared_->options.mode) != 0) {
      return Unavailable("chmod " + path + ": " + Errno(errno));
    }
    if (lstat(path.c_str(), &st) == 0) {
      inode_ = st.st_ino;
      dev_ = st.st_dev;
    }
    acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) return Unavailable("listen on " + path + ": " + ec.message());
    return Status::Ok();
  }

  void Run() {
    Accept();
    for (int i = 0; i < std::max(1, shared_->options.threads); ++i) {
      threads_.emplace_back([this] { io_.run(); });
    }
    control_thread_ = std::thread([s = shared_] { s->ControlLoop(); });
  }

  void Accept() {
    Strand strand = asio::make_strand(io_);
    // The completion runs on accept_strand_, where Stop() also closes the acceptor.
    acceptor_.async_accept(
        strand, asio::bind_executor(accept_strand_, [this, strand](const asio::error_code& ec,
                                                                   stream_protocol::socket sock) {
          if (!acceptor_.is_open() || ec == asio::error::operation_aborted) return;
          if (stopping_) {
            asio::error_code ignored;
            sock.close(ignored);
            return;
          }
          if (!ec) OnAccept(strand, std::move(sock));
          Accept();
        }));
  }

  void OnAccept(Strand strand, stream_protocol::socket sock) {
    Shared& s = *shared_;
    PeerCred peer;
    ucred cred{};
    socklen_t len = sizeof(cred);
    if (::getsockopt(sock.native_handle(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
      peer.uid = cred.uid;
      peer.gid = cred.gid;
      peer.pid = cred.pid;
    } else {
      peer.uid = static_cast<uid_t>(-1);  // unknown: never allowed to control
    }
    // The last reserved_clients slots are kept for uids that may call control methods, so
    // the operator always gets in (docs/protocol.md "Limits and configuration").
    const size_t clients = s.clients.load();
    const size_t max = s.options.max_clients;
    std::string refusal;
    if (clients >= max) {
      refusal = "too many clients: " + std::to_string(max) + " connected (socket.max_clients)";
    } else if (clients + s.options.reserved_clients >= max && !s.UidAllowed(peer.uid)) {
      refusal = "too many clients: " + std::to_string(clients) + " connected; the last " +
                std::to_string(s.options.reserved_clients) + " of socket.max_clients (" +
                std::to_string(max) +
                ") are reserved for uids allowed to control (socket.reserved_clients), and "
                "peer uid " +
                std::to_string(peer.uid) + " is not one";
    }
    if (!refusal.empty()) {
      s.refused_total++;
      std::string line = EncodeError(json(nullptr), RpcError{kLimitExceeded, refusal}) + "\n";
      asio::error_code ignored;
      asio::write(sock, asio::buffer(line), ignored);  // fits an empty socket buffer
      sock.close(ignored);
      return;
    }
    s.clients++;
    s.accepted_total++;
    std::shared_ptr<Connection> conn;
    {
      std::lock_guard lock(s.conns_mu);
      if (stopping_) {  // Stop() has taken its list of connections
        s.clients--;
        asio::error_code ignored;
        sock.close(ignored);
        return;
      }
      uint64_t id = s.next_conn_id++;
      conn = std::make_shared<Connection>(shared_, strand, std::move(sock), id, peer);
      s.conns[id] = conn;
    }
    conn->Start();
  }

  void Stop() {
    if (stopped_) return;
    stopped_ = true;
    {
      std::lock_guard lock(shared_->conns_mu);
      stopping_ = true;
    }
    {
      // From here no backend thread can reach a connection (Shared::life_mu).
      std::lock_guard lock(shared_->life_mu);
      shared_->dead = true;
    }
    asio::post(accept_strand_, [this] {
      asio::error_code ignored;
      acceptor_.close(ignored);
    });
    std::vector<std::shared_ptr<Connection>> conns;
    {
      std::lock_guard lock(shared_->conns_mu);
      for (auto& [id, c] : shared_->conns) conns.push_back(c);
    }
    for (auto& c : conns) c->Close();
    conns.clear();
    // With the acceptor and every socket closed, run() returns once the handlers are done.
    for (auto& t : threads_) t.join();
    threads_.clear();
    {
      std::lock_guard lock(shared_->ctl_mu);
      shared_->ctl_stop = true;
      shared_->ring.clear();
    }
    shared_->ctl_cv.notify_all();
    if (control_thread_.joinable()) control_thread_.join();
    {
      std::lock_guard lock(shared_->conns_mu);
      for (auto& [id, c] : shared_->conns) conns.push_back(c);
      shared_->conns.clear();
    }
    for (auto& c : conns) c->DoClose();  // accepted during shutdown, never started
    conns.clear();
    asio::error_code ignored;
    acceptor_.close(ignored);
    struct stat st {};
    const std::string& path = shared_->options.path;
    if (inode_ != 0 && lstat(path.c_str(), &st) == 0 && st.st_ino == inode_ && st.st_dev == dev_) {
      ::unlink(path.c_str());
    }
  }

  std::shared_ptr<Shared> shared_;
  asio::io_context io_;   // before acceptor_: destroyed after every socket
  Strand accept_strand_;  // the acceptor's completions and its close
  stream_protocol::acceptor acceptor_;
  std::vector<std::thread> threads_;
  std::thread control_thread_;  // Shared::ControlLoop
  ino_t inode_ = 0;
  dev_t dev_ = 0;
  bool stopped_ = false;
  std::atomic<bool> stopping_{false};
};

Result<std::unique_ptr<Server>> Server::Start(ServerOptions options, Backend* backend) {
  HRC_DEMAND(backend != nullptr);
  if (options.allow_default_uids) {
    for (uid_t u : {static_cast<uid_t>(0), ::geteuid()}) {
      if (std::find(options.allowed_uids.begin(), options.allowed_uids.end(), u) ==
          options.allowed_uids.end()) {
        options.allowed_uids.push_back(u);
      }
    }
  }
  if (options.max_line_bytes == 0 || options.max_batch == 0 || options.max_clients == 0 ||
      options.subscriber_queue == 0 || options.max_range_limit == 0 ||
      options.max_inflight_per_client == 0 || options.max_depth == 0 ||
      options.max_control_inflight_per_client == 0 || options.max_control_inflight == 0) {
    return InvalidArgument("socket: every limit must be at least 1");
  }
  if (options.reserved_clients >= options.max_clients) {
    return InvalidArgument("socket.reserved_clients (" + std::to_string(options.reserved_clients) +
                           ") must be below socket.max_clients (" +
                           std::to_string(options.max_clients) + ")");
  }
  if (options.line_timeout_ms < 0 || options.idle_timeout_ms < 0 || options.drop_grace_ms < 0) {
    return InvalidArgument(
        "socket: line_timeout_ms, idle_timeout_ms and drop_grace_ms must not "
        "be negative (0 turns the two timeouts off)");
  }
  auto shared = std::make_shared<Shared>(std::move(options), backend);
  shared->self = shared;
  shared->limits.max_line_bytes = shared->options.max_line_bytes;
  shared->limits.max_depth = shared->options.max_depth;
  shared->limits.max_batch = shared->options.max_batch;
  shared->limits.max_range_limit = shared->options.max_range_limit;
  auto impl = std::make_unique<Impl>(shared);
  HRC_RETURN_IF_ERROR(impl->Bind());
  impl->Run();
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Server::~Server() { Stop(); }
void Server::Stop() {
  if (impl_) impl_->Stop();
}

ServerStats Server::stats() const {
  const Shared& s = *impl_->shared_;
  ServerStats st;
  st.clients = s.clients.load();
  st.subscribers = s.subscribers.load();
  st.accepted_total = s.accepted_total.load();
  st.refused_total = s.refused_total.load();
  st.requests_total = s.requests_total.load();
  st.errors_total = s.errors_total.load();
  st.dropped_subscribers = s.dropped_subscribers.load();
  st.timed_out_total = s.timed_out_total.load();
  {
    std::lock_guard lock(impl_->shared_->ctl_mu);
    st.controls_in_flight = impl_->shared_->ctl_inflight;
    st.controls_queued = impl_->shared_->ctl_waiting;
  }
  return st;
}

const ServerOptions& Server::options() const { return impl_->shared_->options; }

}  // namespace hrc::rpc
