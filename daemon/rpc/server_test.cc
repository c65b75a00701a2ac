// daemon/rpc/server_test.cc — the socket server against a fake Backend: every method round
// trips, malformed input is answered while another client keeps being served, 200 clients
// at once, a subscriber that never reads is dropped while the others get every event in
// order, control refused for a uid that is not allowed, request_id retries answered once.
// Synchronisation is by answers on the socket and by the fake's condition variables.
#include "daemon/rpc/server.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "daemon/rpc/client.h"

namespace hrc::rpc {
namespace {

using nlohmann::json;

// Keeps events in memory; publishes to subscribers under one lock (so calls per sink are
// serialised and ordered); answers control requests now or, when `defer` is set, when the
// test calls ReleaseControls() from its own thread.
class FakeBackend : public Backend {
 public:
  FakeBackend() { state_ = MakeJsonText(json{{"seq", 0}, {"state", {{"node", "start"}}}}); }

  Result<json> Status() override {
    std::lock_guard lock(mu_);
    return json{{"run", {{"id", "run-1"}, {"started_seq", 1}}},
                {"durable_seq", events_.size()},
                {"queue_depth", 0},
                {"fsync_latency_us", {{"p50", 300}, {"p99", 2000}, {"max", 4000}}},
                {"plugins", json::array({{{"id", "speech"}, {"health", "ok"}}})},
                {"degraded", nullptr}};
  }
  Result<JsonText> StateGet() override {
    std::lock_guard lock(mu_);
    return state_;
  }
  Result<JsonText> StateAt(uint64_t seq) override {
    std::lock_guard lock(mu_);
    if (seq > events_.size()) {
      return NotFound("seq " + std::to_string(seq) + " is past the durable end " +
                      std::to_string(events_.size()));
    }
    return MakeJsonText(json{{"seq", seq}, {"state", {{"node", "n" + std::to_string(seq)}}}});
  }
  Result<std::vector<Event>> EventsRange(uint64_t from, uint64_t to, uint64_t limit) override {
    std::lock_guard lock(mu_);
    std::vector<Event> out;
    for (uint64_t s = std::max<uint64_t>(from, 1); s <= to && s <= events_.size(); ++s) {
      if (out.size() >= limit) break;
      out.push_back(events_[s - 1]);
    }
    return out;
  }
  Result<JsonText> ModelGet(ModelFormat f) override {
    if (f == ModelFormat::kDot) return MakeJsonText(json{{"format", "dot"}, {"text", "digraph{}"}});
    return MakeJsonText(json{{"format", "json"}, {"model", {{"states", 36}}}});
  }
  Result<JsonText> PluginsList() override {
    return MakeJsonText(json{{"plugins", json::array({{{"id", "speech"}}})}});
  }
  Result<Subscription> Subscribe(std::shared_ptr<EventSink> sink) override {
    std::lock_guard lock(mu_);
    SubscriptionId id = next_sub_++;
    sinks_[id] = std::move(sink);
    return Subscription{id, events_.size()};
  }
  void Unsubscribe(SubscriptionId id) override {
    std::lock_guard lock(mu_);
    sinks_.erase(id);
  }
  void Control(ControlRequest req, ControlDone done) override {
    std::unique_lock lock(mu_);
    ++control_calls_;
    last_control_ = req;
    if (block_) {
      // Like the core when its queue is full (daemon/core/core.cc, Enqueue): Control waits.
      ++blocked_;
      cv_.notify_all();
      cv_.wait(lock, [&] { return !block_; });
      --blocked_;
    }
    if (defer_) {
      deferred_.push_back({std::move(req), std::move(done)});
      cv_.notify_all();
      return;
    }
    ControlReply reply = AppendControl(req);
    lock.unlock();
    done(reply);
  }

