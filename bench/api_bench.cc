// bench/api_bench.cc — requests/s and p50/p99 latency of daemon.status and state.get over
// hrcd's socket (an in-process rpc::Server with a fake Backend), with 1 and 16 clients,
// beside redis-server on a Unix socket answering GET of values of the same sizes.
//
// One client program drives both: the same blocking LineSocket (daemon/rpc/client.h)
// speaks JSON-RPC to hrcd and RESP to Redis, and does the same work per request for each
// (write the request, read the whole reply, check its first bytes; no JSON parsing), so
// only the servers differ. The state.get reply is a realistic ~4 KB table-cell state; the
// Redis values have exactly the byte sizes of hrcd's two result payloads.
// redis-server is started by this program in a temporary directory
// (--port 0 --unixsocket ... --save '' --appendonly no) and stopped at the end; without
// it the Redis rows are skipped with a message. The summary at the end prints the ratios.
//
// The control-flood row (issue 9, defect 6): 200 connections keep 64 human.signal requests
// (each with its own request_id) in flight each, and one more client measures daemon.status
// latency meanwhile; the goal is a status p99 <= 50 ms, beside the same client's p99 without
// the flood (the daemon.status x1 row). The fake Backend's Control() is built like the
// core's (daemon/core/core.cc, Enqueue): a queue bounded at queue.bound (4096) where a full
// queue makes Control() wait up to propose_deadline_ms (2 s), drained by one "core thread"
// that answers a batch per simulated fsync (HRC_API_BENCH_FSYNC_US, default 1000 us) plus
// the core's work per control (HRC_API_BENCH_CORE_RATE controls/s, default 2000: the rate
// issue 9 measured on the real daemon under this load), so the flood saturates it as it did.
// HRC_API_BENCH_FLOOD_SOCKET=PATH aims that row at a running hrcd instead (its signal:
// HRC_API_BENCH_SIGNAL, default task_done, the crusher cell's; HRC_API_BENCH_FLOOD_METHOD=
// cell.pause floods with cell.pause {reason, request_id} instead, for a cell without signals).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "daemon/rpc/client.h"
#include "daemon/rpc/server.h"

