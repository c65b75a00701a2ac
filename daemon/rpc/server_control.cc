// daemon/rpc/server_control.cc — the request_id answer cache (backend.h, Backend::Control)
// and the control turn: one control thread takes one request from each connection's lane
// in turn, within the in-flight limits (docs/protocol.md, "Limits and configuration"; the
// top of server.cc).
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "daemon/rpc/server_internal.h"

namespace hrc::rpc {

// Returns true if `key` is new: the caller must run the request and call Finish(). Else
// `answer` is called (now, or when the first request finishes) with the first answer.
bool DedupCache::Begin(const std::string& key, const std::string& fingerprint, AnswerFn answer) {
  std::unique_lock lock(mu_);
  auto it = map_.find(key);
  if (it == map_.end()) {
    Entry e;
    e.fingerprint = fingerprint;
    e.lru = lru_.end();  // in flight: not in the LRU list until answered
    map_.emplace(key, std::move(e));
    return true;
  }
  Entry& e = it->second;
  if (e.fingerprint != fingerprint) {
    lock.unlock();
    answer(CachedAnswer{
        true, "",
        RpcError{kInvalidParams, "request_id \"" + key +
                                     "\" was already used for a different "
                                     "request (" +
                                     e.fingerprint.substr(0, 200) + "); use a fresh request_id"}});
    return false;
  }
  if (e.done) lru_.splice(lru_.begin(), lru_, e.lru);
  if (e.done) {
    CachedAnswer a = e.answer;
    lock.unlock();
    answer(a);
  } else {
    e.waiters.push_back(std::move(answer));
  }
  return false;
}

// Records the answer of the first request for `key` and answers its waiters. An error
// means nothing was appended, so it is not cached: a later retry runs again.
void DedupCache::Finish(const std::string& key, const CachedAnswer& answer) {
  std::vector<AnswerFn> waiters;
  {
    std::lock_guard lock(mu_);
    auto it = map_.find(key);
    if (it == map_.end()) return;
    if (it->second.done) return;  // answered already (cannot happen: one Finish per Begin)
    waiters = std::move(it->second.waiters);
    if (answer.is_error) {
      map_.erase(it);
    } else {
      it->second.done = true;
      it->second.answer = answer;
      lru_.push_front(key);
      it->second.lru = lru_.begin();
      Evict();
    }
  }
  for (auto& w : waiters) w(answer);
}

// REQUIRES: mu_ held. Keeps at most capacity_ answered entries, dropping the coldest.
// In-flight entries are not in lru_ (their number is bounded by the clients' in-flight
// limits), so this is O(1) per call however many are in flight.
void DedupCache::Evict() {
  while (lru_.size() > capacity_) {
    map_.erase(lru_.back());
    lru_.pop_back();
  }
}

// REQUIRES: ctl_mu held.
void Shared::MaybeRingLocked(const std::shared_ptr<ControlLane>& lane) {
  if (!lane->closed && !lane->in_ring && !lane->waiting.empty() &&
      lane->inflight < options.max_control_inflight_per_client) {
    lane->in_ring = true;
    ring.push_back(lane);
    ctl_cv.notify_one();
  }
}

// Any thread. Queues `p` on its connection's lane; when the connection or the server is
// going away it is answered at once with an error instead (nothing was appended).
void Shared::SubmitControl(const std::shared_ptr<ControlLane>& lane, PendingControl p) {
  {
    std::lock_guard lock(ctl_mu);
    if (!ctl_stop && !lane->closed) {
      lane->waiting.push_back(std::move(p));
      ++ctl_waiting;
      MaybeRingLocked(lane);
      return;
    }
  }
  CachedAnswer a{true, "",
                 RpcError{kShuttingDown,
                          "the server is closing this connection; "
                          "nothing was appended, retry"}};
  if (!p.key.empty()) dedup.Finish(p.key, a);
  p.deliver(a);
}

// The connection closed: its waiting requests are never sent. A request_id among them is
// released with an error (nothing was appended), so a retry elsewhere runs again.
void Shared::CloseLane(const std::shared_ptr<ControlLane>& lane) {
  std::deque<PendingControl> dropped;
  {
    std::lock_guard lock(ctl_mu);
    lane->closed = true;
    dropped.swap(lane->waiting);
    ctl_waiting -= dropped.size();
  }
  for (PendingControl& p : dropped) {
    if (!p.key.empty()) {
      dedup.Finish(p.key, CachedAnswer{true, "",
                                       RpcError{kUnavailable,
                                                "the connection that sent this request_id "
                                                "closed before it reached the core; nothing "
                                                "was appended, retry"}});
    }
  }
}

// The control thread: round robin over the lanes with a request waiting.
void Shared::ControlLoop() {
  for (;;) {
    std::shared_ptr<ControlLane> lane;
    PendingControl p;
    {
      std::unique_lock lock(ctl_mu);
      ctl_cv.wait(lock, [&] {
        return ctl_stop || (!ring.empty() && ctl_inflight < options.max_control_inflight);
      });
      if (ctl_stop) return;
      lane = std::move(ring.front());
      ring.pop_front();
      lane->in_ring = false;
      if (lane->closed || lane->waiting.empty()) continue;
      p = std::move(lane->waiting.front());
      lane->waiting.pop_front();
      --ctl_waiting;
      ++lane->inflight;
      ++ctl_inflight;
      MaybeRingLocked(lane);  // its next one goes to the back of the turn
    }
    SendControl(std::move(lane), std::move(p));
  }
}

void Shared::SendControl(std::shared_ptr<ControlLane> lane, PendingControl p) {
  std::weak_ptr<Shared> weak_self = self;
  auto finished = std::make_shared<std::atomic<bool>>(false);
  auto done = [weak_self, lane, key = p.key, deliver = p.deliver,
               finished](Result<ControlReply> result) {
    if (finished->exchange(true)) return;  // Backend contract: once; be safe anyway
    CachedAnswer a = result.ok() ? CachedAnswer{false, DumpJson(ControlReplyJson(*result)), {}}
                                 : CachedAnswer{true, "",
                                                RpcError{ErrorCodeFor(result.status().code()),
                                                         result.status().message()}};
    auto shared = weak_self.lock();
    if (shared) {
      if (!key.empty()) shared->dedup.Finish(key, a);  // and its retries
      std::lock_guard lock(shared->ctl_mu);
      --lane->inflight;
      --shared->ctl_inflight;
      shared->MaybeRingLocked(lane);
      shared->ctl_cv.notify_one();
    }
    deliver(a);
  };
  try {
    backend->Control(std::move(p.request), done);
  } catch (const std::exception& e) {
    done(Status(Code::kInternal, std::string("backend threw: ") + e.what()));
  }
}

}  // namespace hrc::rpc