  // Appends one event of `payload_bytes` and delivers it; returns the ids of the sinks that
  // refused it (dropped subscribers).
  std::vector<SubscriptionId> Publish(size_t payload_bytes = 32) {
    std::lock_guard lock(mu_);
    return PublishLocked(payload_bytes);
  }
  void set_defer(bool d) {
    std::lock_guard lock(mu_);
    defer_ = d;
  }
  void WaitDeferred(size_t n) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return deferred_.size() >= n; });
  }
  // The i-th control request waiting in defer mode.
  ControlRequest deferred_at(size_t i) {
    std::lock_guard lock(mu_);
    return deferred_.at(i).first;
  }
  size_t deferred_count() {
    std::lock_guard lock(mu_);
    return deferred_.size();
  }
  // Block mode: Control() itself waits until set_block(false).
  void set_block(bool b) {
    std::lock_guard lock(mu_);
    block_ = b;
    cv_.notify_all();
  }
  void WaitBlocked(int n) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return blocked_ >= n; });
  }
  // Answers the deferred control requests from this (the test's) thread.
  void ReleaseControls() {
    std::vector<std::pair<ControlRequest, ControlDone>> d;
    std::vector<ControlReply> replies;
    {
      std::lock_guard lock(mu_);
      d.swap(deferred_);
      for (auto& [req, done] : d) replies.push_back(AppendControl(req));
    }
    for (size_t i = 0; i < d.size(); ++i) d[i].second(replies[i]);
  }
  int control_calls() {
    std::lock_guard lock(mu_);
    return control_calls_;
  }
  ControlRequest last_control() {
    std::lock_guard lock(mu_);
    return last_control_;
  }
  size_t subscribers() {
    std::lock_guard lock(mu_);
    return sinks_.size();
  }

 private:
  std::vector<SubscriptionId> PublishLocked(size_t payload_bytes) {
    uint64_t seq = events_.size() + 1;
    Event e{seq,
            MakeJsonText(json{
                {"seq", seq}, {"class", "input"}, {"payload", std::string(payload_bytes, 'x')}})};
    events_.push_back(e);
    // Backend contract (backend.h): a sink that returned false is never called again, so
    // it is forgotten here as the core forgets it, not left for the server's async
    // Unsubscribe (which raced the next Publish under the sanitizers and failed CI).
    std::vector<SubscriptionId> refused;
    for (auto it = sinks_.begin(); it != sinks_.end();) {
      if (it->second->OnEvent(e)) {
        ++it;
      } else {
        refused.push_back(it->first);
        it = sinks_.erase(it);
      }
    }
    return refused;
  }
  ControlReply AppendControl(const ControlRequest& req) {
    PublishLocked(8);
    ControlReply r;
    r.seq = events_.size();
    if (req.method == Method::kHumanSignal && req.params.value("name", "") == "bogus") {
      r.outcome = ControlReply::Outcome::kIgnored;
      r.reason = "state start takes no signal bogus";
    }
    return r;
  }

  std::mutex mu_;
  std::condition_variable cv_;
  JsonText state_;
  std::vector<Event> events_;
  std::map<SubscriptionId, std::shared_ptr<EventSink>> sinks_;
  SubscriptionId next_sub_ = 1;
  int control_calls_ = 0;
  ControlRequest last_control_;
  bool defer_ = false;
  bool block_ = false;
  int blocked_ = 0;
  std::vector<std::pair<ControlRequest, ControlDone>> deferred_;
};

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/hrc-rpc-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    options_.path = dir_ + "/hrcd.sock";
    options_.max_line_bytes = 64 * 1024;
    options_.max_batch = 8;
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }
  void StartServer() {
    auto s = Server::Start(options_, &backend_);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    server_ = std::move(*s);
  }
  std::unique_ptr<Client> Connect() {
    auto c = Client::Connect(options_.path);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(*c) : nullptr;
  }
  static json Parse(const Result<std::string>& line) {
    EXPECT_TRUE(line.ok()) << line.status().ToString();
    return line.ok() ? json::parse(*line) : json();
  }

  std::string dir_;
  ServerOptions options_;
  FakeBackend backend_;
  std::unique_ptr<Server> server_;
};

