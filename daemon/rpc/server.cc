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
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <mutex>
#include <thread>

#include "daemon/rpc/server_internal.h"

namespace hrc::rpc {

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
