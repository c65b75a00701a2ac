// daemon/rpc/backend.h — what the socket server needs from the daemon core.
//
// The JSON-RPC server (daemon/rpc/server.h) owns the socket, framing, parsing, limits,
// permission checks and per-subscriber queues; everything it answers comes from a Backend,
// which the core (daemon/core/) implements over its published, durable state. Tests and the
// benchmark implement a fake one. Wire format: docs/protocol.md (each method below names its
// section there).
//
// Threads: every Backend method is called from the server's socket threads, concurrently,
// and must be thread-safe. None may block on the core loop for long: reads serve the
// immutable published state (docs/architecture.md, "The core loop and durability": reads
// see only durable data); Control() returns at once and answers through its callback later.
// Errors: a non-ok Status becomes a JSON-RPC error via ErrorCodeFor() (protocol.h), with the
// Status message as the error message — so name the seq, field or reason and how to fix it.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/rpc/protocol.h"
#include "hrc/status.hpp"

namespace hrc::rpc {

// A JSON value already encoded as compact UTF-8 JSON text (e.g. json::dump()). Immutable and
// shared, so the core can encode a published state once and every reader splices the same
// bytes into its reply. Never null when returned inside an ok Result.
using JsonText = std::shared_ptr<const std::string>;

inline JsonText MakeJsonText(const nlohmann::json& j) {
  return std::make_shared<const std::string>(j.dump());
}

// One durable log record as clients see it (docs/events.md fixes the payload encoding).
struct Event {
  uint64_t seq = 0;  // the record's log seq; `json` also contains it as "seq"
  JsonText json;     // the whole event object, e.g. {"seq":12,"class":"input",...}
};

// Credentials of the connected peer, from SO_PEERCRED at accept time.
struct PeerCred {
  uid_t uid = 0;
  gid_t gid = 0;
  pid_t pid = 0;
};

// A control method that reached the backend: the server has already checked the peer uid,
// the param types and the request_id's in-memory dedup (see Backend::Control).
struct ControlRequest {
  Method method = Method::kHumanSignal;  // one of the MethodInfo::control methods
  // Validated params without "request_id":
  //   human.signal: {"name": non-empty string, "args": object (default {})}
  //   cell.pause / cell.resume / cell.abort / run.new: {"reason": string} or {}
  nlohmann::json params = nlohmann::json::object();
  std::optional<std::string> request_id;  // client's idempotency key (1..128 bytes)
  PeerCred peer;
};

// The answer to a control request, sent only once its input event is durable.
struct ControlReply {
  enum class Outcome { kAccepted, kIgnored };
  uint64_t seq = 0;  // seq of the input event that records the request
  Outcome outcome = Outcome::kAccepted;
  std::string reason;  // why ignored (the current state does not take it); may be empty
};

// Called exactly once per Control() call, from any thread (possibly inline, before Control
// returns). A non-ok Status means nothing was appended (queue full → kUnavailable, store
// read-only → kUnavailable, malformed signal name for this model → kInvalidArgument).
using ControlDone = std::function<void(Result<ControlReply>)>;

// Where the backend delivers live events of one subscription. Implemented by the server.
class EventSink {
 public:
  EventSink() = default;
  EventSink(const EventSink&) = delete;
  EventSink& operator=(const EventSink&) = delete;
  virtual ~EventSink() = default;

  // Thread: any backend thread, but calls for one subscription never overlap and come in
  // strictly increasing seq order. Never blocks and never calls back into the Backend: the
  // server queues the event (bounded) and returns. Returns false once the subscriber is gone
  // (disconnected, unsubscribed or dropped for being slow); the backend may stop calling it
  // at once. The server itself calls Backend::Unsubscribe soon after, from a socket thread.
  virtual bool OnEvent(const Event& event) = 0;
};

using SubscriptionId = uint64_t;

struct Subscription {
  SubscriptionId id = 0;
  // The durable seq at the instant of registration: the backend will deliver to the sink
  // every event with seq > after_seq, and none with seq <= after_seq.
  uint64_t after_seq = 0;
};

class Backend {
 public:
  Backend() = default;
  Backend(const Backend&) = delete;
  Backend& operator=(const Backend&) = delete;
  virtual ~Backend() = default;