TEST_F(ServerTest, EveryMethodRoundTrips) {
  StartServer();
  backend_.Publish();
  backend_.Publish();
  auto c = Connect();
  ASSERT_TRUE(c);

  auto st = c->Call("daemon.status");
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_EQ((*st)["protocol_version"], kProtocolVersion);
  EXPECT_EQ((*st)["durable_seq"], 2);
  EXPECT_EQ((*st)["run"]["id"], "run-1");
  EXPECT_EQ((*st)["server"]["clients"], 1);
  EXPECT_EQ((*st)["degraded"], nullptr);

  auto sg = c->Call("state.get");
  ASSERT_TRUE(sg.ok());
  EXPECT_EQ((*sg)["state"]["node"], "start");

  auto sa = c->Call("state.at", {{"seq", 2}});
  ASSERT_TRUE(sa.ok());
  EXPECT_EQ((*sa)["state"]["node"], "n2");
  RpcError err;
  auto past = c->Call("state.at", {{"seq", 9}}, &err);
  EXPECT_FALSE(past.ok());
  EXPECT_EQ(err.code, kNotFound);
  EXPECT_NE(err.message.find("past the durable end 2"), std::string::npos) << err.message;

  auto er = c->Call("events.range", {{"from", 1}, {"to", 2}});
  ASSERT_TRUE(er.ok());
  ASSERT_EQ((*er)["events"].size(), 2u);
  EXPECT_EQ((*er)["events"][1]["seq"], 2);
  EXPECT_EQ((*er)["next"], nullptr);
  auto page = c->Call("events.range", {{"from", 1}, {"limit", 1}});
  ASSERT_TRUE(page.ok());
  EXPECT_EQ((*page)["events"].size(), 1u);
  EXPECT_EQ((*page)["next"], 2);

  auto mj = c->Call("model.get");
  ASSERT_TRUE(mj.ok());
  EXPECT_EQ((*mj)["model"]["states"], 36);
  auto md = c->Call("model.get", {{"format", "dot"}});
  ASSERT_TRUE(md.ok());
  EXPECT_EQ((*md)["text"], "digraph{}");

  auto pl = c->Call("plugins.list");
  ASSERT_TRUE(pl.ok());
  EXPECT_EQ((*pl)["plugins"][0]["id"], "speech");

  auto sig = c->Call("human.signal", {{"name", "done"}, {"args", {{"leg", 1}}}});
  ASSERT_TRUE(sig.ok()) << sig.status().ToString();
  EXPECT_EQ((*sig)["seq"], 3);
  EXPECT_EQ((*sig)["outcome"], "accepted");
  ControlRequest last = backend_.last_control();
  EXPECT_EQ(last.method, Method::kHumanSignal);
  EXPECT_EQ(last.params["args"]["leg"], 1);
  EXPECT_EQ(last.peer.uid, ::geteuid());
  EXPECT_EQ(last.peer.pid, ::getpid());

  auto ign = c->Call("human.signal", {{"name", "bogus"}});
  ASSERT_TRUE(ign.ok());
  EXPECT_EQ((*ign)["outcome"], "ignored");
  EXPECT_EQ((*ign)["reason"], "state start takes no signal bogus");

  for (const char* m : {"cell.pause", "cell.resume", "cell.abort", "run.new"}) {
    auto r = c->Call(m, {{"reason", "test"}});
    ASSERT_TRUE(r.ok()) << m << ": " << r.status().ToString();
    EXPECT_EQ((*r)["outcome"], "accepted") << m;
    EXPECT_EQ(MethodName(backend_.last_control().method), m);
  }

  auto sub = c->Call("events.subscribe", {{"from", 1}});
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  uint64_t sub_id = (*sub)["subscription"];
  EXPECT_EQ((*sub)["after_seq"], 8);
  for (uint64_t seq = 1; seq <= 8; ++seq) {
    auto n = c->NextNotification();
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    EXPECT_EQ((*n)["method"], "events.event");
    EXPECT_EQ((*n)["params"]["subscription"], sub_id);
    EXPECT_EQ((*n)["params"]["event"]["seq"], seq);
  }
  backend_.Publish();
  auto live = c->NextNotification();
  ASSERT_TRUE(live.ok());
  EXPECT_EQ((*live)["params"]["event"]["seq"], 9);
  auto un = c->Call("events.unsubscribe", {{"subscription", sub_id}});
  ASSERT_TRUE(un.ok()) << un.status().ToString();
  EXPECT_EQ(backend_.subscribers(), 0u);
}

TEST_F(ServerTest, BatchAnswersInOrderAndSkipsNotifications) {
  StartServer();
  auto c = Connect();
  ASSERT_TRUE(c);
  json reply = Parse(
      c->CallRaw(R"([{"jsonrpc":"2.0","id":1,"method":"state.get"},)"
                 R"({"jsonrpc":"2.0","method":"daemon.status"},)"
                 R"({"jsonrpc":"2.0","id":2,"method":"human.signal","params":{"name":"done"}},)"
                 R"({"jsonrpc":"2.0","id":3,"method":"nope"}])"));
  ASSERT_TRUE(reply.is_array()) << reply.dump();
  ASSERT_EQ(reply.size(), 3u);
  EXPECT_EQ(reply[0]["id"], 1);
  EXPECT_TRUE(reply[0].contains("result"));
  EXPECT_EQ(reply[1]["id"], 2);
  EXPECT_EQ(reply[1]["result"]["outcome"], "accepted");
  EXPECT_EQ(reply[2]["error"]["code"], kMethodNotFound);
}

