// daemon/rpc/client.cc — the blocking socket client (docs/protocol.md "Framing").
#include "daemon/rpc/client.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace hrc::rpc {

using nlohmann::json;

std::string DefaultSocketPath() {
  const char* env = std::getenv("HRCD_SOCKET");
  if (env != nullptr && *env != '\0') return env;
  return "/var/lib/hrcd/hrcd.sock";
}

Result<std::unique_ptr<LineSocket>> LineSocket::Connect(const std::string& path) {
  sockaddr_un addr{};
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    return InvalidArgument("socket path \"" + path + "\" must be 1.." +
                           std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
  }
  int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Unavailable(std::string("socket(): ") + std::strerror(errno));
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    int err = errno;
    ::close(fd);
    return Unavailable("cannot connect to " + path + ": " + std::strerror(err));
  }
  return std::unique_ptr<LineSocket>(new LineSocket(fd, path));
}

LineSocket::~LineSocket() { ::close(fd_); }

Status LineSocket::WriteAll(std::string_view data) {
  while (!data.empty()) {
    ssize_t n = ::send(fd_, data.data(), data.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Unavailable("writing to " + path_ + ": " + std::strerror(errno));
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return Status::Ok();
}

Status LineSocket::Fill() {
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
    if (n < 0) return Unavailable("reading from " + path_ + ": " + std::strerror(errno));
    if (n == 0) return Unavailable("connection to " + path_ + " closed by the daemon");
    buf_.append(chunk, static_cast<size_t>(n));
    return Status::Ok();
  }
}

Result<std::string> LineSocket::ReadLine(size_t max_bytes) {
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
    HRC_RETURN_IF_ERROR(Fill());
    scanned -= old_pos - pos_;  // Fill may compact the buffer
  }
}

Result<std::string> LineSocket::ReadExact(size_t n) {
  while (buf_.size() - pos_ < n) HRC_RETURN_IF_ERROR(Fill());
  std::string out = buf_.substr(pos_, n);
  pos_ += n;
  return out;
}

Result<std::unique_ptr<Client>> Client::Connect(const std::string& path) {
  auto s = LineSocket::Connect(path);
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

Result<json> Client::NextNotification() {
  if (!notifications_.empty()) {
    json j = std::move(notifications_.front());
    notifications_.pop_front();
    return j;
  }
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
