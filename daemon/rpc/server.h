// daemon/rpc/server.h — hrcd's JSON-RPC 2.0 server on a Unix domain socket.
//
// One message per line (docs/protocol.md "Framing"), standalone asio on a small thread pool.
// The server owns framing, limits, timeouts, peer-credential checks, the request_id cache,
// the fair turn of control requests and the per-subscriber queues; every answer comes from
// the Backend (daemon/rpc/backend.h). Backend::Control is called only from the server's
// own control thread, never from a socket thread, so a backend that waits in Control (the
// core does when its queue is full) cannot delay any read.
// Bad input of any kind gets a JSON-RPC error and the server keeps serving.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/rpc/backend.h"
#include "hrc/status.hpp"

namespace hrc::rpc {

// Config section `socket:` of hrcd.yaml maps onto this one to one (docs/protocol.md
// "Limits and configuration").
struct ServerOptions {
  // Path of the socket. Default: /var/lib/hrcd/hrcd.sock (hrcd.yaml's default
  // <data_dir>/hrcd.sock; the core passes the configured one).
  std::string path = "/var/lib/hrcd/hrcd.sock";
  // Mode of the socket file, set before listen(). Default: 0660 (owner and group).
  unsigned mode = 0660;
  // Peer uids allowed to call control methods. Default (empty here): root and the daemon's
  // own effective uid (hrcd.yaml `control_uids: []`). A test may exclude its own uid with
  // allow_default_uids = false.
  std::vector<uid_t> allowed_uids;
  bool allow_default_uids = true;  // add 0 and geteuid() to allowed_uids. Default: true.
  // Longest request line in bytes, without the newline. Default: 1 MiB.
  size_t max_line_bytes = 1 << 20;
  // Deepest nesting of arrays/objects in a request. Default: 64.
  size_t max_depth = 64;
  // Most requests in one JSON-RPC batch array. Default: 64.
  size_t max_batch = 64;
  // Most connected clients; one more is answered kLimitExceeded and closed. Default: 256.
  size_t max_clients = 256;
  // The last `reserved_clients` of the max_clients slots are given only to peers whose uid
  // may call control methods (allowed_uids, read with SO_PEERCRED at accept), so clients of
  // other uids cannot lock the operator out. Must be below max_clients. Default: 8.
  size_t reserved_clients = 8;
  // Most requests of one connection being answered at once (reading pauses beyond).
  // Default: 64.
  size_t max_inflight_per_client = 64;
  // Most control requests of one connection handed to the backend and not yet answered; the
  // connection's further control requests wait their turn, which goes round the connections
  // (docs/protocol.md "Limits and configuration"). Default: 8.
  size_t max_control_inflight_per_client = 8;
  // Most control requests of all connections handed to the backend and not yet answered.
  // Keep it below the core's queue.bound so a flood never fills the core's queue.
  // Default: 1024.
  size_t max_control_inflight = 1024;
  // A request line must end within this many ms of its first byte; else the client gets a
  // kDeadlineExceeded error line and is closed. 0 = no limit. Default: 10000.
  int line_timeout_ms = 10000;
  // A connection with no request, no subscription and nothing in flight for this many ms
  // gets a kDeadlineExceeded error line and is closed. 0 = never. Default: 300000 (5 min).
  int idle_timeout_ms = 300000;
  // Notifications queued for one subscriber and not yet written to its socket; one more
  // and it gets a final events.dropped notification and is disconnected. Default: 1024.
  size_t subscriber_queue = 1024;
  // How long a dropped subscriber may take to read its final notification before the
  // server closes it anyway. Default: 2000 ms.
  int drop_grace_ms = 2000;
  // Largest `limit` of events.range (and history page size of a subscription). Default: 1000.
  uint64_t max_range_limit = 1000;
  // request_ids remembered by the server's answer cache (backend.h, Control). Default: 4096.
  size_t dedup_entries = 4096;
  // Socket threads. Default: 2.
  int threads = 2;
};

// Counters for daemon.status's "server" object and for tests.
struct ServerStats {
  uint64_t clients = 0;              // connected now
  uint64_t subscribers = 0;          // active subscriptions now
  uint64_t accepted_total = 0;       // connections accepted
  uint64_t refused_total = 0;        // connections refused for max_clients / reserved_clients
  uint64_t timed_out_total = 0;      // connections closed for line_timeout_ms / idle_timeout_ms
  uint64_t controls_in_flight = 0;   // control requests at the backend now
  uint64_t controls_queued = 0;      // control requests waiting for their turn now
  uint64_t requests_total = 0;       // requests answered (batch members counted each)
  uint64_t errors_total = 0;         // error responses sent
  uint64_t dropped_subscribers = 0;  // slow subscribers dropped
};

class Server {
 public:
  // Binds `options.path` and starts serving on options.threads threads.
  // A stale socket file (nobody answers on it) is unlinked; an existing file that is not a
  // socket, or a socket another process answers on, is refused with kAlreadyExists naming
  // the path. `*backend` must outlive the Server.
  static Result<std::unique_ptr<Server>> Start(ServerOptions options, Backend* backend);

  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  // Stops (see Stop()).
  ~Server();

  // Stop accepting, close every connection (in-flight control answers are discarded; their
  // events, if appended, are still in the log and a retry with the same request_id gets
  // them from the core), unsubscribe everything, join the threads, unlink the socket file.
  // Idempotent. Thread: any thread except a socket thread.
  void Stop();

  ServerStats stats() const;
  const ServerOptions& options() const;

  class Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hrc::rpc