TEST_F(ServerTest, MalformedCorpusAnsweredWhileAnotherClientIsServed) {
  StartServer();
  auto bad = Connect();
  auto good = Connect();
  ASSERT_TRUE(bad && good);
  const std::string deep = std::string(200, '[') + std::string(200, ']');
  const std::string huge_line = R"({"jsonrpc":"2.0","id":1,"method":"state.get","params":{"x":")" +
                                std::string(70 * 1024, 'a') + "\"}}";
  struct Case {
    std::string line;
    int code;
    const char* says;
  } cases[] = {
      {"{\"jsonrpc\":\"2.0\",", kParseError, "parse error"},
      {"hello", kParseError, "parse error"},
      {"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"state.get\xc3\x28\"}", kParseError, "UTF-8"},
      {R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":1e400}})", kParseError,
       "number overflow"},
      {R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":99999999999999999999999}})",
       kInvalidParams, "below 2^64"},
      {deep, kParseError, "nesting deeper than 64"},
      {huge_line, kLimitExceeded, "65536"},
      {R"({"jsonrpc":"2.0","id":1,"method":"state.at","params":{"seq":"one"}})", kInvalidParams,
       "must be a non-negative integer"},
      {R"({"jsonrpc":"2.0","id":1,"method":"events.range","params":{"from":true}})", kInvalidParams,
       "\"from\""},
      {R"({"jsonrpc":"2.0","id":1,"method":"human.signal","params":{"name":3}})", kInvalidParams,
       "\"name\" must be a string"},
      {R"({"jsonrpc":"2.0","id":1,"method":"launch.missiles"})", kMethodNotFound,
       "unknown method \"launch.missiles\""},
      {R"({"jsonrpc":"2.0","id":1,"method":"allocation.decisions"})", kMethodNotFound, "reserved"},
      {R"({"id":1,"method":"state.get"})", kInvalidRequest, "jsonrpc"},
      {"[1,1,1,1,1,1,1,1,1]", kInvalidRequest, "batch of 9 requests exceeds the limit of 8"},
      // Issue 9, defect 4: the last "method" once won and this appended a human signal.
      {R"({"jsonrpc":"2.0","id":1,"method":"daemon.status","method":"human.signal",)"
       R"("params":{"name":"task_done"}})",
       kInvalidRequest, "duplicate key \"method\" in the request object"},
  };
  for (const Case& c : cases) {
    json reply = Parse(bad->CallRaw(c.line));
    ASSERT_TRUE(reply.contains("error")) << c.line.substr(0, 80) << " → " << reply.dump();
    EXPECT_EQ(reply["error"]["code"], c.code) << c.line.substr(0, 80);
    std::string msg = reply["error"]["message"];
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
    auto ok = good->Call("daemon.status");
    ASSERT_TRUE(ok.ok()) << "other client after " << c.line.substr(0, 80) << ": "
                         << ok.status().ToString();
  }
  // An oversized line in pieces, without a newline yet: answered, rest skipped, and the
  // same connection is still usable afterwards.
  ASSERT_TRUE(bad->socket().WriteAll(std::string(40 * 1024, ' ')).ok());
  ASSERT_TRUE(bad->socket().WriteAll(std::string(40 * 1024, ' ')).ok());
  json too_long = Parse(bad->socket().ReadLine());
  EXPECT_EQ(too_long["error"]["code"], kLimitExceeded);
  ASSERT_TRUE(bad->socket().WriteAll(std::string(10, ' ') + "\n").ok());
  auto still = bad->Call("state.get");
  EXPECT_TRUE(still.ok()) << still.status().ToString();
  EXPECT_EQ(backend_.control_calls(), 0);  // nothing reached the log
}

TEST_F(ServerTest, TwoHundredConcurrentClients) {
  StartServer();
  constexpr int kClients = 200, kCalls = 20;
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(Connect());
    ASSERT_TRUE(clients.back());
  }
  std::atomic<int> ok{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      for (int k = 0; k < kCalls; ++k) {
        auto r = clients[i]->Call(k % 2 ? "state.get" : "daemon.status");
        if (r.ok() && (k % 2 ? (*r)["state"]["node"] == "start" : (*r).contains("server"))) ok++;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), kClients * kCalls);
  EXPECT_EQ(server_->stats().clients, static_cast<uint64_t>(kClients));
}

TEST_F(ServerTest, ClientsBeyondTheLimitAreToldAndClosed) {
  options_.max_clients = 2;
  options_.reserved_clients = 0;
  StartServer();
  auto a = Connect(), b = Connect();
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->Call("state.get").ok());
  ASSERT_TRUE(b->Call("state.get").ok());
  auto c = Connect();
  ASSERT_TRUE(c);
  json refused = Parse(c->socket().ReadLine());
  EXPECT_EQ(refused["error"]["code"], kLimitExceeded);
  EXPECT_FALSE(c->socket().ReadLine().ok());  // closed
  EXPECT_TRUE(a->Call("state.get").ok());
}

