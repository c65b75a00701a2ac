// tests/e2e_util.h — what the end-to-end scenarios of tests/ share: the environment the
// hrc_test() harness sets, whole-file reads, starting hrcd (or any program) with its
// output appended to a log, waiting for it, asking whether a Unix socket accepts, an
// hrcd.yaml writer and a fixture for scenarios that run hrcd.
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

// The hrcd.yaml of a scenario (WriteHrcdYaml): the socket is always <dir>/s.sock.
struct HrcdYaml {
  HrcdYaml(std::filesystem::path data_dir, std::vector<std::filesystem::path> plugin_dir_list,
           std::filesystem::path cell_file, std::string level = "info", std::string more = "")
      : data(std::move(data_dir)),
        plugin_dirs(std::move(plugin_dir_list)),
        cell(std::move(cell_file)),
        log_level(std::move(level)),
        extra(std::move(more)) {}
  std::filesystem::path data;                      // data_dir
  std::vector<std::filesystem::path> plugin_dirs;  // plugin_dirs, in order
  std::filesystem::path cell;                      // cell
  std::string log_level;                           // log_level
  std::string extra;  // more top-level lines ("snapshot: {every_events: 7}\n"), each with '\n'
};

// Writes `y` to <dir>/hrcd.yaml.
inline void WriteHrcdYaml(const std::filesystem::path& dir, const HrcdYaml& y) {
  std::ofstream f(dir / "hrcd.yaml");
  f << "data_dir: " << y.data.string() << "\n"
    << "socket: {path: " << (dir / "s.sock").string() << "}\n"
    << "plugin_dirs: [";
  for (size_t i = 0; i < y.plugin_dirs.size(); ++i) {
    f << (i ? ", " : "") << y.plugin_dirs[i].string();
  }
  f << "]\n"
    << y.extra << "log_level: " << y.log_level << "\n"
    << "cell: " << y.cell.string() << "\n";
}

// Starts the built hrcd (under HRC_BINARY_DIR `bin`) on <dir>/hrcd.yaml with `extra`
// arguments, its output appended to <dir>/hrcd.log; the pid, or -1.
inline pid_t SpawnHrcd(const std::string& bin, const std::filesystem::path& dir,
                       const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {(std::filesystem::path(bin) / "daemon/core/hrcd").string(),
                                   "--config", (dir / "hrcd.yaml").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return SpawnLogged(args, dir / "hrcd.log");
}

// The fixture of a scenario that runs hrcd: the source and binary dirs from ctest (the
// test skips outside ctest), a fresh TestDir, and the daemon in pid_ killed at the end.
// The directory is removed unless the test failed.
class HrcdScenario : public ::testing::Test {
 protected:
  explicit HrcdScenario(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    src_ = Env("HRC_SOURCE_DIR");
    bin_ = Env("HRC_BINARY_DIR");
    if (src_.empty() || bin_.empty()) GTEST_SKIP() << "run through ctest";
    dir_ = TestDir(prefix_);
  }
  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (!dir_.empty() && !HasFailure()) std::filesystem::remove_all(dir_);
  }

  std::string src_, bin_;
  std::filesystem::path dir_;
  pid_t pid_ = 0;

 private:
  std::string prefix_;
};

// Writes <dir>/crusher.yaml: the shipped config/cells/crusher.yaml (under the source dir
// `src`) with absolute paths and the allocation `policy`; a failure names what the
// shipped file no longer has.
inline ::testing::AssertionResult WriteCrusherCell(const std::string& src,
                                                   const std::filesystem::path& dir,
                                                   const std::string& policy) {
  auto replace_once = [](std::string* s, const std::string& from, const std::string& to) {
    auto p = s->find(from);
    if (p == std::string::npos) return false;
    s->replace(p, from.size(), to);
    return true;
  };
  const std::filesystem::path config = std::filesystem::path(src) / "config";
  std::string cell = Slurp(config / "cells/crusher.yaml");
  if (!replace_once(&cell, "model: ../models/", "model: " + (config / "models").string() + "/"))
    return ::testing::AssertionFailure() << "crusher.yaml: no `model: ../models/`";
  for (int k = 0; k < 2; ++k) {
    if (!replace_once(&cell, "config_dir: ..\n", "config_dir: " + config.string() + "\n") &&
        !replace_once(&cell, "config_dir: .. ", "config_dir: " + config.string() + " ")) {
      return ::testing::AssertionFailure() << "crusher.yaml: expected two `config_dir: ..`";
    }
  }
  // The description: section's files (docs/cell.md), relative to the cell file.
  for (const std::string from : {"../agents/", "../agents/", "../objects/"}) {
    if (!replace_once(&cell, " " + from, " " + (config / from.substr(3)).string()) &&
        !replace_once(&cell, "[" + from, "[" + (config / from.substr(3)).string()))
      return ::testing::AssertionFailure() << "crusher.yaml: no `" << from << "` in description:";
  }
  if (!replace_once(&cell, "tasks: crusher/", "tasks: " + (config / "cells/crusher").string() + "/"))
    return ::testing::AssertionFailure() << "crusher.yaml: no `tasks: crusher/` in description:";
  if (!replace_once(&cell, "policy: greedy", "policy: " + policy))
    return ::testing::AssertionFailure() << "crusher.yaml: no `policy: greedy`";
  std::ofstream(dir / "crusher.yaml") << cell;
  return ::testing::AssertionSuccess();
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
