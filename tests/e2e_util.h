// tests/e2e_util.h — what the end-to-end scenarios of tests/ share: the environment the
// hrc_test() harness sets, whole-file reads, starting hrcd (or any program) with its
// output appended to a log, waiting for it, and asking whether a Unix socket accepts.
// Header-only, test code only.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace hrc::e2e {

// $NAME, or "" (HRC_SOURCE_DIR / HRC_BINARY_DIR come from cmake/hrc.cmake's hrc_test).
inline std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

// The whole file, or "" when it cannot be read.
inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Starts args[0] with args, stdout and stderr appended to `log`. The pid, or -1.
inline pid_t SpawnLogged(std::vector<std::string> args, const std::filesystem::path& log) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string l = log.string();
  posix_spawn_file_actions_addopen(&fa, 1, l.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Waits for `pid` to exit: its exit status (128 + signal when killed), or -1 after
// timeout_ms (the process is left running).
inline int WaitExit(pid_t pid, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) {
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

// Whether a server accepts connections on the Unix socket `path` (a connect, not the
// file's existence: kill -9 leaves a stale file behind).
inline bool Connectable(const std::filesystem::path& path) {
  const std::string p = path.string();
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (p.size() >= sizeof a.sun_path) return false;
  std::memcpy(a.sun_path, p.c_str(), p.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

// A fresh directory for the running test: /tmp/<prefix>_<pid>_<test name> ('/' of
// parameterised names made '_'). Per process and test, so a failed test's directory
// survives the next test's SetUp.
inline std::filesystem::path TestDir(const std::string& prefix) {
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  auto dir = std::filesystem::temp_directory_path() /
             (prefix + "_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Runs the built hrcctl (under HRC_BINARY_DIR `bin`) with `args` (already shell-safe:
// temp paths and fixed words), stdout and stderr together into `out_file`; its exit code
// (-1 if it did not exit), the output in *out when given.
inline int RunHrcctl(const std::string& bin, const std::string& args,
                     const std::filesystem::path& out_file, std::string* out) {
  const std::string cmd = (std::filesystem::path(bin) / "daemon/ctl/hrcctl").string() + " " +
                          args + " > " + out_file.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (out) *out = Slurp(out_file);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace hrc::e2e
