// tests/core_hardening_test.cc — issue 9, defects 1, 2, 3, 9 and 13 of the core: a real
// Core (in process, no socket) on a tiny model with no plugins, and the real hrcd where the
// socket or the process exit is what is checked.
//
//  1  an input too big for the log once encoded is refused where it is accepted (a socket
//     client gets -32602 naming the size and the limit, a plugin's proposal or result a
//     discard record, a result also a failure action_result), and the core goes on;
//  2  a restart from the checkpoint resumes exactly as one that reads the whole log;
//  3  a request_id reused for another request is refused (-32602) before and after a
//     restart and after more than dedup_entries other requests, and a retry of the same
//     request still gets the first answer;
//  9  state.at seq 0 is the initial state;
// 13  hrcd refusing a plugin of another ABI major exits 3 and creates no data dir.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "store/store.h"
#include "tests/e2e_util.h"

namespace {
namespace fs = std::filesystem;
namespace core = hrc::core;
namespace rpc = hrc::rpc;
using hrc::e2e::Env;
using hrc::e2e::Slurp;
using nlohmann::json;

constexpr const char* kTinyModel = R"(version: 1
model: tiny
inputs:
  go: {kind: human_signal}
  stop: {kind: human_signal}
  finish: {kind: human_signal}
initial: idle
states:
  - id: idle
    transitions:
      - {on: go, target: busy}
      - {on: finish, target: done}
  - id: busy
    transitions:
      - {on: stop, target: idle}
      - {on: finish, target: done}
  - {id: done, final: true}
)";

// A human.signal args object that is under 1 MiB as sent but above it once encoded: 200,000
// numbers written "1e15" (4 bytes) that nlohmann prints as 1000000000000000.0 (18 bytes).
json HugeArgs() {
  json v = json::array();
  for (int i = 0; i < 200000; ++i) v.push_back(1e15);
  return {{"v", v}};
}

std::string HugeSignalLine(const std::string& request_id) {
  std::string nums;
  nums.reserve(1000000);
  for (int i = 0; i < 200000; ++i) nums += i ? ",1e15" : "1e15";
  return R"({"jsonrpc":"2.0","id":7,"method":"human.signal","params":{"name":"go","request_id":")" +
         request_id + R"(","args":{"v":[)" + nums + "]}}}";
}

// Every record of the log in `dir` (read-only open; the daemon may be running).
std::vector<hrc::store::Record> ReadLog(const fs::path& dir) {
  hrc::store::Options o;
  o.dir = dir.string();
  o.read_only = true;
  std::vector<hrc::store::Record> v;
  auto st = hrc::store::Store::Open(o);
  if (!st.ok()) return v;
  auto rd = (*st)->ReadFrom(1);
  if (!rd.ok()) return v;
  hrc::store::Record r;
  while (true) {
    auto more = (*rd)->Next(&r);
    if (!more.ok() || !*more) break;
    v.push_back(r);
  }
  return v;
}

class CoreHardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = hrc::e2e::TestDir("hrc_core_hard");
    data_ = dir_ / "data";
    fs::create_directories(dir_ / "plugins");  // an empty plugin directory
    std::ofstream(dir_ / "tiny.yaml") << kTinyModel;
    std::ofstream(dir_ / "cell.yaml") << "name: tiny\nmodel: tiny.yaml\n";
    WriteConfig("none");
  }
  void TearDown() override {
    (void)StopCore();
    if (!HasFailure()) fs::remove_all(dir_);
  }

  void WriteConfig(const std::string& durability) {
    hrc::e2e::WriteHrcdYaml(dir_, {data_,
                                   {dir_ / "plugins"},
                                   dir_ / "cell.yaml",
                                   "warn",
                                   "durability: " + durability + "\n"});
  }

  // Opens the core on data_ and runs its loop on a thread.
  void StartCore() {
    core::Overrides o;
    o.config_file = (dir_ / "hrcd.yaml").string();
    auto cfg = core::LoadConfig(o);
    ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
    core::CoreOptions co;
    co.serve = false;
    auto c = core::Core::Open(*cfg, co);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    core_ = std::move(*c);
    run_done_ = std::make_shared<std::promise<hrc::Status>>();
    run_result_ = run_done_->get_future();
    loop_ = std::thread([c = core_.get(), p = run_done_] { p->set_value(c->Run()); });
  }
  // Stops the loop; its status.
  hrc::Status StopCore() {
    if (!core_) return hrc::Status::Ok();
    core_->Stop();
    loop_.join();
    hrc::Status st = run_result_.get();
    core_.reset();
    return st;
  }
  // Whether Run() is still running (it never returns on its own while healthy).
  bool LoopRunning() {
    return run_result_.wait_for(std::chrono::seconds(0)) != std::future_status::ready;
  }

  // One control request, answered synchronously. The wait is only a guard against a core
  // that never answers (the old behaviour of defect 1: Run returned, the answer was lost).
  hrc::Result<rpc::ControlReply> Control(rpc::Method m, json params,
                                         std::optional<std::string> request_id = {}) {
    auto p = std::make_shared<std::promise<hrc::Result<rpc::ControlReply>>>();
    auto f = p->get_future();
    rpc::ControlRequest req;
    req.method = m;
    req.params = std::move(params);
    req.request_id = std::move(request_id);
    req.peer.uid = getuid();
    core_->Control(std::move(req), [p](hrc::Result<rpc::ControlReply> r) { p->set_value(r); });
    if (f.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
      return hrc::Status(hrc::Code::kDeadlineExceeded, "the core never answered");
    }
    return f.get();
  }
  hrc::Result<rpc::ControlReply> Signal(const std::string& name,
                                        std::optional<std::string> rid = {}) {
    return Control(rpc::Method::kHumanSignal, {{"name", name}, {"args", json::object()}}, rid);
  }
  uint64_t Durable() { return (*core_->Status())["durable_seq"].get<uint64_t>(); }
  // Waits until the core has folded everything queued (a control request is answered only
  // after every earlier item of its batch is durable): a signal nobody takes is the probe.
  void Settle() { ASSERT_TRUE(Signal("stop").ok()); }

  fs::path dir_, data_;
  std::unique_ptr<core::Core> core_;
  std::shared_ptr<std::promise<hrc::Status>> run_done_;
  std::future<hrc::Status> run_result_;
  std::thread loop_;
};

// Defect 1 (socket side, in process): refused with the encoded size and the limit, nothing
// appended, and the core goes on (the old core returned from Run with invalid_argument).
TEST_F(CoreHardeningTest, OversizedSignalIsRefusedAndTheCoreGoesOn) {
  ASSERT_NO_FATAL_FAILURE(StartCore());
  const uint64_t before = Durable();
  auto r = Control(rpc::Method::kHumanSignal, {{"name", "go"}, {"args", HugeArgs()}}, "big-1");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), hrc::Code::kInvalidArgument) << r.status().ToString();
  EXPECT_NE(r.status().message().find("1048576"), std::string::npos) << r.status().ToString();
  EXPECT_NE(r.status().message().find("nothing was appended"), std::string::npos)
      << r.status().ToString();
  EXPECT_EQ(Durable(), before);
  EXPECT_TRUE(LoopRunning());
  auto ok = Signal("go", "small-1");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->outcome, rpc::ControlReply::Outcome::kAccepted);
  EXPECT_TRUE(LoopRunning());
  EXPECT_TRUE(StopCore().ok());
}