namespace {

using hrc::rpc::LineSocket;
using nlohmann::json;

// A state of the table cell as the core would publish it: FSM node, variables, in-flight
// actions, recent transitions, hash. About 4 KB when encoded.
json RealisticState() {
  json vars = json::object();
  for (int i = 0; i < 4; ++i) {
    vars["leg" + std::to_string(i)] = {{"attached", i < 2},
                                       {"pose", {0.41 * i, 0.2, 0.75}},
                                       {"held_by", i == 1 ? "robot.left" : "none"}};
  }
  vars["tabletop"] = {{"placed", true}, {"pose", {0.5, 0.0, 0.72, 0.0, 0.0, 0.0, 1.0}}};
  json history = json::array();
  for (int i = 0; i < 24; ++i) {
    history.push_back({{"seq", 1000 + i},
                       {"from", "s" + std::to_string(i)},
                       {"to", "s" + std::to_string(i + 1)},
                       {"input", "perception.user_action"},
                       {"vtime_ns", 1500000000LL * i}});
  }
  json inflight = json::array();
  for (int i = 0; i < 3; ++i) {
    inflight.push_back({{"request", {{"seq", 1023}, {"index", i}}},
                        {"action", i ? "perception.track_hands" : "motion.hold_tabletop"},
                        {"deadline_vtime_ns", 40000000000LL + i},
                        {"args", {{"arm", "left"}}}});
  }
  return {{"seq", 1024},
          {"hash", std::string(64, 'a')},
          {"run", "0b5f3c2e-run"},
          {"vtime_ns", 36000000000LL},
          {"state",
           {{"model", "table"},
            {"node", "s24_robot_holds_tabletop"},
            {"vars", vars},
            {"inflight", inflight},
            {"recent", history}}}};
}

class BenchBackend : public hrc::rpc::Backend {
 public:
  BenchBackend() : state_(hrc::rpc::MakeJsonText(RealisticState())) {
    if (const char* f = std::getenv("HRC_API_BENCH_FSYNC_US")) fsync_us_ = std::atoi(f);
    if (const char* r = std::getenv("HRC_API_BENCH_CORE_RATE")) core_rate_ = std::atof(r);
    core_ = std::thread([this] { CoreLoop(); });
  }
  ~BenchBackend() override {
    {
      std::lock_guard lock(qmu_);
      stopping_ = true;
    }
    qcv_.notify_all();
    core_.join();
  }
  hrc::Result<json> Status() override {
    return json{{"run", {{"id", "0b5f3c2e-run"}, {"started_seq", 1}}},
                {"durable_seq", 1024},
                {"queue_depth", 0},
                {"fsync_latency_us", {{"p50", 310}, {"p99", 2400}, {"max", 4100}}},
                {"plugins", json::array({{{"id", "speech"}, {"health", "ok"}},
                                         {{"id", "script-world"}, {"health", "ok"}}})},
                {"degraded", nullptr}};
  }
  hrc::Result<hrc::rpc::JsonText> StateGet() override { return state_; }
  hrc::Result<hrc::rpc::JsonText> StateAt(uint64_t) override { return state_; }
  hrc::Result<std::vector<hrc::rpc::Event>> EventsRange(uint64_t, uint64_t, uint64_t) override {
    return std::vector<hrc::rpc::Event>{};
  }
  hrc::Result<hrc::rpc::JsonText> ModelGet(ModelFormat) override { return state_; }
  hrc::Result<hrc::rpc::JsonText> PluginsList() override { return state_; }
  hrc::Result<hrc::rpc::Subscription> Subscribe(std::shared_ptr<hrc::rpc::EventSink>) override {
    return hrc::rpc::Subscription{1, 1024};
  }
  void Unsubscribe(hrc::rpc::SubscriptionId) override {}
  // Like Core::Enqueue: wait for room up to the deadline, then refuse.
  void Control(hrc::rpc::ControlRequest, hrc::rpc::ControlDone done) override {
    std::unique_lock lock(qmu_);
    if (queue_.size() >= kQueueBound) {
      bool room = qcv_.wait_for(lock, std::chrono::milliseconds(2000),
                                [&] { return queue_.size() < kQueueBound || stopping_; });
      if (!room) {
        lock.unlock();
        done(hrc::Unavailable("the core's queue stayed full past its deadline"));
        return;
      }
    }
    queue_.push_back(std::move(done));
    qcv_.notify_all();
  }
  size_t state_bytes() const { return state_->size(); }

 private:
  static constexpr size_t kQueueBound = 4096;  // hrcd.yaml queue.bound's default
  // One batch per simulated fsync, answered in order, like the core loop's group commit.
  void CoreLoop() {
    uint64_t seq = 1024;
    std::unique_lock lock(qmu_);
    for (;;) {
      qcv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty() && stopping_) return;
      std::deque<hrc::rpc::ControlDone> batch;
      batch.swap(queue_);
      qcv_.notify_all();
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::microseconds(
          fsync_us_ + static_cast<int64_t>(batch.size() * 1e6 / std::max(core_rate_, 1.0))));
      for (auto& done : batch) {
        hrc::rpc::ControlReply r;
        r.seq = ++seq;
        done(r);
      }
      lock.lock();
    }
  }

  hrc::rpc::JsonText state_;
  int fsync_us_ = 1000;
  double core_rate_ = 2000;
  std::mutex qmu_;
  std::condition_variable qcv_;
  std::deque<hrc::rpc::ControlDone> queue_;  // GUARDED_BY(qmu_)
  bool stopping_ = false;                    // GUARDED_BY(qmu_)
  std::thread core_;
};

struct Env {
  std::string dir;
  std::string hrcd_socket;
  std::string redis_socket;
  pid_t redis_pid = -1;
  std::string redis_missing;  // why Redis rows are skipped
  size_t status_bytes = 0, state_bytes = 0;
  BenchBackend backend;
  std::unique_ptr<hrc::rpc::Server> server;
};
Env* g_env = nullptr;

