// daemon/rpc/protocol.h — the JSON-RPC method table and error codes of hrcd's socket API.
//
// The wire format is specified in docs/protocol.md; this header is its table in code, shared
// by the server (daemon/rpc/server.cc), the pure request parser (daemon/rpc/request.cc), the
// client (daemon/rpc/client.cc) and the core's Backend implementation (daemon/rpc/backend.h).
// Pure data, no I/O.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "hrc/status.hpp"

namespace hrc::rpc {

// Reported by daemon.status as "protocol_version"; bumped on any incompatible change.
inline constexpr int kProtocolVersion = 1;

// Every method of docs/protocol.md. kControl methods need an allowed peer uid.
enum class Method {
  kDaemonStatus,       // daemon.status
  kStateGet,           // state.get
  kStateAt,            // state.at {seq}
  kEventsRange,        // events.range {from, to?, limit?}
  kEventsSubscribe,    // events.subscribe {from?}  → then events.event notifications
  kEventsUnsubscribe,  // events.unsubscribe {subscription}
  kModelGet,           // model.get {format?: "json"|"dot"}
  kPluginsList,        // plugins.list
  kHumanSignal,        // human.signal {name, args?, request_id?}        (control)
  kCellPause,          // cell.pause {request_id?, reason?}               (control)
  kCellResume,         // cell.resume {request_id?, reason?}              (control)
  kCellAbort,          // cell.abort {request_id?, reason?}               (control)
  kRunNew,             // run.new {request_id?, reason?}                  (control)
};

struct MethodInfo {
  std::string_view name;
  Method method;
  bool control;  // refused unless the peer uid is allowed (SO_PEERCRED)
};

inline constexpr MethodInfo kMethods[] = {
    {"daemon.status", Method::kDaemonStatus, false},
    {"state.get", Method::kStateGet, false},
    {"state.at", Method::kStateAt, false},
    {"events.range", Method::kEventsRange, false},
    {"events.subscribe", Method::kEventsSubscribe, false},
    {"events.unsubscribe", Method::kEventsUnsubscribe, false},
    {"model.get", Method::kModelGet, false},
    {"plugins.list", Method::kPluginsList, false},
    {"human.signal", Method::kHumanSignal, true},
    {"cell.pause", Method::kCellPause, true},
    {"cell.resume", Method::kCellResume, true},
    {"cell.abort", Method::kCellAbort, true},
    {"run.new", Method::kRunNew, true},
};

// Methods under this prefix are reserved for the allocation issue (decisions, reasons, Gantt
// data); until then they answer kMethodNotFound with a message saying so.
inline constexpr std::string_view kReservedPrefix = "allocation.";

// Notifications the server sends (no id).
inline constexpr std::string_view kEventNotification = "events.event";
inline constexpr std::string_view kDroppedNotification = "events.dropped";

constexpr const MethodInfo* FindMethod(std::string_view name) {
  for (const MethodInfo& m : kMethods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

constexpr std::string_view MethodName(Method m) {
  for (const MethodInfo& info : kMethods) {
    if (info.method == m) return info.name;
  }
  return "?";
}

// JSON-RPC 2.0 error codes. -32700..-32600 are the standard's; -32000..-32099 are the
// "server error" range, ours documented in docs/protocol.md "Errors".
enum ErrorCode : int {
  kParseError = -32700,          // not JSON, bad UTF-8, number out of range, nesting too deep
  kInvalidRequest = -32600,      // JSON but not a JSON-RPC 2.0 request; batch too large/empty
  kMethodNotFound = -32601,      // unknown or reserved (allocation.*) method
  kInvalidParams = -32602,       // missing/extra/wrong-typed param, bad value
  kInternalError = -32603,       // a bug in hrcd (Code::kInternal)
  kPermissionDenied = -32001,    // control method from a peer uid not allowed by config
  kNotFound = -32002,            // Code::kNotFound: seq past the durable end, unknown id
  kUnavailable = -32003,         // Code::kUnavailable: queue full, store read-only; retry
  kFailedPrecondition = -32004,  // Code::kFailedPrecondition: the cell must be fixed first
  kLimitExceeded = -32005,       // a server limit: line length, clients, in-flight requests
  kDeadlineExceeded = -32006,    // Code::kDeadlineExceeded
  kDataLoss = -32007,            // Code::kDataLoss: the daemon is stopping
  kShuttingDown = -32008,        // the server is stopping; reconnect later
};

// The JSON-RPC error code a Backend Status maps to (docs/protocol.md "Errors").
constexpr int ErrorCodeFor(Code c) {
  switch (c) {
    case Code::kOk:
      return kInternalError;  // never sent: ok is a result
    case Code::kInvalidArgument:
      return kInvalidParams;
    case Code::kNotFound:
      return kNotFound;
    case Code::kAlreadyExists:
      return kFailedPrecondition;
    case Code::kFailedPrecondition:
      return kFailedPrecondition;
    case Code::kUnavailable:
      return kUnavailable;
    case Code::kResourceExhausted:
      return kLimitExceeded;
    case Code::kDeadlineExceeded:
      return kDeadlineExceeded;
    case Code::kDataLoss:
      return kDataLoss;
    case Code::kInternal:
      return kInternalError;
    case Code::kCancelled:
      return kShuttingDown;
  }
  return kInternalError;
}

}  // namespace hrc::rpc