// Defect 1 (plugin side): a proposal too big is a discard record with the sizes; a result
// too big ends its request as a failure action_result, with a discard record beside it.
TEST_F(CoreHardeningTest, OversizedProposalAndResultAreRecordedNotAppended) {
  ASSERT_NO_FATAL_FAILURE(StartCore());
  hrc::host::Proposal p;
  p.source = "some.plugin";
  p.event_type = "human_signal";
  p.payload = {{"name", "go"}, {"args", HugeArgs()}};
  core_->OnProposal(p);
  hrc::host::Completion c;
  c.request = {999, 0};
  c.source = "some.plugin";
  c.action = "perception.look";
  c.result = HugeArgs();
  core_->OnCompletion(c);
  ASSERT_NO_FATAL_FAILURE(Settle());
  EXPECT_TRUE(LoopRunning());
  ASSERT_TRUE(StopCore().ok());

  int refused = 0, failures = 0, signals = 0;
  for (const auto& r : ReadLog(data_)) {
    EXPECT_LE(r.payload.size(), 1u << 20) << "seq " << r.seq;
    json j = json::parse(r.payload);
    if (r.type == core::rt::kDiscard && j.value("kind", "") == "refused") {
      ++refused;
      EXPECT_GT(j["detail"].value("bytes", uint64_t{0}), uint64_t{1} << 20)
          << j.dump(1).substr(0, 500);
      EXPECT_EQ(j["detail"].value("limit", uint64_t{0}), uint64_t{1} << 20)
          << j.dump(1).substr(0, 500);
    }
    if (r.type == core::rt::kActionResult && j.value("request", "") == "999.0") {
      ++failures;
      EXPECT_EQ(j.value("outcome", ""), "failure") << r.payload.substr(0, 500);
      EXPECT_NE(j["result"].value("error", "").find("payload limit"), std::string::npos)
          << r.payload.substr(0, 500);
    }
    if (r.type == core::rt::kHumanSignal && j.value("source", "") == "some.plugin") ++signals;
  }
  EXPECT_EQ(refused, 2);
  EXPECT_EQ(failures, 1);
  EXPECT_EQ(signals, 0);
}

// Defect 3: one request_id, another method: -32602 naming the first use — at once, after a
// restart (from the checkpoint and from the whole log), and after 4,096+ other requests; the
// same request again still gets its first answer.
TEST_F(CoreHardeningTest, RequestIdReusedForAnotherRequestIsRefused) {
  ASSERT_NO_FATAL_FAILURE(StartCore());
  auto first = Signal("go", "X");
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const uint64_t seq = first->seq;
  auto expect_refused = [&](const char* when) {
    const uint64_t before = Durable();
    auto r = Control(rpc::Method::kCellPause, {{"reason", "test"}}, "X");
    ASSERT_FALSE(r.ok()) << when << ": answered seq " << r->seq;
    EXPECT_EQ(r.status().code(), hrc::Code::kInvalidArgument) << when;
    EXPECT_NE(r.status().message().find("human.signal at seq " + std::to_string(seq)),
              std::string::npos)
        << when << ": " << r.status().ToString();
    EXPECT_EQ(Durable(), before) << when;
    EXPECT_FALSE((*core_->Status()).value("paused", true)) << when;
    // A signal with other args is another request too.
    r = Control(rpc::Method::kHumanSignal, {{"name", "go"}, {"args", {{"k", 1}}}}, "X");
    EXPECT_FALSE(r.ok()) << when;
    // The same request again: the first answer, nothing appended.
    auto again = Signal("go", "X");
    ASSERT_TRUE(again.ok()) << when << ": " << again.status().ToString();
    EXPECT_EQ(again->seq, seq) << when;
    EXPECT_EQ(Durable(), before) << when;
  };
  expect_refused("at once");
  ASSERT_TRUE(StopCore().ok());
  ASSERT_NO_FATAL_FAILURE(StartCore());
  expect_refused("after a restart");
  for (int i = 0; i < 4200; ++i) {
    auto r = Signal(i % 2 ? "go" : "stop", "other-" + std::to_string(i));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
  }
  expect_refused("after 4,200 other requests");
  ASSERT_TRUE(StopCore().ok());
  ASSERT_NO_FATAL_FAILURE(StartCore());
  expect_refused("after 4,200 other requests and a restart");
  ASSERT_TRUE(StopCore().ok());
  // Without snapshots (so without the checkpoint): the whole log is read.
  fs::remove_all(data_ / "snap");
  ASSERT_NO_FATAL_FAILURE(StartCore());
  expect_refused("after a restart that reads the whole log");
}

