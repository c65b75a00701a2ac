// daemon/rpc/client.h — a small blocking client of hrcd's socket API (docs/protocol.md).
//
// Used by hrcctl (daemon/ctl/ctl_socket.cc), the tests and bench/api_bench. Plain POSIX
// sockets, no asio, no threads: one request in flight at a time per Client.
// Waiting is bounded when a timeout is set (SetTimeout, or the timeout given to Connect):
// connect, each WriteAll and each ReadLine/Call then fail with kDeadlineExceeded, naming
// the socket and the timeout, instead of waiting for ever (docs/protocol.md "hrcctl").
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/rpc/request.h"
#include "hrc/status.hpp"

namespace hrc::rpc {

// The socket path a client uses when none is given: $HRCD_SOCKET, else the default of
// ServerOptions::path (/var/lib/hrcd/hrcd.sock: socket.path defaults to <data_dir>/hrcd.sock).
// hrcctl also looks in hrcd.yaml (daemon/ctl/ctl_socket.cc).
std::string DefaultSocketPath();

// A connected Unix stream socket that sends bytes and receives '\n'-terminated lines.
class LineSocket {
 public:
  // kUnavailable (with the path and errno text) when nobody answers on `path`;
  // kDeadlineExceeded when the daemon does not accept within `timeout` (0 = no limit), which
  // also becomes the socket's timeout (SetTimeout).
  static Result<std::unique_ptr<LineSocket>> Connect(
      const std::string& path, std::chrono::milliseconds timeout = std::chrono::milliseconds(0));

  LineSocket(const LineSocket&) = delete;
  LineSocket& operator=(const LineSocket&) = delete;
  ~LineSocket();

  // The longest one WriteAll, ReadLine or ReadExact call may wait; 0 = no limit (the
  // default). Past it the call fails with kDeadlineExceeded.
  void SetTimeout(std::chrono::milliseconds timeout) { timeout_ = timeout; }
  std::chrono::milliseconds timeout() const { return timeout_; }

  Status WriteAll(std::string_view data);
  // The next line without its '\n'. kUnavailable on EOF ("connection closed"),
  // kResourceExhausted past max_bytes, kDeadlineExceeded past the timeout.
  Result<std::string> ReadLine(size_t max_bytes = size_t{256} << 20);
  // Exactly n bytes (for RESP bulk strings in the benchmark).
  Result<std::string> ReadExact(size_t n);
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

 private:
  using Deadline = std::chrono::steady_clock::time_point;
  LineSocket(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  Deadline DeadlineFromNow() const;
  // Waits until fd_ is ready for `events` or the deadline passes (kDeadlineExceeded).
  Status Wait(short events, Deadline deadline, const char* what);
  Status Fill(Deadline deadline);
  int fd_;
  std::string path_;
  std::chrono::milliseconds timeout_{0};
  std::string buf_;
  size_t pos_ = 0;
};

class Client {
 public:
  // `timeout`: see LineSocket::Connect; it bounds every later Call too (0 = no limit).
  static Result<std::unique_ptr<Client>> Connect(
      const std::string& path, std::chrono::milliseconds timeout = std::chrono::milliseconds(0));

  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  ~Client() = default;

  // Sends one request and waits for its answer; notifications that arrive meanwhile are
  // kept for NextNotification(). A JSON-RPC error comes back as a non-ok Status whose
  // message is "<method>: error <code>: <message>"; `*rpc_error` (if given) gets the object.
  Result<nlohmann::json> Call(std::string_view method,
                              const nlohmann::json& params = nlohmann::json::object(),
                              RpcError* rpc_error = nullptr);
  // Sends `line` (a '\n' is added) and returns the next non-notification line, raw.
  Result<std::string> CallRaw(std::string_view line);
  // The next notification (queued or read from the socket): {"method":..,"params":..}.
  // Waits at most the socket's timeout (kDeadlineExceeded), or `wait` when it is given.
  Result<nlohmann::json> NextNotification(
      std::optional<std::chrono::milliseconds> wait = std::nullopt);

  LineSocket& socket() { return *socket_; }

 private:
  explicit Client(std::unique_ptr<LineSocket> s) : socket_(std::move(s)) {}
  std::unique_ptr<LineSocket> socket_;
  std::deque<nlohmann::json> notifications_;
  uint64_t next_id_ = 1;
};

}  // namespace hrc::rpc