TEST_F(ServerTest, SlowSubscriberIsDroppedOthersGetEveryEventInOrder) {
  options_.subscriber_queue = 16;
  options_.drop_grace_ms = 60000;  // the test reads the final notice itself
  StartServer();
  for (int i = 0; i < 10; ++i) backend_.Publish();  // history before the subscriptions

  auto slow = Connect();
  ASSERT_TRUE(slow);
  auto slow_sub = slow->Call("events.subscribe", {{"from", 1}});
  ASSERT_TRUE(slow_sub.ok());
  uint64_t slow_id = (*slow_sub)["subscription"];

  constexpr int kReaders = 2;
  std::mutex mu;
  std::condition_variable cv;
  std::vector<uint64_t> got(kReaders, 0);
  std::vector<bool> in_order(kReaders, true);
  std::vector<std::unique_ptr<Client>> readers;
  for (int r = 0; r < kReaders; ++r) {
    readers.push_back(Connect());
    ASSERT_TRUE(readers.back());
    ASSERT_TRUE(readers.back()->Call("events.subscribe", {{"from", 1}}).ok());
  }
  std::atomic<uint64_t> total{10};
  std::vector<std::thread> threads;
  for (int r = 0; r < kReaders; ++r) {
    threads.emplace_back([&, r] {
      for (;;) {
        auto n = readers[r]->NextNotification();
        if (!n.ok()) return;
        if ((*n)["method"] != "events.event") return;
        uint64_t seq = (*n)["params"]["event"]["seq"];
        std::lock_guard lock(mu);
        if (seq != got[r] + 1) in_order[r] = false;
        got[r] = seq;
        cv.notify_all();
        if (seq == total.load() && total.load() > 10000) return;
      }
    });
  }
  auto wait_all = [&](uint64_t seq) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(20), [&] {
      for (uint64_t g : got) {
        if (g < seq) return false;
      }
      return true;
    });
  };
  ASSERT_TRUE(wait_all(10));
  // Lockstep: one event, then wait for both readers; the slow one never reads.
  bool dropped = false;
  uint64_t seq = 10;
  while (seq < 20000) {
    auto refused = backend_.Publish(1024);
    ++seq;
    total = seq;
    ASSERT_TRUE(wait_all(seq)) << "readers stalled at seq " << seq;
    if (!refused.empty()) {
      ASSERT_EQ(refused.size(), 1u);
      EXPECT_EQ(refused[0], slow_id);
      dropped = true;
      break;
    }
  }
  ASSERT_TRUE(dropped) << "the slow subscriber was never dropped";
  for (int i = 0; i < 50; ++i) {
    ++seq;
    total = seq;
    EXPECT_TRUE(backend_.Publish(1024).empty());
    ASSERT_TRUE(wait_all(seq));
  }
  total = 1u << 30;
  for (int r = 0; r < kReaders; ++r) {
    EXPECT_TRUE(in_order[r]) << "reader " << r;
    EXPECT_EQ(got[r], seq) << "reader " << r;
  }
  EXPECT_EQ(server_->stats().dropped_subscribers, 1u);

  // The slow one now reads: a prefix of the events in order, then the notice, then EOF.
  uint64_t last = 0;
  bool told = false;
  for (;;) {
    auto n = slow->NextNotification();
    if (!n.ok()) break;
    if ((*n)["method"] == "events.dropped") {
      told = true;
      EXPECT_EQ((*n)["params"]["subscription"], slow_id);
      EXPECT_NE((*n)["params"]["reason"].get<std::string>().find("slow subscriber"),
                std::string::npos);
      continue;
    }
    EXPECT_FALSE(told) << "an event after the drop notice";
    uint64_t s = (*n)["params"]["event"]["seq"];
    EXPECT_EQ(s, last + 1);
    last = s;
  }
  EXPECT_TRUE(told);
  EXPECT_GT(last, 10u);
  EXPECT_LT(last, seq);
  for (auto& r : readers) ::shutdown(r->socket().fd(), SHUT_RDWR);
  for (auto& t : threads) t.join();
}

TEST_F(ServerTest, HistoryLongerThanTheQueueIsPacedNotDropped) {
  options_.subscriber_queue = 8;
  options_.max_range_limit = 100;
  StartServer();
  for (int i = 0; i < 500; ++i) backend_.Publish(256);
  auto c = Connect();
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->Call("events.subscribe", {{"from", 1}}).ok());
  for (uint64_t seq = 1; seq <= 500; ++seq) {
    auto n = c->NextNotification();
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    ASSERT_EQ((*n)["method"], "events.event");
    ASSERT_EQ((*n)["params"]["event"]["seq"], seq);
  }
  EXPECT_EQ(server_->stats().dropped_subscribers, 0u);
}

