// daemon/rpc/request.h — the pure JSON-RPC request parser and validator, and the encoders of
// responses and notifications.
//
// Kept apart from the socket I/O (server.cc) so it can be fuzzed (request_fuzz.cc) and tested
// byte for byte. Framing, error codes and every method's params: docs/protocol.md. No I/O,
// no clock, no globals; thread-safe because stateless.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/rpc/backend.h"
#include "daemon/rpc/protocol.h"

namespace hrc::rpc {

struct RpcError {
  int code = kInternalError;
  std::string message;  // says what was wrong and, where it can, how to fix it
};

struct ParseLimits {
  size_t max_line_bytes = 1 << 20;  // the caller checks this while framing; re-checked here
  size_t max_depth = 64;
  size_t max_batch = 64;
  uint64_t max_range_limit = 1000;
};

// A request whose envelope and params are valid.
struct Request {
  const MethodInfo* info = nullptr;  // never null
  // state.at: seq. events.range: from, to (inclusive; UINT64_MAX = to the durable end),
  // limit. events.subscribe: from (nullopt = live only). events.unsubscribe: subscription.
  uint64_t seq = 0;
  uint64_t from = 0;
  uint64_t to = UINT64_MAX;
  uint64_t limit = 0;
  std::optional<uint64_t> subscribe_from;
  SubscriptionId subscription = 0;
  Backend::ModelFormat format = Backend::ModelFormat::kJson;
  // Control methods: params as ControlRequest::params documents them, and the request_id.
  nlohmann::json control_params = nlohmann::json::object();
  std::optional<std::string> request_id;
};

// One element of a message (the message itself, or one member of a batch).
struct Item {
  nlohmann::json id;               // the request's id, or null when absent or unreadable
  bool notification = false;       // a valid envelope without "id": never answered
  std::optional<Request> request;  // set when valid; otherwise `error` is to be answered
  RpcError error;
};

struct ParsedMessage {
  bool batch = false;       // the line was a JSON array: answer with an array
  std::vector<Item> items;  // one for a single request; at least one for a batch
};

// Parses one line (without its '\n'). Never throws, for any bytes.
ParsedMessage ParseMessage(std::string_view line, const ParseLimits& limits);

// Validates one already-parsed JSON value as a single request (used by ParseMessage).
Item ParseItem(const nlohmann::json& value, const ParseLimits& limits);

// Encoders; the result has no trailing newline. `result_json` must be valid JSON text.
// Invalid UTF-8 in ids or messages is replaced (U+FFFD), so the output is always valid.
std::string EncodeResult(const nlohmann::json& id, std::string_view result_json);
std::string EncodeError(const nlohmann::json& id, const RpcError& error);
std::string EncodeNotification(std::string_view method, std::string_view params_json);
// Compact dump that never throws (invalid UTF-8 replaced).
std::string DumpJson(const nlohmann::json& j);

// The result object of a control method, docs/protocol.md "Control methods".
nlohmann::json ControlReplyJson(const ControlReply& reply);

}  // namespace hrc::rpc
