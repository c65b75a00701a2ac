// daemon/rpc/server_internal.h — private to daemon/rpc: what the socket server's files share
// (server.cc: Server, binding, accepting, stopping; server_control.cc: the request_id
// answer cache and the control turn; server_connection.cc: a connection's outgoing queue,
// writes, timers and close, and the subscription sinks; server_requests.cc: reading lines
// and dispatching requests). The structure, threads and lifetimes: the top of server.cc.
#pragma once

#include <sys/types.h>

#include <array>
#include <asio.hpp>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "daemon/rpc/request.h"
#include "daemon/rpc/server.h"

namespace hrc::rpc {

using asio::local::stream_protocol;
using nlohmann::json;
using SteadyClock = std::chrono::steady_clock;

constexpr size_t kReadChunk = 64 * 1024;

inline std::string Errno(int e) { return std::strerror(e); }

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

  bool Begin(const std::string& key, const std::string& fingerprint, AnswerFn answer);

  void Finish(const std::string& key, const CachedAnswer& answer);

 private:
  struct Entry {
    std::string fingerprint;
    bool done = false;
    CachedAnswer answer;
    std::vector<AnswerFn> waiters;
    std::list<std::string>::iterator lru;  // valid once done
  };
  void Evict();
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

  void MaybeRingLocked(const std::shared_ptr<ControlLane>& lane);

  void SubmitControl(const std::shared_ptr<ControlLane>& lane, PendingControl p);

  void CloseLane(const std::shared_ptr<ControlLane>& lane);

  void ControlLoop();

  void SendControl(std::shared_ptr<ControlLane> lane, PendingControl p);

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

  void Start();

  void Close();

  bool EnqueueEvent(SubscriptionId sub, const Event& event, bool bounded = true);

  void Drop(SubscriptionId sub, const std::string& why);

  size_t queued_notifications();

  void DeliverControl(uint64_t token, CachedAnswer a);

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

  static std::string EventLine(SubscriptionId sub, const Event& event);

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

  bool Enqueue(std::string line, bool notification);

  bool EnqueueLocked(std::string line, bool notification);

  void DropLocked(SubscriptionId sub, const std::string& why);

  void CloseWithError(const RpcError& e);

  void NoteBytes(const char* p, size_t n);

  void StartLine();

  void ArmIdle(std::chrono::milliseconds after);

  void CheckIdle();

  void AfterDrop();

  // ---- reading (strand) ----

  void ReadMore();

  bool paused();

  bool closed_flag();

  void ProcessInput();

  void SendError(const json& id, const RpcError& e);

  void HandleLine(std::string_view line);

  void FinishReply(const Reply& reply);

  static CachedAnswer FromStatus(const Status& s);
  static CachedAnswer FromText(const Result<JsonText>& r);

  void Dispatch(const Request& r, const Answer& answer);

  std::function<void(const CachedAnswer&)> ControlCallback(uint64_t token);

  void Control(const Request& r, const Answer& answer);

  void Subscribe(const Request& r, const Answer& answer);

  void PumpHistory();

  // ---- writing (strand) ----

  void Kick();

  void StartWrite();

  void WriteDone(const asio::error_code& ec);

  bool MaybeClose();

  void UnsubscribeAll();

 public:
  void DoClose();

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

}  // namespace hrc::rpc