  // daemon.status (docs/protocol.md "daemon.status"). An object with at least:
  //   "run": {"id": string, "started_seq": uint, ...}   the current run (null before the first)
  //   "durable_seq": uint, "queue_depth": uint,
  //   "fsync_latency_us": {"p50": number, "p99": number, "max": number},
  //   "plugins": [{"id": string, "health": "ok"|"unhealthy"|..., ...}],
  //   "degraded": null | string   e.g. "read-only: disk full"
  // The server adds "protocol_version" and a "server" object (clients, subscribers, limits)
  // itself; do not set them.
  virtual Result<nlohmann::json> Status() = 0;

  // state.get: the current published (durable) state as the result object, e.g.
  // {"seq": uint, "hash": hex string, "state": {...}}.
  virtual Result<JsonText> StateGet() = 0;

  // state.at {seq}: the same shape, as of just after event `seq` (replayed from the nearest
  // snapshot). kNotFound when seq > durable_seq, naming both.
  virtual Result<JsonText> StateAt(uint64_t seq) = 0;

  // events.range: the durable events with from <= seq <= to, ascending, at most `limit`
  // (the server guarantees 1 <= limit <= ServerOptions::max_range_limit and from <= to;
  // `to` may exceed the durable end, then the range stops there). Used by the server also
  // for the history part of a subscription.
  virtual Result<std::vector<Event>> EventsRange(uint64_t from, uint64_t to, uint64_t limit) = 0;

  enum class ModelFormat { kJson, kDot };
  // model.get: {"format":"json","model":{...}} or {"format":"dot","text":"digraph ..."},
  // plus whatever identifies it ("hash", "name").
  virtual Result<JsonText> ModelGet(ModelFormat format) = 0;

  // plugins.list: {"plugins":[{"id","version","kind","file","actions":[...],"health"},...]}.
  virtual Result<JsonText> PluginsList() = 0;

  // Live part of events.subscribe. Register `sink` and return the durable seq S at that
  // instant, atomically with respect to publishing (take S under the lock that publishes
  // the durable watermark to subscribers). Then call sink->OnEvent for every durable event
  // with seq > S, in order, without gap or duplicate, until Unsubscribe or OnEvent returns
  // false. The server reads the history part [from, S] itself with EventsRange, at the
  // subscriber's pace, and sends the buffered live events after it; so together the client
  // sees every event from `from` on exactly once.
  // The backend keeps `sink` alive (shared) while it may still call it.
  virtual Result<Subscription> Subscribe(std::shared_ptr<EventSink> sink) = 0;

  // Stop delivering to `id`. Idempotent; unknown ids are ignored. After it returns no new
  // OnEvent call for `id` starts (one in progress on another thread may still finish).
  virtual void Unsubscribe(SubscriptionId id) = 0;

  // A control method (human.signal, cell.pause, cell.resume, cell.abort, run.new).
  // Propose the input event to the core's queue and return at once; call `done` once the
  // event is durable with its seq and outcome, or with an error if nothing was appended.
  //
  // Dedup of request_id, who does what:
  //  - The server keeps a bounded in-memory table (ServerOptions::dedup_entries) of
  //    request_ids it has answered or is answering; a retry on any connection gets the first
  //    answer (or joins the in-flight one) and never reaches the backend. That is only a
  //    cache: it is lost on restart and evicts old entries.
  //  - The core is the authority: it records request_id in the input event and, when a
  //    request_id it has already logged arrives again (after a restart or an eviction), it
  //    appends nothing and answers the first event's {seq, outcome, reason}.
  virtual void Control(ControlRequest request, ControlDone done) = 0;
};

}  // namespace hrc::rpc