TEST_F(ServerTest, ControlRefusedForAUidNotAllowed) {
  options_.allow_default_uids = false;
  options_.allowed_uids = {::geteuid() + 1};
  StartServer();
  auto c = Connect();
  ASSERT_TRUE(c);
  for (const char* m : {"human.signal", "cell.pause", "cell.resume", "cell.abort", "run.new"}) {
    RpcError err;
    json params = std::string(m) == "human.signal" ? json{{"name", "done"}} : json::object();
    auto r = c->Call(m, params, &err);
    EXPECT_FALSE(r.ok()) << m;
    EXPECT_EQ(err.code, kPermissionDenied) << m;
    EXPECT_NE(err.message.find("peer uid " + std::to_string(::geteuid())), std::string::npos)
        << err.message;
  }
  EXPECT_EQ(backend_.control_calls(), 0);
  EXPECT_TRUE(c->Call("state.get").ok());
}

TEST_F(ServerTest, RequestIdRetryGetsTheFirstAnswer) {
  StartServer();
  auto a = Connect(), b = Connect();
  ASSERT_TRUE(a && b);
  json params = {{"name", "done"}, {"request_id", "r-1"}};
  auto first = a->Call("human.signal", params);
  ASSERT_TRUE(first.ok());
  auto again = b->Call("human.signal", params);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*first, *again);
  EXPECT_EQ(backend_.control_calls(), 1);
  EXPECT_EQ(backend_.last_control().request_id, "r-1");
  RpcError err;
  auto other = b->Call("cell.abort", {{"request_id", "r-1"}}, &err);
  EXPECT_FALSE(other.ok());
  EXPECT_EQ(err.code, kInvalidParams);
  EXPECT_NE(err.message.find("already used"), std::string::npos) << err.message;
  EXPECT_EQ(backend_.control_calls(), 1);
}

TEST_F(ServerTest, RetryWhileTheFirstIsInFlightJoinsIt) {
  StartServer();
  backend_.set_defer(true);
  auto a = Connect(), b = Connect();
  ASSERT_TRUE(a && b);
  const std::string req =
      R"({"jsonrpc":"2.0","id":"x","method":"human.signal","params":{"name":"done","request_id":"r-2"}})";
  ASSERT_TRUE(a->socket().WriteAll(req + "\n").ok());
  backend_.WaitDeferred(1);
  // b's retry, then a status call: once the status is answered the retry has been seen.
  ASSERT_TRUE(b->socket().WriteAll(req + "\n").ok());
  auto status = b->Call("daemon.status");
  ASSERT_TRUE(status.ok());
  EXPECT_EQ(backend_.control_calls(), 1);
  backend_.ReleaseControls();  // answers from the test thread
  json ra = Parse(a->socket().ReadLine());
  json rb = Parse(b->socket().ReadLine());
  EXPECT_EQ(ra["result"], rb["result"]);
  EXPECT_EQ(ra["result"]["outcome"], "accepted");
  EXPECT_EQ(backend_.control_calls(), 1);
}

TEST_F(ServerTest, AnswersAPeerThatShutItsSendingSide) {
  StartServer();
  auto c = Connect();
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->socket().WriteAll(R"({"jsonrpc":"2.0","id":5,"method":"state.get"})").ok());
  ::shutdown(c->socket().fd(), SHUT_WR);
  json r = Parse(c->socket().ReadLine());
  EXPECT_EQ(r["id"], 5);
  EXPECT_FALSE(c->socket().ReadLine().ok());
}

