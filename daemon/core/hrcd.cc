// hrcd — the human-robot collaborative assembly daemon: parses the command line,
// loads the config, opens the core (store, model, plugins, socket) and runs the
// core loop on the main thread until SIGTERM/SIGINT, then shuts down gracefully.
// sd_notify READY=1 / STOPPING=1 are sent when NOTIFY_SOCKET is set.
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <thread>

#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/model/model.h"

namespace {

// The sd_notify datagram protocol, without libsystemd.
void Notify(const char* msg) {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || *path == '\0') return;
  int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  size_t n = std::strlen(path);
  if (n >= sizeof(addr.sun_path)) {
    close(fd);
    return;
  }
  std::memcpy(addr.sun_path, path, n);
  if (addr.sun_path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
  socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n);
  (void)sendto(fd, msg, std::strlen(msg), MSG_NOSIGNAL, reinterpret_cast<sockaddr*>(&addr), len);
  close(fd);
}

}  // namespace

int main(int argc, char** argv) {
  // Signals are taken by one thread with sigwait; every other thread blocks them. Blocked
  // first thing, so a SIGTERM that comes while the config loads or the log folds waits
  // and then stops the daemon gracefully instead of killing it.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);

  CLI::App app{"hrcd — event-sourced daemon for human-robot collaborative assembly cells", "hrcd"};
  hrc::core::Overrides o;
  std::string config, data_dir, socket_path, cell, log_level;
  bool check = false, new_run = false, realtime = false;
  app.add_option("--config", config,
                 "hrcd.yaml (else $HRCD_CONFIG, /etc/hrcd/hrcd.yaml, "
                 "./config/hrcd.yaml)");
  app.add_option("--data-dir", data_dir, "override data_dir");
  app.add_option("--socket", socket_path, "override socket.path");
  app.add_option("--cell", cell, "override cell");
  app.add_option("--plugin-dir", o.plugin_dirs, "replace plugin_dirs (repeatable)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error");
  app.add_flag("--check-config", check, "validate the config, cell and model, then exit");
  app.add_flag("--new-run", new_run, "begin a new run (a new run-start record)");
  app.add_flag("--realtime", realtime, "virtual time follows the wall clock");
  uint64_t time_scale = 0;
  app.add_option("--time-scale", time_scale,
                 "with --realtime: virtual seconds per wall second (default 1)");
  CLI11_PARSE(app, argc, argv);
  // Line-buffered even into a file: plugins (speech) print on stdout too, and a
  // log followed with tail -F must show each line as it happens.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (!config.empty()) o.config_file = config;
  if (!data_dir.empty()) o.data_dir = data_dir;
  if (!socket_path.empty()) o.socket_path = socket_path;
  if (!cell.empty()) o.cell_file = cell;
  if (!log_level.empty()) o.log_level = log_level;
  if (realtime) o.realtime = true;
  if (time_scale > 0) o.time_scale = time_scale;

  auto cfg = hrc::core::LoadConfig(o);
  if (!cfg.ok()) {
    std::fprintf(stderr, "hrcd: %s\n", cfg.status().ToString().c_str());
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(cfg->log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  spdlog::flush_on(spdlog::level::info);
  if (check) {
    auto m = hrc::model::LoadModelText(cfg->cell.model_text, cfg->cell.model_path,
                                       std::filesystem::path(cfg->cell.model_path).parent_path());
    if (!m.ok()) {
      std::fprintf(stderr, "hrcd: %s\n", m.status().ToString().c_str());
      return 2;
    }
    for (const auto& d : cfg->plugin_dirs) {
      std::error_code ec;
      if (!std::filesystem::is_directory(d, ec)) {
        std::fprintf(stderr, "hrcd: %s: plugin_dirs: %s is not a directory\n", cfg->file.c_str(),
                     d.c_str());
        return 2;
      }
    }
    // The plugins, as a start loads them (every file, descriptor, ABI major, kind, config
    // section and route; the world), but without creating an instance or anything on disk:
    // a route naming a plugin no plugin directory holds is refused here too (issue 9, 14).
    auto infos = hrc::core::ValidatePlugins(*cfg);
    if (!infos.ok()) {
      std::fprintf(stderr, "hrcd: %s: %s\n", cfg->file.c_str(), infos.status().ToString().c_str());
      return 2;
    }
    auto s = hrc::model::Summarize(**m);
    std::printf("config ok: %s, cell %s, model %s (%d states, %d edges), %zu plugins\n",
                cfg->file.c_str(), cfg->cell.name.c_str(), s.name.c_str(), s.control_states,
                s.edges, infos->size());
    return 0;
  }

  hrc::core::CoreOptions co;
  co.new_run = new_run;
  auto core = hrc::core::Core::Open(*cfg, co);
  if (!core.ok()) {
    spdlog::error("{}", core.status().ToString());
    return core.status().code() == hrc::Code::kFailedPrecondition ? 3 : 1;
  }
  hrc::core::Core* c = core->get();
  std::thread sig([&set, c] {
    int s = 0;
    sigwait(&set, &s);
    spdlog::info("hrcd: signal {}: shutting down", s);
    Notify("STOPPING=1");
    c->Stop();
  });
  sig.detach();
  Notify("READY=1");
  spdlog::info("hrcd: ready on {}", cfg->socket_path);
  hrc::Status st = c->Run();
  core->reset();
  if (!st.ok()) {
    spdlog::error("hrcd: {}", st.ToString());
    return 1;
  }
  return 0;
}