// Defect 9: state.at 0 is the initial state (the old core answered null).
TEST_F(CoreHardeningTest, StateAtZeroIsTheInitialState) {
  ASSERT_NO_FATAL_FAILURE(StartCore());
  ASSERT_TRUE(Signal("go").ok());
  auto at0 = core_->StateAt(0);
  ASSERT_TRUE(at0.ok()) << at0.status().ToString();
  json j = json::parse(**at0);
  ASSERT_TRUE(j.is_object()) << **at0;
  EXPECT_EQ(j.value("seq", uint64_t{99}), 0u) << j;
  // Before the run start's step: nothing active, not started.
  EXPECT_EQ(j["state"]["active"], json::array()) << j;
  EXPECT_FALSE(j["state"].value("started", true)) << j;
  EXPECT_EQ(j.value("hash", "").size(), 64u) << j;
  auto at2 = core_->StateAt(2);  // after the start step
  ASSERT_TRUE(at2.ok());
  EXPECT_EQ(json::parse(**at2)["state"]["active"], json::array({"idle"}));
  auto now = core_->StateGet();
  ASSERT_TRUE(now.ok());
  EXPECT_EQ(json::parse(**now)["state"]["active"], json::array({"busy"}));
}

// Defect 2: a restart from the checkpoint resumes what one reading the whole log resumes
// (state, pause flag, counters, dedup), and the records the core appends next are the same.
TEST_F(CoreHardeningTest, CheckpointRestartEqualsWholeLogRestart) {
  ASSERT_NO_FATAL_FAILURE(StartCore());
  for (int i = 0; i < 50; ++i)
    ASSERT_TRUE(Signal(i % 2 ? "stop" : "go", "r" + std::to_string(i)).ok());
  ASSERT_TRUE(Control(rpc::Method::kCellPause, json::object(), "p").ok());
  ASSERT_TRUE(StopCore().ok());
  const fs::path copy = dir_ / "copy";
  fs::copy(data_, copy, fs::copy_options::recursive);
  ASSERT_FALSE(fs::is_empty(copy / "snap"));
  fs::remove_all(copy / "snap");

  auto resume = [&](const fs::path& d) {
    data_ = d;
    WriteConfig("none");
    StartCore();
    json s = *core_->Status();
    std::string state = **core_->StateGet();
    auto dup = Signal("go", "r10");  // remembered: the first answer
    auto fresh = Signal("go", "fresh");
    EXPECT_TRUE(StopCore().ok());
    return std::make_tuple(s.value("paused", false), state, dup.ok() ? dup->seq : 0,
                           fresh.ok() ? fresh->seq : 0);
  };
  const fs::path orig = data_;
  auto a = resume(orig);
  auto b = resume(copy);
  EXPECT_TRUE(std::get<0>(a));
  EXPECT_EQ(a, b);
  // The records appended after the restart are byte-equal but for wall time.
  auto la = ReadLog(orig), lb = ReadLog(copy);
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 0; i < la.size(); ++i) {
    json ja = core::CanonicalForDump(la[i].type, json::parse(la[i].payload));
    json jb = core::CanonicalForDump(lb[i].type, json::parse(lb[i].payload));
    EXPECT_EQ(ja, jb) << "seq " << la[i].seq;
  }
}

// ---- the real hrcd ----------------------------------------------------------------------

class HrcdHardeningTest : public CoreHardeningTest {
 protected:
  void SetUp() override {
    bin_ = Env("HRC_BINARY_DIR");
    if (bin_.empty()) GTEST_SKIP() << "run through ctest";
    CoreHardeningTest::SetUp();
    sock_ = (dir_ / "s.sock").string();
  }
  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    CoreHardeningTest::TearDown();
  }
  void StartDaemon() {
    pid_ = hrc::e2e::SpawnHrcd(bin_, dir_);
    ASSERT_GT(pid_, 0);
    for (int i = 0; i < 2000 && !hrc::e2e::Connectable(sock_); ++i) {
      ASSERT_EQ(hrc::e2e::WaitExit(pid_, 10), -1) << Slurp(dir_ / "hrcd.log");
    }
    ASSERT_TRUE(hrc::e2e::Connectable(sock_)) << Slurp(dir_ / "hrcd.log");
  }
  int StopDaemon() {
    kill(pid_, SIGTERM);
    const int rc = hrc::e2e::WaitExit(pid_, 60000);
    pid_ = 0;
    return rc;
  }
  // hrcctl ARGS --socket S --json: exit code, output in *out.
  int Ctl(const std::string& args, std::string* out) {
    return hrc::e2e::RunHrcctl(bin_, args + " --socket " + sock_ + " --json", dir_ / "ctl.out",
                               out);
  }
  // One request line on a fresh connection; the reply line ("" if the connection closed).
  std::string Raw(const std::string& line) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, sock_.c_str(), sock_.size() + 1);
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      return "";
    }
    std::string msg = line + "\n";
    for (size_t off = 0; off < msg.size();) {
      const ssize_t n = ::send(fd, msg.data() + off, msg.size() - off, MSG_NOSIGNAL);
      if (n <= 0) break;
      off += static_cast<size_t>(n);
    }
    std::string reply;
    char buf[4096];
    while (reply.find('\n') == std::string::npos) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      reply.append(buf, static_cast<size_t>(n));
    }
    ::close(fd);
    return reply;
  }

  std::string bin_, sock_;
  pid_t pid_ = 0;
};