TEST_F(ServerTest, SocketFileModeAndStaleOrLiveSocket) {
  // A stale socket file: bound once, nobody listening.
  int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strcpy(addr.sun_path, options_.path.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  ::close(fd);
  StartServer();
  struct stat st {};
  ASSERT_EQ(::stat(options_.path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  // A second server on a live socket is refused and leaves the first one alone.
  FakeBackend other;
  auto second = Server::Start(options_, &other);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), Code::kAlreadyExists);
  EXPECT_NE(second.status().message().find(options_.path), std::string::npos);
  auto c = Connect();
  ASSERT_TRUE(c && c->Call("state.get").ok());
  server_.reset();
  EXPECT_NE(::access(options_.path.c_str(), F_OK), 0);  // unlinked at stop
  // A regular file in the way is refused, not removed.
  {
    std::FILE* f = std::fopen(options_.path.c_str(), "w");
    std::fclose(f);
  }
  auto third = Server::Start(options_, &other);
  ASSERT_FALSE(third.ok());
  EXPECT_NE(third.status().message().find("not a socket"), std::string::npos);
  EXPECT_EQ(::access(options_.path.c_str(), F_OK), 0);
}

// ---- issue 9, defect 5: nobody can hold the socket for ever ------------------------------

// 256 connections of a uid that may not control, each with half a line, fill every slot but
// the reserved ones; the operator's uid still gets in and is answered. Needs root (to
// connect as another uid); skipped otherwise.
TEST_F(ServerTest, HalfLineCrowdCannotLockOutAnAllowedUid) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to connect as another uid (setuid)";
  constexpr uid_t kNobody = 65534;
  options_.line_timeout_ms = 600000;  // only the reserved slots are under test here
  options_.mode = 0666;
  ASSERT_EQ(::chmod(dir_.c_str(), 0755), 0);
  StartServer();
  ASSERT_EQ(options_.max_clients, 256u);
  ASSERT_EQ(options_.reserved_clients, 8u);
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Child: only system calls from here on.
    ::close(go[1]);
    if (::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) ::_exit(2);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, options_.path.c_str(), sizeof(addr.sun_path) - 1);
    static const char kHalf[] = "{\"jsonrpc\":\"2.0\",\"id\":1,\"meth";
    for (int i = 0; i < 256; ++i) {
      int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
      if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
        ::_exit(3);
      }
      (void)!::write(fd, kHalf, sizeof(kHalf) - 1);
    }
    char c;
    (void)!::read(go[0], &c, 1);  // until the parent is done
    ::_exit(0);
  }
  ::close(go[0]);
  // Wait until the server has decided on all 256 (accepted or refused).
  for (;;) {
    ServerStats st = server_->stats();
    if (st.accepted_total + st.refused_total >= 256) break;
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "child exited early: " << status;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  auto op = Client::Connect(options_.path, std::chrono::milliseconds(20000));
  ASSERT_TRUE(op.ok()) << op.status().ToString();
  auto st = (*op)->Call("daemon.status");
  ASSERT_TRUE(st.ok()) << "the operator was locked out: " << st.status().ToString();
  EXPECT_EQ((*st)["server"]["clients"], 256 - 8 + 1);
  EXPECT_EQ(server_->stats().refused_total, 8u);
  EXPECT_EQ((*st)["server"]["limits"]["reserved_clients"], 8);
  ::close(go[1]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

// A line that does not end within line_timeout_ms of its first byte: the client is told why
// and closed; a client whose lines do end is not.
TEST_F(ServerTest, AHalfLineIsClosedAfterTheLineTimeout) {
  options_.line_timeout_ms = 200;
  StartServer();
  auto slow = Client::Connect(options_.path, std::chrono::milliseconds(20000));
  ASSERT_TRUE(slow.ok());
  ASSERT_TRUE((*slow)->Call("daemon.status").ok());
  ASSERT_TRUE((*slow)->socket().WriteAll(R"({"jsonrpc":"2.0","id":1,"meth)").ok());
  auto told = (*slow)->socket().ReadLine();
  ASSERT_TRUE(told.ok()) << "not told: " << told.status().ToString();
  json e = json::parse(*told);
  EXPECT_EQ(e["error"]["code"], kDeadlineExceeded);
  EXPECT_NE(e["error"]["message"].get<std::string>().find("socket.line_timeout_ms"),
            std::string::npos)
      << *told;
  auto eof = (*slow)->socket().ReadLine();
  EXPECT_FALSE(eof.ok());
  EXPECT_EQ(eof.status().code(), Code::kUnavailable) << eof.status().ToString();  // closed
  EXPECT_EQ(server_->stats().timed_out_total, 1u);
  // Complete lines, however many, never trip it.
  auto good = Connect();
  ASSERT_TRUE(good);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(good->Call("state.get").ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(server_->stats().timed_out_total, 1u);
}

// A connection with nothing going on is closed after idle_timeout_ms, with a reason; a
// subscriber that has nothing to read is not idle.
TEST_F(ServerTest, AnIdleConnectionIsClosedButASubscriberIsNot) {
  options_.idle_timeout_ms = 200;
  StartServer();
  auto sub = Client::Connect(options_.path, std::chrono::milliseconds(20000));
  ASSERT_TRUE(sub.ok());
  ASSERT_TRUE((*sub)->Call("events.subscribe").ok());
  auto idle = Client::Connect(options_.path, std::chrono::milliseconds(20000));
  ASSERT_TRUE(idle.ok());
  ASSERT_TRUE((*idle)->Call("daemon.status").ok());
  auto told = (*idle)->socket().ReadLine();
  ASSERT_TRUE(told.ok()) << "not told: " << told.status().ToString();
  json e = json::parse(*told);
  EXPECT_EQ(e["error"]["code"], kDeadlineExceeded);
  EXPECT_NE(e["error"]["message"].get<std::string>().find("socket.idle_timeout_ms"),
            std::string::npos)
      << *told;
  EXPECT_FALSE((*idle)->socket().ReadLine().ok());  // closed
  // The subscriber has been quiet as long as the idle one, and is still served.
  backend_.Publish();
  auto n = (*sub)->NextNotification();
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ((*n)["params"]["event"]["seq"], 1);
  EXPECT_EQ(server_->stats().timed_out_total, 1u);
}

// ---- issue 9, defect 6: a control flood does not starve readers ---------------------------

// A backend whose Control() waits (as the core's does while its queue is full) must not
// take a socket thread with it: daemon.status is answered meanwhile, even on one thread.
TEST_F(ServerTest, AControlThatWaitsInTheBackendDoesNotDelayReads) {
  options_.threads = 1;
  StartServer();
  backend_.set_block(true);
  auto ctl = Connect();
  ASSERT_TRUE(ctl);
  ASSERT_TRUE(ctl->socket()
                  .WriteAll(R"({"jsonrpc":"2.0","id":1,"method":"human.signal",)"
                            R"("params":{"name":"done"}})"
                            "\n")
                  .ok());
  backend_.WaitBlocked(1);
  auto reader = Client::Connect(options_.path, std::chrono::milliseconds(20000));
  ASSERT_TRUE(reader.ok());
  auto st = (*reader)->Call("daemon.status");
  EXPECT_TRUE(st.ok()) << "a read waited behind a control: " << st.status().ToString();
  backend_.set_block(false);
  json r = Parse(ctl->socket().ReadLine());
  EXPECT_EQ(r["result"]["outcome"], "accepted");
}

// One connection with many controls in flight gets max_control_inflight_per_client of them
// to the backend at a time; another connection's control goes next, not after all of them.
TEST_F(ServerTest, ControlsOfOneConnectionCannotMonopoliseTheBackend) {
  options_.max_control_inflight_per_client = 4;
  StartServer();
  backend_.set_defer(true);
  auto flood = Connect(), other = Connect();
  ASSERT_TRUE(flood && other);
  other->socket().SetTimeout(std::chrono::milliseconds(20000));
  std::string lines;
  for (int i = 0; i < 20; ++i) {
    lines += R"({"jsonrpc":"2.0","id":)" + std::to_string(i) +
             R"(,"method":"human.signal","params":{"name":"done","request_id":"f-)" +
             std::to_string(i) + "\"}}\n";
  }
  ASSERT_TRUE(flood->socket().WriteAll(lines).ok());
  backend_.WaitDeferred(4);
  ASSERT_TRUE(other->socket()
                  .WriteAll(R"({"jsonrpc":"2.0","id":"o","method":"cell.pause",)"
                            R"("params":{"request_id":"o-1"}})"
                            "\n")
                  .ok());
  backend_.WaitDeferred(5);
  EXPECT_EQ(backend_.deferred_at(4).request_id, "o-1")
      << "the other connection's control waited behind the flood";
  for (size_t i = 0; i < 4; ++i)
    EXPECT_EQ(backend_.deferred_at(i).request_id, "f-" + std::to_string(i));
  EXPECT_EQ(backend_.deferred_count(), 5u);  // the flood's fifth waits for its turn
  EXPECT_EQ(server_->stats().controls_in_flight, 5u);
  // Let everything through: all 21 are answered (a control's answer comes when it is
  // recorded, so not necessarily in the order sent: docs/protocol.md "Framing").
  backend_.set_defer(false);
  backend_.ReleaseControls();
  flood->socket().SetTimeout(std::chrono::milliseconds(20000));
  std::set<int> ids;
  for (int i = 0; i < 20; ++i) {
    json r = Parse(flood->socket().ReadLine());
    EXPECT_EQ(r["result"]["outcome"], "accepted") << r.dump();
    ids.insert(r.value("id", -1));
  }
  EXPECT_EQ(ids.size(), 20u);
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), 19);
  json o = Parse(other->socket().ReadLine());
  EXPECT_EQ(o["result"]["outcome"], "accepted");
  EXPECT_EQ(backend_.control_calls(), 21);
}

}  // namespace
}  // namespace hrc::rpc
