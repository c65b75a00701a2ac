// daemon/rpc/client.cc — the blocking socket client (docs/protocol.md "Framing").
#include "daemon/rpc/client.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace hrc::rpc {

using nlohmann::json;

std::string DefaultSocketPath() {
  const char* env = std::getenv("HRCD_SOCKET");
  if (env != nullptr && *env != '\0') return env;
  return "/var/lib/hrcd/hrcd.sock";
}

namespace {
std::string Ms(std::chrono::milliseconds t) { return std::to_string(t.count()) + " ms"; }
Status DeadlineExceeded(std::string m) { return Status(Code::kDeadlineExceeded, std::move(m)); }
}  // namespace

// The fd stays non-blocking; every wait goes through poll() with what is left of the
// deadline, so no call can wait past the timeout.
Result<std::unique_ptr<LineSocket>> LineSocket::Connect(const std::string& path,
                                                        std::chrono::milliseconds timeout) {
  sockaddr_un addr{};
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    return InvalidArgument("socket path \"" + path + "\" must be 1.." +
                           std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
  }
  int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return Unavailable(std::string("socket(): ") + std::strerror(errno));
  std::unique_ptr<LineSocket> s(new LineSocket(fd, path));
  s->timeout_ = timeout;
  const Deadline deadline = s->DeadlineFromNow();
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  for (;;) {
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) break;
    int err = errno;
    if (err == EINTR) continue;
    if (err == EAGAIN) {
      // The daemon's listen backlog is full (it is not accepting): retry until the deadline.
      if (timeout.count() > 0 && std::chrono::steady_clock::now() >= deadline) {
        return DeadlineExceeded("hrcd at " + path + " did not accept the connection within " +
                                Ms(timeout) + " (its listen queue is full)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (err == EINPROGRESS) {
      HRC_RETURN_IF_ERROR(s->Wait(POLLOUT, deadline, "connecting"));
      int so_error = 0;
      socklen_t len = sizeof(so_error);
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &so_error, &len);
      if (so_error == 0) break;
      err = so_error;
    }
    return Unavailable("cannot connect to " + path + ": " + std::strerror(err));
  }
  return s;
}

LineSocket::~LineSocket() { ::close(fd_); }

LineSocket::Deadline LineSocket::DeadlineFromNow() const {
  return timeout_.count() > 0 ? std::chrono::steady_clock::now() + timeout_ : Deadline::max();
}

Status LineSocket::Wait(short events, Deadline deadline, const char* what) {
  for (;;) {
    int ms = -1;
    if (deadline != Deadline::max()) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        return DeadlineExceeded("no answer from hrcd at " + path_ + " within " + Ms(timeout_) +
                                " (" + what +
                                "); it may be overloaded or stopped — check "
                                "`hrcctl status`, or raise --timeout");
      }
      ms = static_cast<int>(std::min<int64_t>(left.count() + 1, 1 << 30));
    }
    pollfd p{fd_, events, 0};
    int n = ::poll(&p, 1, ms);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Unavailable(std::string("poll: ") + std::strerror(errno));
    if (n > 0) return Status::Ok();  // ready, or an error/hang-up the next call reports
  }
}

Status LineSocket::WriteAll(std::string_view data) {
  const Deadline deadline = DeadlineFromNow();
  while (!data.empty()) {
    ssize_t n = ::send(fd_, data.data(), data.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        HRC_RETURN_IF_ERROR(Wait(POLLOUT, deadline, "sending the request"));
        continue;
      }
      return Unavailable("writing to " + path_ + ": " + std::strerror(errno));
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return Status::Ok();
}

Status LineSocket::Fill(Deadline deadline) {
  if (pos_ > 0 && pos_ == buf_.size()) {
    buf_.clear();
    pos_ = 0;
  } else if (pos_ > (1 << 16)) {
    buf_.erase(0, pos_);
    pos_ = 0;
  }
  char chunk[1 << 16];
  for (;;) {
    ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      HRC_RETURN_IF_ERROR(Wait(POLLIN, deadline, "waiting for the answer"));
      continue;
    }
    if (n < 0) return Unavailable("reading from " + path_ + ": " + std::strerror(errno));
    if (n == 0) return Unavailable("connection to " + path_ + " closed by the daemon");
    buf_.append(chunk, static_cast<size_t>(n));
    return Status::Ok();
  }
}

