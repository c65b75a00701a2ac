// daemon/rpc/server_requests.cc — a connection's reading side: lines and batches, the
// request parser's errors, dispatch of each method to the Backend, control requests into
// the connection's lane, subscriptions and their history (docs/protocol.md).
#include <algorithm>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "daemon/rpc/server_internal.h"

namespace hrc::rpc {

void Connection::ReadMore() {
  if (closed_flag() || read_pending_ || read_eof_ || paused()) return;
  read_pending_ = true;
  // A separate buffer: inbuf_ stays consistent for ProcessInput() while the read is pending.
  socket_.async_read_some(
      asio::buffer(rbuf_.data(), rbuf_.size()),
      [self = shared_from_this()](const asio::error_code& ec, size_t n) {
        self->read_pending_ = false;
        self->inbuf_.insert(self->inbuf_.end(), self->rbuf_.data(), self->rbuf_.data() + n);
        self->NoteBytes(self->rbuf_.data(), n);
        if (ec == asio::error::eof) {
          self->read_eof_ = true;  // answer what was sent, then close (MaybeClose)
        } else if (ec) {
          self->DoClose();
          return;
        }
        self->ProcessInput();
        self->StartWrite();
        self->ReadMore();
        self->MaybeClose();
      });
}

bool Connection::paused() {
  if (inflight_ >= shared_->options.max_inflight_per_client) return true;
  std::lock_guard lock(out_mu_);
  return dropping_ || out_bytes_ > 2 * shared_->options.max_line_bytes + kReadChunk;
}

bool Connection::closed_flag() {
  std::lock_guard lock(out_mu_);
  return closed_;
}

// Handles every complete line in inbuf_ (from consumed_) while not paused.
void Connection::ProcessInput() {
  if (processing_) return;
  processing_ = true;
  const size_t max_line = shared_->options.max_line_bytes;
  while (!closed_flag() && !paused()) {
    const char* begin = inbuf_.data() + consumed_;
    size_t avail = inbuf_.size() - consumed_;
    const char* nl = avail ? static_cast<const char*>(std::memchr(begin, '\n', avail)) : nullptr;
    if (discarding_) {
      if (nl == nullptr) {
        consumed_ = inbuf_.size();
        break;
      }
      consumed_ += (nl - begin) + 1;
      discarding_ = false;
      continue;
    }
    if (nl == nullptr) {
      if (avail > max_line || (read_eof_ && avail > 0)) {
        if (avail > max_line) {
          // Too long and still no newline: answer now, skip the rest of this line.
          discarding_ = true;
          SendError(json(nullptr),
                    RpcError{kLimitExceeded, "request line longer than the limit of " +
                                                 std::to_string(max_line) +
                                                 " bytes (socket.max_line_bytes); skipped"});
          consumed_ = inbuf_.size();
        } else {
          // The peer closed its side after a last line without '\n': take it.
          std::string last(begin, avail);
          consumed_ = inbuf_.size();
          HandleLine(last);
        }
      }
      break;
    }
    std::string_view line(begin, nl - begin);
    consumed_ += line.size() + 1;
    if (line.empty() || line == "\r") continue;
    HandleLine(line);
  }
  if (consumed_ == inbuf_.size()) {
    inbuf_.clear();
    consumed_ = 0;
  } else if (consumed_ > kReadChunk) {
    inbuf_.erase(inbuf_.begin(), inbuf_.begin() + consumed_);
    consumed_ = 0;
  }
  processing_ = false;
}

void Connection::SendError(const json& id, const RpcError& e) {
  shared_->errors_total++;
  Enqueue(EncodeError(id, e), false);
}

void Connection::HandleLine(std::string_view line) {
  ParsedMessage msg = ParseMessage(line, shared_->limits);
  auto reply = std::make_shared<Reply>();
  reply->batch = msg.batch;
  reply->remaining = msg.items.size();
  reply->parts.resize(msg.items.size());
  ++inflight_;
  for (size_t i = 0; i < msg.items.size(); ++i) {
    Item& item = msg.items[i];
    // Strand only; called exactly once per item.
    Answer answer = [this, reply, i, id = item.id,
                     note = item.notification](const CachedAnswer& a) {
      if (!note) {
        if (a.is_error) {
          shared_->errors_total++;
          reply->parts[i] = EncodeError(id, a.error);
        } else {
          reply->parts[i] = EncodeResult(id, a.result_json);
        }
      }
      shared_->requests_total++;
      if (--reply->remaining == 0) FinishReply(*reply);
    };
    if (!item.request) {
      answer(CachedAnswer{true, "", item.error});
      continue;
    }
    try {
      Dispatch(*item.request, answer);
    } catch (const std::exception& e) {
      // A backend threw from a synchronous method; Control answers cannot throw here.
      answer(CachedAnswer{true, "",
                          RpcError{kInternalError, std::string("internal error: ") + e.what()}});
    }
  }
}

// Strand. The last answer of a line is in: queue the reply, maybe resume reading.
void Connection::FinishReply(const Reply& reply) {
  --inflight_;
  std::string out;
  size_t n = 0;
  for (const auto& p : reply.parts) {
    if (!p) continue;
    if (n++ > 0) out += ',';
    out += *p;
  }
  if (n > 0) Enqueue(reply.batch ? "[" + out + "]" : std::move(out), false);
  if (!processing_) {
    ProcessInput();
    ReadMore();
    MaybeClose();
  }
}

CachedAnswer Connection::FromStatus(const Status& s) {
  return CachedAnswer{true, "", RpcError{ErrorCodeFor(s.code()), s.message()}};
}

CachedAnswer Connection::FromText(const Result<JsonText>& r) {
  if (!r.ok()) return FromStatus(r.status());
  if (*r == nullptr) {
    return CachedAnswer{true, "", RpcError{kInternalError, "backend returned no result"}};
  }
  return CachedAnswer{false, **r, {}};
}

// Strand. Calls `answer` exactly once, on the strand (now, or later for control methods).
void Connection::Dispatch(const Request& r, const Answer& answer) {
  Backend& b = *shared_->backend;
  switch (r.info->method) {
    case Method::kDaemonStatus: {
      Result<json> s = b.Status();
      if (!s.ok()) return answer(FromStatus(s.status()));
      json j = std::move(*s);
      if (!j.is_object()) j = json{{"backend", std::move(j)}};
      j["protocol_version"] = kProtocolVersion;
      const ServerOptions& o = shared_->options;
      size_t ctl_inflight = 0, ctl_waiting = 0;
      {
        std::lock_guard lock(shared_->ctl_mu);
        ctl_inflight = shared_->ctl_inflight;
        ctl_waiting = shared_->ctl_waiting;
      }
      j["server"] = {{"clients", shared_->clients.load()},
                     {"subscribers", shared_->subscribers.load()},
                     {"requests_total", shared_->requests_total.load()},
                     {"errors_total", shared_->errors_total.load()},
                     {"dropped_subscribers", shared_->dropped_subscribers.load()},
                     {"refused_total", shared_->refused_total.load()},
                     {"timed_out_total", shared_->timed_out_total.load()},
                     {"controls_in_flight", ctl_inflight},
                     {"controls_queued", ctl_waiting},
                     {"limits",
                      {{"max_line_bytes", o.max_line_bytes},
                       {"max_depth", o.max_depth},
                       {"max_batch", o.max_batch},
                       {"max_clients", o.max_clients},
                       {"reserved_clients", o.reserved_clients},
                       {"max_inflight_per_client", o.max_inflight_per_client},
                       {"max_control_inflight_per_client", o.max_control_inflight_per_client},
                       {"max_control_inflight", o.max_control_inflight},
                       {"line_timeout_ms", o.line_timeout_ms},
                       {"idle_timeout_ms", o.idle_timeout_ms},
                       {"subscriber_queue", o.subscriber_queue},
                       {"max_range_limit", o.max_range_limit}}}};
      return answer(CachedAnswer{false, DumpJson(j), {}});
    }
    case Method::kStateGet:
      return answer(FromText(b.StateGet()));
    case Method::kStateAt:
      return answer(FromText(b.StateAt(r.seq)));
    case Method::kModelGet:
      return answer(FromText(b.ModelGet(r.format)));
    case Method::kPluginsList:
      return answer(FromText(b.PluginsList()));
    case Method::kEventsRange: {
      Result<std::vector<Event>> ev = b.EventsRange(r.from, r.to, r.limit);
      if (!ev.ok()) return answer(FromStatus(ev.status()));
      std::string out = "{\"events\":[";
      for (size_t i = 0; i < ev->size(); ++i) {
        if (i) out += ',';
        out += (*ev)[i].json ? *(*ev)[i].json : std::string("null");
      }
      out += "],\"next\":";
      if (!ev->empty() && ev->size() >= r.limit && ev->back().seq < r.to) {
        out += std::to_string(ev->back().seq + 1);
      } else {
        out += "null";
      }
      out += '}';
      return answer(CachedAnswer{false, std::move(out), {}});
    }
    case Method::kEventsSubscribe:
      return Subscribe(r, answer);
    case Method::kEventsUnsubscribe: {
      auto it = subs_.find(r.subscription);
      if (it == subs_.end()) {
        return answer(CachedAnswer{
            true, "",
            RpcError{kNotFound,
                     "no subscription " + std::to_string(r.subscription) + " on this connection"}});
      }
      std::shared_ptr<SubscriberSink> sink = it->second;
      sink->Close();
      b.Unsubscribe(it->first);
      subs_.erase(it);
      std::erase_if(history_, [&](const HistoryCursor& h) { return h.sink == sink; });
      shared_->subscribers--;
      return answer(CachedAnswer{false, "{\"unsubscribed\":true}", {}});
    }
    case Method::kHumanSignal:
    case Method::kCellPause:
    case Method::kCellResume:
    case Method::kCellAbort:
    case Method::kRunNew:
      return Control(r, answer);
  }
  answer(CachedAnswer{true, "", RpcError{kInternalError, "unhandled method"}});
}

// Returns a function any thread may call once with the answer for `token`.
std::function<void(const CachedAnswer&)> Connection::ControlCallback(uint64_t token) {
  std::weak_ptr<Connection> weak = weak_from_this();
  std::weak_ptr<Shared> weak_shared = shared_;
  return [weak, weak_shared, token](const CachedAnswer& a) {
    auto shared = weak_shared.lock();
    if (!shared) return;
    std::lock_guard lock(shared->life_mu);
    if (shared->dead) return;
    if (auto conn = weak.lock()) conn->DeliverControl(token, a);
  };
}

void Connection::Control(const Request& r, const Answer& answer) {
  if (!shared_->UidAllowed(peer_.uid)) {
    std::string allowed;
    for (uid_t u : shared_->options.allowed_uids) {
      allowed += (allowed.empty() ? "" : ", ") + std::to_string(u);
    }
    return answer(CachedAnswer{
        true, "",
        RpcError{kPermissionDenied, std::string(r.info->name) + " is a control method; peer uid " +
                                        std::to_string(peer_.uid) +
                                        " is not in socket.allowed_uids [" + allowed + "]"}});
  }
  uint64_t token = next_token_++;
  pending_control_[token] = answer;
  auto deliver = ControlCallback(token);
  ControlRequest req;
  req.method = r.info->method;
  req.params = r.control_params;
  req.request_id = r.request_id;
  req.peer = peer_;
  std::string key;
  if (r.request_id) {
    key = *r.request_id;
    // The method is part of the fingerprint: a request_id reused for another method or
    // other params is refused (docs/protocol.md "Idempotency").
    std::string fingerprint = std::string(r.info->name) + " " + DumpJson(r.control_params);
    if (!shared_->dedup.Begin(key, fingerprint, deliver)) return;  // answered or joined
  }
  // The control thread sends it to the backend in this connection's turn.
  shared_->SubmitControl(lane_, PendingControl{std::move(req), std::move(key), deliver});
}

void Connection::Subscribe(const Request& r, const Answer& answer) {
  auto sink = std::make_shared<SubscriberSink>(weak_from_this(), shared_->options.subscriber_queue);
  Result<Subscription> sub = shared_->backend->Subscribe(sink);
  if (!sub.ok()) return answer(FromStatus(sub.status()));
  sink->set_id(sub->id);
  subs_[sub->id] = sink;
  shared_->subscribers++;
  json result = {{"subscription", sub->id}, {"after_seq", sub->after_seq}};
  result["from"] = r.subscribe_from ? *r.subscribe_from : sub->after_seq + 1;
  answer(CachedAnswer{false, DumpJson(result), {}});
  if (r.subscribe_from && *r.subscribe_from <= sub->after_seq) {
    history_.push_back(HistoryCursor{sink, *r.subscribe_from, sub->after_seq});
  } else {
    history_.push_back(HistoryCursor{sink, 0, sub->after_seq, true});
  }
  PumpHistory();
}

// Strand. Sends history pages while the socket queue has room, so a long history goes at
// the subscriber's pace and never trips the drop bound; then hands over to live events.
void Connection::PumpHistory() {
  const size_t bound = shared_->options.subscriber_queue;
  const uint64_t page =
      std::max<uint64_t>(1, std::min<uint64_t>(shared_->options.max_range_limit, bound / 2));
  while (!history_.empty()) {
    {
      std::lock_guard lock(out_mu_);
      if (closed_ || dropping_) return;
    }
    HistoryCursor& h = history_.front();
    if (h.exhausted) {
      if (!h.sink->TryFinishHistory(h.until)) return;  // retried after a write completes
      history_.pop_front();
      continue;
    }
    if (queued_notifications() + page > bound) return;
    Result<std::vector<Event>> ev = Status(Code::kInternal, "backend threw");
    try {
      ev = shared_->backend->EventsRange(h.next, h.until, page);
    } catch (const std::exception& e) {
      ev = Status(Code::kInternal, std::string("backend threw: ") + e.what());
    }
    if (!ev.ok()) {
      Drop(h.sink->id(), "reading history at seq " + std::to_string(h.next) +
                             " failed: " + ev.status().ToString());
      return;
    }
    uint64_t last = h.next;
    for (const Event& e : *ev) {
      Enqueue(EventLine(h.sink->id(), e), true);
      last = e.seq;
    }
    if (ev->empty() || last >= h.until) {
      h.exhausted = true;
    } else {
      h.next = last + 1;
    }
  }
}

}  // namespace hrc::rpc
