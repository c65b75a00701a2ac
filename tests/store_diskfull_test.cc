// tests/store_diskfull_test.cc — issue 9, defect 7: hrcd on a full disk keeps serving.
//
// The data directory is a small tmpfs (mounted here, so the test needs root; it skips
// with a message otherwise) that holds the first 64 MiB segment and no second one. Large
// human signals fill the segment until the roll to the next one fails with ENOSPC. Then,
// as docs/log-format.md ("Writing and durability") and docs/protocol.md say:
//  - the request in flight gets JSON-RPC error -32003 saying the disk is full (it used to
//    see the connection close: hrcd exited 1);
//  - hrcd keeps running and serves daemon.status (degraded "read-only: disk full: ..."),
//    state.get and events.range; every further control request gets -32003;
//  - SIGTERM stops it with exit 0, and every acknowledged seq is in the log, which verifies.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "store/store.h"
#include "tests/e2e_util.h"

namespace hrc {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// One JSON-RPC connection: a request line out, a reply line back.
class Conn {
 public:
  explicit Conn(const fs::path& sock) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, sock.c_str(), sizeof a.sun_path - 1);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~Conn() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }

  // The reply, or a json string saying what went wrong (closed connection, bad JSON).
  json Call(const std::string& method, const json& params) {
    json req = {{"jsonrpc", "2.0"}, {"id", ++id_}, {"method", method}, {"params", params}};
    std::string line = req.dump() + "\n";
    for (size_t off = 0; off < line.size();) {
      ssize_t n = ::send(fd_, line.data() + off, line.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return "send failed: " + std::string(std::strerror(errno));
      off += static_cast<size_t>(n);
    }
    for (;;) {
      size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string reply = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        json j = json::parse(reply, nullptr, false);
        return j.is_discarded() ? json("not JSON: " + reply.substr(0, 200)) : j;
      }
      char tmp[65536];
      ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
      if (n <= 0) return "connection closed before a reply";
      buf_.append(tmp, static_cast<size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  int id_ = 0;
  std::string buf_;
};

class DiskFull : public ::testing::Test {
 protected:
  void SetUp() override {
    src_ = e2e::Env("HRC_SOURCE_DIR");
    bin_ = e2e::Env("HRC_BINARY_DIR");
    if (src_.empty() || bin_.empty()) GTEST_SKIP() << "run through ctest";
    if (::geteuid() != 0) {
      GTEST_SKIP() << "needs root to mount a small tmpfs for the data directory "
                      "(issue 9, defect 7); not run";
    }
    dir_ = e2e::TestDir("hrcd_diskfull");
    data_ = dir_ / "data";
    fs::create_directories(data_);
    // 64 MiB for the first segment and 1 MiB for the rest (LOCK, NEWEST): no room for a
    // second segment.
    if (::mount("tmpfs", data_.c_str(), "tmpfs", 0, "size=65m,mode=0700") != 0) {
      const int e = errno;
      GTEST_SKIP() << "cannot mount a tmpfs at " << data_ << ": " << std::strerror(e)
                   << " (a container without CAP_SYS_ADMIN?); not run";
    }
    mounted_ = true;
    fs::create_directories(dir_ / "plugins");  // none: the cell has no world and no actions
    std::ofstream(dir_ / "model.yaml") << "version: 1\n"
                                          "model: diskfull\n"
                                          "inputs:\n"
                                          "  go: {kind: human_signal}\n"
                                          "  stop: {kind: human_signal}\n"
                                          "initial: idle\n"
                                          "states:\n"
                                          "  - id: idle\n"
                                          "    transitions:\n"
                                          "      - {on: go, target: idle}\n"
                                          "      - {on: stop, target: done}\n"
                                          "  - id: done\n"
                                          "    final: true\n";
    std::ofstream(dir_ / "cell.yaml") << "name: diskfull\nmodel: model.yaml\n";
    e2e::WriteHrcdYaml(dir_, {data_,
                              {dir_ / "plugins"},
                              dir_ / "cell.yaml",
                              "warn",
                              "snapshot: {every_events: 0, every_seconds: 0}\n"});
  }
  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (mounted_) ::umount2(data_.c_str(), MNT_DETACH);
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  std::string Log() { return e2e::Slurp(dir_ / "hrcd.log"); }

  std::string src_, bin_;
  fs::path dir_, data_;
  bool mounted_ = false;
  pid_t pid_ = 0;
};

TEST_F(DiskFull, SegmentRollOnAFullDiskIsReadOnlyNotACrash) {
  pid_ = e2e::SpawnHrcd(bin_, dir_);
  ASSERT_GT(pid_, 0);
  for (int i = 0; i < 1000 && !e2e::Connectable(dir_ / "s.sock"); ++i) {
    ASSERT_EQ(e2e::WaitExit(pid_, 10), -1) << "hrcd exited at start:\n" << Log();
  }
  Conn c(dir_ / "s.sock");
  ASSERT_TRUE(c.ok()) << Log();

  // ~900 KB signals: about 72 fill the 64 MiB segment; the next one needs a new segment.
  const std::string pad(900 * 1000, 'x');
  uint64_t last_acked = 0;
  int acked = 0;
  json refused;
  for (int i = 0; i < 200; ++i) {
    json r = c.Call(
        "human.signal",
        {{"name", "go"}, {"args", {{"pad", pad}}}, {"request_id", "fill-" + std::to_string(i)}});
    ASSERT_TRUE(r.is_object()) << "request " << i << ": " << r << "\n" << Log();
    if (r.contains("error")) {
      refused = r;
      break;
    }
    last_acked = r["result"].value("seq", uint64_t{0});
    ++acked;
  }
  ASSERT_TRUE(refused.is_object()) << "the disk never filled; " << acked << " acked";
  EXPECT_GT(acked, 50);
  EXPECT_EQ(refused["error"].value("code", 0), -32003) << refused;
  const std::string msg = refused["error"].value("message", "");
  EXPECT_NE(msg.find("disk is full"), std::string::npos) << msg;
  EXPECT_NE(msg.find("appends are refused"), std::string::npos) << msg;

  // Still running, reads served, degraded says so, controls refused.
  EXPECT_EQ(e2e::WaitExit(pid_, 200), -1) << "hrcd exited:\n" << Log();
  json st = c.Call("daemon.status", json::object());
  ASSERT_TRUE(st.contains("result")) << st;
  const std::string degraded = st["result"].value("degraded", "");
  EXPECT_EQ(degraded.rfind("read-only: disk full: ", 0), 0u) << st["result"]["degraded"];
  EXPECT_GE(st["result"].value("durable_seq", uint64_t{0}), last_acked) << st;
  json state = c.Call("state.get", json::object());
  EXPECT_TRUE(state.contains("result")) << state;
  json ev = c.Call("events.range", {{"from", last_acked}, {"to", last_acked}});
  ASSERT_TRUE(ev.contains("result")) << ev;
  ASSERT_EQ(ev["result"]["events"].size(), 1u) << ev;
  EXPECT_EQ(ev["result"]["events"][0].value("seq", uint64_t{0}), last_acked);
  for (const char* m : {"human.signal", "cell.pause"}) {
    json p = std::string(m) == "human.signal" ? json{{"name", "go"}} : json::object();
    json r = c.Call(m, p);
    ASSERT_TRUE(r.contains("error")) << m << ": " << r;
    EXPECT_EQ(r["error"].value("code", 0), -32003) << m << ": " << r;
  }
  Conn other(dir_ / "s.sock");  // a new client gets in too
  ASSERT_TRUE(other.ok());
  EXPECT_TRUE(other.Call("daemon.status", json::object()).contains("result"));

  kill(pid_, SIGTERM);
  const int rc = e2e::WaitExit(pid_, 20000);
  EXPECT_EQ(rc, 0) << Log();
  if (rc >= 0) pid_ = 0;
  auto v = store::Verify(data_.string());
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_TRUE(v->ok()) << (v->problems.empty() ? "" : v->problems[0].what);
  EXPECT_GE(v->last_seq, last_acked) << "an acknowledged record is missing";
}

}  // namespace
}  // namespace hrc