// Latency samples (ns) per benchmark name, merged from every thread.
std::mutex g_mu;
std::map<std::string, std::vector<int64_t>> g_lat;
std::map<std::string, double> g_rps;

std::string FindRedis() {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= p.size()) {
    size_t end = p.find(':', start);
    std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    std::string cand = dir + "/redis-server";
    if (::access(cand.c_str(), X_OK) == 0) return cand;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return "";
}

std::string RespCommand(const std::vector<std::string>& args) {
  std::string out = "*" + std::to_string(args.size()) + "\r\n";
  for (const std::string& a : args) out += "$" + std::to_string(a.size()) + "\r\n" + a + "\r\n";
  return out;
}

bool StartRedis(Env* env) {
  std::string bin = FindRedis();
  if (bin.empty()) {
    env->redis_missing = "redis-server not found in PATH (Debian package redis-server)";
    return false;
  }
  env->redis_socket = env->dir + "/redis.sock";
  std::string log = env->dir + "/redis.log";
  pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(bin.c_str(), bin.c_str(), "--port", "0", "--unixsocket", env->redis_socket.c_str(),
            "--unixsocketperm", "700", "--save", "", "--appendonly", "no", "--daemonize", "no",
            "--logfile", log.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  env->redis_pid = pid;
  // Startup: poll for the socket (the benchmark's own setup, not a measurement).
  for (int i = 0; i < 500; ++i) {
    auto s = LineSocket::Connect(env->redis_socket);
    if (s.ok()) {
      for (const auto& [key, size] : {std::pair<std::string, size_t>{"status", env->status_bytes},
                                      {"state", env->state_bytes}}) {
        if (!(*s)->WriteAll(RespCommand({"SET", key, std::string(size, 'v')})).ok()) break;
        auto ok = (*s)->ReadLine();
        if (!ok.ok() || *ok != "+OK\r") {
          env->redis_missing = "redis SET failed";
          return false;
        }
      }
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  env->redis_missing = "redis-server did not open its socket within 5 s (see " + log + ")";
  return false;
}

void StopRedis(Env* env) {
  if (env->redis_pid > 0) {
    ::kill(env->redis_pid, SIGTERM);
    int st = 0;
    ::waitpid(env->redis_pid, &st, 0);
    env->redis_pid = -1;
  }
}

enum class Target { kHrcd, kRedis };

void Record(benchmark::State& state, const std::string& name, std::vector<int64_t>& lat) {
  std::lock_guard lock(g_mu);
  auto& all = g_lat[name];
  all.insert(all.end(), lat.begin(), lat.end());
  (void)state;
}

// One request per iteration on this thread's own connection.
void BM_Request(benchmark::State& state, Target target, std::string method) {
  const std::string name = std::string(target == Target::kHrcd ? "hrcd " : "redis ") + method +
                           " x" + std::to_string(state.threads());
  if (target == Target::kRedis && g_env->redis_pid < 0) {
    state.SkipWithError(("skipped: " + g_env->redis_missing).c_str());
    return;
  }
  auto sock =
      LineSocket::Connect(target == Target::kHrcd ? g_env->hrcd_socket : g_env->redis_socket);
  if (!sock.ok()) {
    state.SkipWithError(sock.status().ToString().c_str());
    return;
  }
  std::string request;
  if (target == Target::kHrcd) {
    request = "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"" + method + "\"}\n";
  } else {
    request = RespCommand({"GET", method == "daemon.status" ? "status" : "state"});
  }
  std::vector<int64_t> lat;
  lat.reserve(1 << 16);
  size_t bytes = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    if (!(*sock)->WriteAll(request).ok()) {
      state.SkipWithError("write failed");
      break;
    }
    auto line = (*sock)->ReadLine();
    if (!line.ok()) {
      state.SkipWithError(line.status().ToString().c_str());
      break;
    }
    if (target == Target::kHrcd) {
      if (line->compare(0, 24, "{\"jsonrpc\":\"2.0\",\"id\":1,") != 0 ||
          line->find("\"result\"") == std::string::npos) {
        state.SkipWithError(("bad answer: " + line->substr(0, 100)).c_str());
        break;
      }
      bytes += line->size() + 1;
    } else {
      if (line->empty() || (*line)[0] != '$') {
        state.SkipWithError(("bad RESP answer: " + line->substr(0, 100)).c_str());
        break;
      }
      size_t n = std::stoul(line->substr(1));
      auto body = (*sock)->ReadExact(n + 2);
      if (!body.ok()) {
        state.SkipWithError("short RESP bulk");
        break;
      }
      bytes += line->size() + 1 + n + 2;
    }
    lat.push_back(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
            .count());
  }
  state.counters["req/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["reply_B"] =
      benchmark::Counter(state.iterations() ? static_cast<double>(bytes) / state.iterations() : 0,
                         benchmark::Counter::kAvgThreads);
  Record(state, name, lat);
}

// Microseconds at quantile p of nanosecond samples.
double Percentile(std::vector<int64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i] / 1000.0;
}

// ---- control flood (issue 9, defect 6) ----

struct FloodResult {
  std::vector<int64_t> status_ns;  // daemon.status latencies under the flood
  int status_timeouts = 0;
  std::vector<int64_t> ack_ns;  // control request -> answer
  uint64_t acks = 0, errors = 0, refused_connections = 0;
  double seconds = 0;
  std::string note;
  std::string target, method;  // what was flooded, for the summary
};
FloodResult g_flood;
bool g_flood_ran = false;

constexpr int kFloodConnections = 200, kFloodInflight = 64;

// One flooder thread drives `fds` with poll(): each connection always has kFloodInflight
// requests written and unanswered; every answer read is replaced by a new request.
void Flood(std::vector<int> fds, int first_conn, const std::string& signal, std::atomic<bool>* stop,
           FloodResult* out, std::mutex* out_mu) {
  using Clock = std::chrono::steady_clock;
  struct Conn {
    int fd = -1;
    uint64_t next_id = 1;
    std::unordered_map<uint64_t, Clock::time_point> sent;
    std::string in;
    bool dead = false;
  };
  std::vector<Conn> conns;
  for (int fd : fds) {
    conns.emplace_back();
    conns.back().fd = fd;
  }
  std::vector<int64_t> ack_ns;
  uint64_t acks = 0, errors = 0;
  auto send = [&](Conn& c, int n) {
    std::string out;
    for (int k = 0; k < n; ++k) {
      uint64_t id = c.next_id++;
      const std::string rid =
          "flood-" + std::to_string(first_conn + (&c - conns.data())) + "-" + std::to_string(id);
      out += "{\"jsonrpc\":\"2.0\",\"id\":" + std::to_string(id) +
             (signal == "cell.pause"
                  ? std::string(",\"method\":\"cell.pause\",\"params\":{\"reason\":\"flood\",")
                  : ",\"method\":\"human.signal\",\"params\":{\"name\":\"" + signal + "\",") +
             "\"request_id\":\"" + rid + "\"}}\n";
      c.sent[id] = Clock::now();
    }
    size_t off = 0;
    while (off < out.size()) {
      ssize_t w = ::send(c.fd, out.data() + off, out.size() - off, MSG_NOSIGNAL);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        c.dead = true;
        return;
      }
      off += static_cast<size_t>(w);
    }
  };
  for (Conn& c : conns) send(c, kFloodInflight);
  std::vector<pollfd> pfds(conns.size());
  char buf[1 << 16];
  while (!stop->load()) {
    for (size_t i = 0; i < conns.size(); ++i) {
      pfds[i] = pollfd{conns[i].dead ? -1 : conns[i].fd, POLLIN, 0};
    }
    if (::poll(pfds.data(), pfds.size(), 50) <= 0) continue;
    for (size_t i = 0; i < conns.size(); ++i) {
      if (!(pfds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Conn& c = conns[i];
      ssize_t n = ::recv(c.fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (n <= 0) {
        if (n == 0 || (errno != EAGAIN && errno != EINTR)) c.dead = true;
        continue;
      }
      c.in.append(buf, static_cast<size_t>(n));
      int answered = 0;
      size_t start = 0, nl;
      auto now = Clock::now();
      while ((nl = c.in.find('\n', start)) != std::string::npos) {
        std::string_view line(c.in.data() + start, nl - start);
        start = nl + 1;
        // {"jsonrpc":"2.0","id":N,...
        size_t p = line.find("\"id\":");
        if (p == std::string_view::npos) continue;
        uint64_t id = std::strtoull(line.data() + p + 5, nullptr, 10);
        auto it = c.sent.find(id);
        if (it == c.sent.end()) continue;
        ack_ns.push_back(
            std::chrono::duration_cast<std::chrono::nanoseconds>(now - it->second).count());
        c.sent.erase(it);
        if (line.find("\"error\"") != std::string_view::npos) {
          ++errors;
        } else {
          ++acks;
        }
        ++answered;
      }
      c.in.erase(0, start);
      if (answered > 0) send(c, answered);
    }
  }
  std::lock_guard lock(*out_mu);
  out->ack_ns.insert(out->ack_ns.end(), ack_ns.begin(), ack_ns.end());
  out->acks += acks;
  out->errors += errors;
  for (Conn& c : conns) ::close(c.fd);
}

// The row: flood for 1 s to reach the steady state, then measure daemon.status back to back
// for the benchmark's min time while the flood goes on.
void BM_StatusUnderControlFlood(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const char* ext = std::getenv("HRC_API_BENCH_FLOOD_SOCKET");
  const std::string path = ext && *ext ? ext : g_env->hrcd_socket;
  const char* sig = std::getenv("HRC_API_BENCH_SIGNAL");
  const char* method = std::getenv("HRC_API_BENCH_FLOOD_METHOD");
  const std::string signal = method && std::string(method) == "cell.pause" ? "cell.pause"
                             : sig && *sig                                 ? sig
                                                                           : "task_done";
  FloodResult res;
  res.target = ext && *ext ? "hrcd at " + path : "in-process server, core-like fake backend";
  res.method = signal == "cell.pause" ? "cell.pause" : "human.signal " + signal;
  std::mutex res_mu;
  for (auto _ : state) {
    std::vector<int> fds;
    for (int i = 0; i < kFloodConnections; ++i) {
      auto s = LineSocket::Connect(path);
      if (!s.ok()) {
        state.SkipWithError(s.status().ToString().c_str());
        return;
      }
      int fd = ::dup((*s)->fd());                                // the LineSocket closes its own fd
      ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);  // Flood() writes blocking
      fds.push_back(fd);
    }
    auto probe = hrc::rpc::Client::Connect(path);
    if (!probe.ok()) {
      state.SkipWithError(probe.status().ToString().c_str());
      return;
    }
    (*probe)->socket().SetTimeout(std::chrono::milliseconds(10000));
    std::atomic<bool> stop{false};
    std::vector<std::thread> flooders;
    constexpr int kFlooders = 4;
    for (int t = 0; t < kFlooders; ++t) {
      std::vector<int> mine;
      for (int i = t; i < kFloodConnections; i += kFlooders) mine.push_back(fds[i]);
      flooders.emplace_back(Flood, std::move(mine), t * 1000, signal, &stop, &res, &res_mu);
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const auto t0 = Clock::now();
    const auto until = t0 + std::chrono::seconds(5);
    const std::string req = "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"daemon.status\"}\n";
    while (Clock::now() < until) {
      auto a = Clock::now();
      auto line = (*probe)->CallRaw(req.substr(0, req.size() - 1));
      auto b = Clock::now();
      if (!line.ok()) {
        if (line.status().code() == hrc::Code::kDeadlineExceeded) {
          ++res.status_timeouts;
          // The late answer would be taken for the next one's: start a fresh connection.
          probe = hrc::rpc::Client::Connect(path);
          if (!probe.ok()) break;
          (*probe)->socket().SetTimeout(std::chrono::milliseconds(10000));
          continue;
        }
        res.note = line.status().ToString();
        break;
      }
      if (line->find("\"result\"") == std::string::npos) {
        res.note = "bad status answer: " + line->substr(0, 200);
        break;
      }
      res.status_ns.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
      // A person polling status: 20 per second, not a second flood.
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    res.seconds = std::chrono::duration<double>(Clock::now() - t0).count() + 1.0;
    stop = true;
    for (auto& t : flooders) t.join();
  }
  state.counters["status_p99_ms"] = Percentile(res.status_ns, 0.99) / 1000.0;
  state.counters["acks/s"] = res.acks / std::max(res.seconds, 1e-9);
  g_flood = std::move(res);
  g_flood_ran = true;
}

// ---- parsing cost (issue 9, defect 4: duplicate keys are refused while parsing) ----

// The server's whole parse of one request line (rpc::ParseMessage: depth pre-scan, the
// duplicate-refusing SAX build, envelope and params checks) against the plain
// nlohmann::json::parse of the same bytes, which is all the parser did before it refused
// duplicate keys (plus the same checks); the ratio bounds what refusing them costs.
const char* kParseLines[] = {
    R"({"jsonrpc":"2.0","id":1,"method":"daemon.status"})",
    R"({"jsonrpc":"2.0","id":17,"method":"human.signal","params":{"name":"task_done",)"
    R"("args":{"leg":2,"pose":[0.41,0.2,0.75],"by":"worker"},"request_id":"op-1234-5678"}})",
};

void BM_Parse(benchmark::State& state, bool full, int which) {
  const std::string_view line = kParseLines[which];
  hrc::rpc::ParseLimits limits;
  for (auto _ : state) {
    if (full) {
      hrc::rpc::ParsedMessage m = hrc::rpc::ParseMessage(line, limits);
      benchmark::DoNotOptimize(m);
    } else {
      json j = json::parse(line.begin(), line.end());
      benchmark::DoNotOptimize(j);
    }
  }
}
std::map<std::string, double> g_parse_ns;  // run name -> ns per parse

// Captures req/s per run for the summary.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_name.function_name.rfind("parse/", 0) == 0 && !r.error_occurred) {
        std::lock_guard lock(g_mu);
        g_parse_ns[r.run_name.function_name] = r.GetAdjustedRealTime();
      }
      auto it = r.counters.find("req/s");
      if (it == r.counters.end() || r.error_occurred) continue;
      std::string n = r.run_name.function_name + " x" + std::to_string(r.threads);
      std::lock_guard lock(g_mu);
      g_rps[n] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  Env env;
  g_env = &env;
  char tmpl[] = "/tmp/hrc-api-bench-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) {
    std::perror("mkdtemp");
    return 2;
  }
  env.dir = tmpl;
  env.hrcd_socket = env.dir + "/hrcd.sock";
  hrc::rpc::ServerOptions o;
  o.path = env.hrcd_socket;
  // Socket threads of the server: hrcd's default (2) unless HRC_API_BENCH_THREADS says.
  if (const char* t = std::getenv("HRC_API_BENCH_THREADS")) o.threads = std::atoi(t);
  std::printf("server threads: %d\n", o.threads);
  auto server = hrc::rpc::Server::Start(o, &env.backend);
  if (!server.ok()) {
    std::fprintf(stderr, "api_bench: %s\n", server.status().ToString().c_str());
    return 2;
  }
  env.server = std::move(*server);
  // Sizes of the two result payloads, so Redis serves values of the same size.
  {
    auto c = hrc::rpc::Client::Connect(env.hrcd_socket);
    auto st = (*c)->Call("daemon.status");
    env.status_bytes = hrc::rpc::DumpJson(*st).size();
    env.state_bytes = env.backend.state_bytes();
  }
  std::printf("state.get result: %zu bytes; daemon.status result: %zu bytes\n", env.state_bytes,
              env.status_bytes);
  if (!StartRedis(&env)) {
    std::printf("Redis baseline skipped: %s\n", env.redis_missing.c_str());
    StopRedis(&env);
  }

  for (const char* method : {"daemon.status", "state.get"}) {
    for (int threads : {1, 16}) {
      for (Target t : {Target::kHrcd, Target::kRedis}) {
        std::string name = std::string(t == Target::kHrcd ? "hrcd/" : "redis/") + method;
        benchmark::RegisterBenchmark(name.c_str(), BM_Request, t, std::string(method))
            ->Threads(threads)
            ->UseRealTime()
            ->MinTime(1.0);
      }
    }
  }
  for (int which : {0, 1}) {
    const std::string w = which == 0 ? "daemon.status" : "human.signal";
    benchmark::RegisterBenchmark(("parse/json::parse/" + w).c_str(), BM_Parse, false, which);
    benchmark::RegisterBenchmark(("parse/ParseMessage/" + w).c_str(), BM_Parse, true, which);
  }
  benchmark::RegisterBenchmark("hrcd/daemon.status_under_control_flood", BM_StatusUnderControlFlood)
      ->Iterations(1)
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  std::printf("\n%-28s %12s %10s %10s   %-8s\n", "summary", "req/s", "p50 us", "p99 us",
              "hrcd/redis req/s");
  for (const char* method : {"daemon.status", "state.get"}) {
    for (int threads : {1, 16}) {
      std::string suffix = " x" + std::to_string(threads);
      double h = g_rps[std::string("hrcd/") + method + suffix];
      double r = g_rps[std::string("redis/") + method + suffix];
      for (const char* who : {"hrcd ", "redis "}) {
        std::string key = std::string(who) + method + suffix;
        double rps = std::string(who) == "hrcd " ? h : r;
        std::printf("%-28s %12.0f %10.1f %10.1f", key.c_str(), rps, Percentile(g_lat[key], 0.50),
                    Percentile(g_lat[key], 0.99));
        if (std::string(who) == "hrcd " && r > 0) std::printf("   %.2f (goal >= 0.5)", h / r);
        std::printf("\n");
      }
    }
  }
  for (const char* w : {"daemon.status", "human.signal"}) {
    double base = g_parse_ns[std::string("parse/json::parse/") + w];
    double ours = g_parse_ns[std::string("parse/ParseMessage/") + w];
    if (base > 0 && ours > 0) {
      std::printf("parse %-22s json::parse %7.0f ns, ParseMessage %7.0f ns: %.2fx\n", w, base, ours,
                  ours / base);
    }
  }
  if (g_flood_ran) {
    const FloodResult& f = g_flood;
    double quiet_p99 = Percentile(g_lat["hrcd daemon.status x1"], 0.99);
    double p99 = Percentile(f.status_ns, 0.99);
    std::printf(
        "\ncontrol flood (%s): %d connections x %d %s in flight, %.1f s: %llu acks "
        "(%.0f/s), %llu errors, ack p50 %.1f ms p99 %.1f ms\n",
        f.target.c_str(), kFloodConnections, kFloodInflight, f.method.c_str(), f.seconds,
        static_cast<unsigned long long>(f.acks), f.acks / std::max(f.seconds, 1e-9),
        static_cast<unsigned long long>(f.errors), Percentile(f.ack_ns, 0.50) / 1000.0,
        Percentile(f.ack_ns, 0.99) / 1000.0);
    std::printf(
        "%-28s %12zu %10.1f %10.1f   p99 %.1f ms (goal <= 50 ms: %s), max %.1f ms, %d timed "
        "out (10 s); quiet p99 %.1f us\n",
        "hrcd daemon.status flood", f.status_ns.size(), Percentile(f.status_ns, 0.50), p99,
        p99 / 1000.0, p99 <= 50000.0 && f.status_timeouts == 0 ? "met" : "NOT met",
        Percentile(f.status_ns, 1.0) / 1000.0, f.status_timeouts, quiet_p99);
    if (!f.note.empty()) std::printf("  note: %s\n", f.note.c_str());
  }
  env.server->Stop();
  StopRedis(&env);
  std::filesystem::remove_all(env.dir);
  return 0;
}