// Defect 1 over the socket: the 1,000,114-byte line of the issue gets -32602 naming the
// encoded size and the limit; hrcd still answers daemon.status and takes a normal signal.
TEST_F(HrcdHardeningTest, OversizedSignalLineGetsAnErrorAndHrcdStaysUp) {
  WriteConfig("always");
  ASSERT_NO_FATAL_FAILURE(StartDaemon());
  const std::string line = HugeSignalLine("big");
  ASSERT_LT(line.size(), 1u << 20);
  json reply = json::parse(Raw(line), nullptr, false);
  ASSERT_TRUE(reply.is_object()) << Slurp(dir_ / "hrcd.log").substr(0, 4000);
  EXPECT_EQ(reply["error"].value("code", 0), -32602) << reply;
  const std::string msg = reply["error"].value("message", "");
  EXPECT_NE(msg.find("1048576"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nothing was appended"), std::string::npos) << msg;
  std::string out;
  EXPECT_EQ(Ctl("status", &out), 0) << out;
  EXPECT_EQ(Ctl("signal go --request-id small", &out), 0) << out;
  EXPECT_EQ(json::parse(out, nullptr, false).value("outcome", ""), "accepted") << out;
  EXPECT_EQ(StopDaemon(), 0) << Slurp(dir_ / "hrcd.log");
}

// Defect 3 over the socket: a signal with request_id X, restart, cell.pause with X: -32602
// (hrcctl exit 2) and the cell is not paused (the old daemon answered the signal's outcome).
TEST_F(HrcdHardeningTest, RequestIdReusedAfterRestartIsRefused) {
  WriteConfig("always");
  ASSERT_NO_FATAL_FAILURE(StartDaemon());
  std::string out;
  ASSERT_EQ(Ctl("signal go --request-id X", &out), 0) << out;
  const uint64_t seq = json::parse(out).value("seq", uint64_t{0});
  ASSERT_EQ(StopDaemon(), 0);
  ASSERT_NO_FATAL_FAILURE(StartDaemon());
  EXPECT_EQ(Ctl("pause --request-id X", &out), 2) << out;
  EXPECT_NE(out.find("already used for human.signal at seq " + std::to_string(seq)),
            std::string::npos)
      << out;
  ASSERT_EQ(Ctl("status", &out), 0) << out;
  EXPECT_FALSE(json::parse(out).value("paused", true)) << out;
  EXPECT_EQ(StopDaemon(), 0);
}

// Defect 13: a plugin of another ABI major is refused (exit 3, a message naming it) before
// anything is created: the data dir does not exist afterwards.
TEST_F(HrcdHardeningTest, RefusedPluginLeavesNoDataDir) {
#ifndef HRC_TP_ABI2
  GTEST_SKIP() << "the ABI 2 test plugin is not built (HRC_BUILD_TESTS off)";
#else
  const fs::path abi2 = HRC_TP_ABI2;
  fs::copy_file(abi2, dir_ / "plugins" / abi2.filename());
  ASSERT_FALSE(fs::exists(data_));
  pid_ = hrc::e2e::SpawnHrcd(bin_, dir_);
  ASSERT_GT(pid_, 0);
  const int rc = hrc::e2e::WaitExit(pid_, 60000);
  pid_ = 0;
  const std::string log = Slurp(dir_ / "hrcd.log");
  EXPECT_EQ(rc, 3) << log;
  EXPECT_NE(log.find("plugin ABI 2"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(data_)) << "a refused start left " << data_ << " behind\n" << log;
#endif
}

}  // namespace