Result<std::string> LineSocket::ReadLine(size_t max_bytes) {
  const Deadline deadline = DeadlineFromNow();
  size_t scanned = pos_;
  for (;;) {
    size_t nl = buf_.find('\n', scanned);
    if (nl != std::string::npos) {
      std::string line = buf_.substr(pos_, nl - pos_);
      pos_ = nl + 1;
      return line;
    }
    if (buf_.size() - pos_ > max_bytes) {
      return ResourceExhausted("a line from " + path_ + " exceeds " + std::to_string(max_bytes) +
                               " bytes");
    }
    scanned = buf_.size();
    size_t old_pos = pos_;
    HRC_RETURN_IF_ERROR(Fill(deadline));
    scanned -= old_pos - pos_;  // Fill may compact the buffer
  }
}

Result<std::string> LineSocket::ReadExact(size_t n) {
  const Deadline deadline = DeadlineFromNow();
  while (buf_.size() - pos_ < n) HRC_RETURN_IF_ERROR(Fill(deadline));
  std::string out = buf_.substr(pos_, n);
  pos_ += n;
  return out;
}

Result<std::unique_ptr<Client>> Client::Connect(const std::string& path,
                                                std::chrono::milliseconds timeout) {
  auto s = LineSocket::Connect(path, timeout);
  if (!s.ok()) return s.status();
  return std::unique_ptr<Client>(new Client(std::move(*s)));
}

Result<std::string> Client::CallRaw(std::string_view line) {
  std::string out(line);
  out += '\n';
  HRC_RETURN_IF_ERROR(socket_->WriteAll(out));
  for (;;) {
    auto reply = socket_->ReadLine();
    if (!reply.ok()) return reply.status();
    // A notification has "method" and no "id"; everything else is an answer.
    if (reply->find("\"method\"") != std::string::npos) {
      json j = json::parse(*reply, nullptr, false);
      if (!j.is_discarded() && j.is_object() && j.contains("method") && !j.contains("id")) {
        notifications_.push_back(std::move(j));
        continue;
      }
    }
    return std::move(*reply);
  }
}

Result<json> Client::Call(std::string_view method, const json& params, RpcError* rpc_error) {
  uint64_t id = next_id_++;
  json req = {{"jsonrpc", "2.0"}, {"id", id}, {"method", std::string(method)}};
  if (!params.is_null() && !params.empty()) req["params"] = params;
  auto raw = CallRaw(DumpJson(req));
  if (!raw.ok()) return raw.status();
  json reply = json::parse(*raw, nullptr, false);
  if (reply.is_discarded() || !reply.is_object()) {
    return Internal(std::string(method) +
                    ": the daemon answered something that is not a "
                    "JSON object: " +
                    raw->substr(0, 200));
  }
  if (auto e = reply.find("error"); e != reply.end()) {
    RpcError err;
    err.code = e->value("code", static_cast<int>(kInternalError));
    err.message = e->value("message", std::string("(no message)"));
    if (rpc_error) *rpc_error = err;
    Code code = Code::kFailedPrecondition;
    switch (err.code) {
      case kInvalidParams:
      case kInvalidRequest:
      case kParseError:
      case kMethodNotFound:
        code = Code::kInvalidArgument;
        break;
      case kNotFound:
        code = Code::kNotFound;
        break;
      case kUnavailable:
      case kShuttingDown:
        code = Code::kUnavailable;
        break;
      case kLimitExceeded:
        code = Code::kResourceExhausted;
        break;
      case kDeadlineExceeded:
        code = Code::kDeadlineExceeded;
        break;
      case kDataLoss:
        code = Code::kDataLoss;
        break;
      case kInternalError:
        code = Code::kInternal;
        break;
      default:
        break;
    }
    return Status(code,
                  std::string(method) + ": error " + std::to_string(err.code) + ": " + err.message);
  }
  if (reply.value("id", json()) != json(id)) {
    return Internal(std::string(method) + ": answer for id " + DumpJson(reply.value("id", json())) +
                    ", expected " + std::to_string(id));
  }
  return reply.value("result", json());
}

Result<json> Client::NextNotification(std::optional<std::chrono::milliseconds> wait) {
  if (!notifications_.empty()) {
    json j = std::move(notifications_.front());
    notifications_.pop_front();
    return j;
  }
  const std::chrono::milliseconds saved = socket_->timeout();
  if (wait) socket_->SetTimeout(*wait);
  struct Restore {
    LineSocket* s;
    std::chrono::milliseconds t;
    ~Restore() { s->SetTimeout(t); }
  } restore{socket_.get(), saved};
  for (;;) {
    auto line = socket_->ReadLine();
    if (!line.ok()) return line.status();
    json j = json::parse(*line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      return Internal("the daemon sent a line that is not a JSON object: " + line->substr(0, 200));
    }
    if (j.contains("method") && !j.contains("id")) return j;
    // An unsolicited answer (e.g. the too-many-clients error): report it.
    if (j.contains("error")) {
      return Status(Code::kUnavailable, "daemon: " + j["error"].value("message", std::string()));
    }
  }
}

}  // namespace hrc::rpc
