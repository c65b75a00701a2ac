// hrc/status.hpp — errors as values at every boundary of hrcd.
//
// A fallible call returns Status or Result<T>. The code says what a caller can
// do about it; the message names the file, line, field or sequence number.
// Header-only, C++17, std only: the daemon, the store, the SDK and plugins may
// all include it. Never crosses the C ABI (plugins turn it into hrc_result).
#pragma once

#include <cstdlib>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace hrc {

enum class Code {
  kOk = 0,
  kInvalidArgument,     // bad input: fix the request, file or config
  kNotFound,            // no such thing (seq past end, unknown id)
  kAlreadyExists,       // e.g. data directory locked by another process
  kFailedPrecondition,  // state does not allow it: fix the cell first
  kUnavailable,         // transient: retry later (queue full, store read-only)
  kResourceExhausted,   // a limit was hit (disk full, queue bound)
  kDeadlineExceeded,    // an action or wait ran out of time
  kDataLoss,            // corruption or an I/O error after bytes were written: stop
  kInternal,            // a bug in hrcd
  kCancelled,
};

constexpr std::string_view CodeName(Code c) {
  switch (c) {
    case Code::kOk: return "ok";
    case Code::kInvalidArgument: return "invalid_argument";
    case Code::kNotFound: return "not_found";
    case Code::kAlreadyExists: return "already_exists";
    case Code::kFailedPrecondition: return "failed_precondition";
    case Code::kUnavailable: return "unavailable";
    case Code::kResourceExhausted: return "resource_exhausted";
    case Code::kDeadlineExceeded: return "deadline_exceeded";
    case Code::kDataLoss: return "data_loss";
    case Code::kInternal: return "internal";
    case Code::kCancelled: return "cancelled";
  }
  return "unknown";
}

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}
  Status(const Status&) = default;
  Status& operator=(const Status&) = default;
  Status(Status&&) noexcept = default;
  Status& operator=(Status&&) noexcept = default;

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "data_loss: wal/00000000000000000001.seg offset 4096: expected ..."
  std::string ToString() const {
    if (ok()) return "ok";
    return std::string(CodeName(code_)) + ": " + message_;
  }
  // Adds context in front of the message: "opening store: <message>".
  Status Prefixed(std::string_view context) const {
    if (ok()) return *this;
    return Status(code_, std::string(context) + ": " + message_);
  }

 private:
  Code code_ = Code::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) { return {Code::kInvalidArgument, std::move(m)}; }
inline Status NotFound(std::string m) { return {Code::kNotFound, std::move(m)}; }
inline Status FailedPrecondition(std::string m) { return {Code::kFailedPrecondition, std::move(m)}; }
inline Status Unavailable(std::string m) { return {Code::kUnavailable, std::move(m)}; }
inline Status ResourceExhausted(std::string m) { return {Code::kResourceExhausted, std::move(m)}; }
inline Status DataLoss(std::string m) { return {Code::kDataLoss, std::move(m)}; }
inline Status Internal(std::string m) { return {Code::kInternal, std::move(m)}; }

// Result<T>: a T or a non-ok Status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) {  // NOLINT
    if (std::get<Status>(v_).ok()) {
      std::fprintf(stderr, "hrc::Result constructed from an ok Status\n");
      std::abort();
    }
  }
  Result(const Result&) = default;
  Result& operator=(const Result&) = default;
  Result(Result&&) noexcept = default;
  Result& operator=(Result&&) noexcept = default;

  bool ok() const { return std::holds_alternative<T>(v_); }
  Status status() const { return ok() ? Status() : std::get<Status>(v_); }
  // REQUIRES: ok(). Aborts otherwise (a developer mistake, not bad input).
  T& value() & { Check(); return std::get<T>(v_); }
  const T& value() const& { Check(); return std::get<T>(v_); }
  T&& value() && { Check(); return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  void Check() const {
    if (!ok()) {
      std::fprintf(stderr, "hrc::Result::value() on error: %s\n",
                   std::get<Status>(v_).ToString().c_str());
      std::abort();
    }
  }
  std::variant<T, Status> v_;
};

}  // namespace hrc

// HRC_RETURN_IF_ERROR(expr): propagate a non-ok Status.
#define HRC_RETURN_IF_ERROR(expr)                 \
  do {                                            \
    ::hrc::Status hrc_status_ = (expr);           \
    if (!hrc_status_.ok()) return hrc_status_;    \
  } while (0)

// HRC_DEMAND(cond): an invariant of hrcd itself; always armed, aborts with the
// location. Never use it for input a user or plugin controls.
#define HRC_DEMAND(cond)                                                        \
  do {                                                                          \
    if (!(cond)) {                                                              \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, \
                   #cond);                                                      \
      std::abort();                                                             \
    }                                                                           \
  } while (0)
