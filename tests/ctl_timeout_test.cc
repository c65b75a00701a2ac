// tests/ctl_timeout_test.cc — hrcctl never waits without a timeout (issue 9, defect 14;
// docs/protocol.md "hrcctl"). The built hrcctl is run against fake daemons on a Unix socket
// in a temporary directory: one that accepts and never answers (`status --timeout 0.5` must
// exit 3 naming the socket and --timeout), and one that answers events.subscribe and then
// nothing at all (`events --follow --timeout 0.3` must notice, ask daemon.status, get no
// answer and exit 3). Each hrcctl run is wrapped in timeout(1) at 30 s, so the old
// behaviour (waiting for ever) fails the test with exit 124 instead of hanging it.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/e2e_util.h"

namespace {
namespace fs = std::filesystem;

struct CtlRun {
  int rc = -1;
  std::string err;
};

class CtlTimeoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = hrc::e2e::Env("HRC_BINARY_DIR");
    if (bin_.empty()) GTEST_SKIP() << "run through ctest (HRC_BINARY_DIR)";
    char tmpl[] = "/tmp/hrc-ctl-timeout-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    sock_ = (dir_ / "s.sock").string();
    listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, sock_.c_str(), sizeof(addr.sun_path) - 1);
    ASSERT_EQ(::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    ASSERT_EQ(::listen(listen_fd_, 16), 0);
  }
  void TearDown() override {
    if (listen_fd_ >= 0) ::close(listen_fd_);
    if (server_.joinable()) server_.join();
    fs::remove_all(dir_);
  }
  CtlRun Ctl(const std::string& args) {
    const fs::path err = dir_ / "ctl.err";
    const std::string cmd = "timeout 30 " + (fs::path(bin_) / "daemon/ctl/hrcctl").string() +
                            " " + args + " --socket " + sock_ + " >/dev/null 2>" + err.string();
    const int st = std::system(cmd.c_str());
    CtlRun r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.err = hrc::e2e::Slurp(err);
    return r;
  }

  std::string bin_, sock_;
  fs::path dir_;
  int listen_fd_ = -1;
  std::thread server_;
};

// Connected (the listen queue takes it) but never answered.
TEST_F(CtlTimeoutTest, ARequestThatIsNeverAnsweredEndsWithExitThree) {
  CtlRun r = Ctl("status --timeout 0.5");
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_NE(r.err.find("no answer from hrcd at " + sock_ + " within 500 ms"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--timeout"), std::string::npos) << r.err;
}

// `events --follow` may wait for events for ever, but not on a daemon that stopped answering.
TEST_F(CtlTimeoutTest, FollowNoticesADaemonThatStoppedAnswering) {
  std::atomic<int> requests{0};
  server_ = std::thread([&] {
    int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) return;
    std::string in;
    char buf[4096];
    bool answered = false;
    for (;;) {
      ssize_t n = ::read(fd, buf, sizeof(buf));
      if (n <= 0) break;
      in.append(buf, static_cast<size_t>(n));
      size_t nl;
      while ((nl = in.find('\n')) != std::string::npos) {
        auto req = nlohmann::json::parse(in.substr(0, nl), nullptr, false);
        in.erase(0, nl + 1);
        ++requests;
        if (!answered && !req.is_discarded() && req.value("method", "") == "events.subscribe") {
          // Subscribed; from now on this "daemon" is hung: it reads and never answers.
          std::string line = R"({"jsonrpc":"2.0","id":)" + req["id"].dump() +
                             R"(,"result":{"subscription":1,"after_seq":0,"from":1}})" + "\n";
          (void)!::write(fd, line.data(), line.size());
          answered = true;
        }
      }
    }
    ::close(fd);
  });
  CtlRun r = Ctl("events --follow --timeout 0.3");
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_NE(r.err.find("no answer from hrcd"), std::string::npos) << r.err;
  EXPECT_EQ(requests.load(), 2) << "expected the subscribe and one daemon.status probe";
}

}  // namespace
