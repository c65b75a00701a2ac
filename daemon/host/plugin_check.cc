// daemon/host/plugin_check.cc — hrc-plugin-check: load plugin files or directories with
// the real host (the same checks hrcd makes), print what they declare, and optionally run
// one action and print its completion and every host notice. For plugin authors
// debugging outside the daemon (docs/plugins.md, "Debugging").
//
//   hrc-plugin-check build/my_plugin.so
//   hrc-plugin-check build/ --action echo.say --args '{"text":"hi"}' --config '{"k":1}'
//
// Exit: 0 loaded (and the action completed ok), 1 the action failed or timed out,
// 2 usage error or a plugin was refused.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "daemon/host/plugin_host.h"

namespace {

class PrintingSink final : public hrc::host::HostSink {
 public:
  PrintingSink() = default;
  PrintingSink(const PrintingSink&) = delete;
  PrintingSink& operator=(const PrintingSink&) = delete;

  void OnProposal(hrc::host::Proposal p) override {
    std::lock_guard<std::mutex> l(mu_);
    std::printf("proposal  %s %s at %lld: %s\n", p.source.c_str(), p.event_type.c_str(),
                static_cast<long long>(p.vtime), p.payload.dump().c_str());
  }
  void OnCompletion(hrc::host::Completion c) override {
    std::lock_guard<std::mutex> l(mu_);
    std::printf("completion %s %s %s at %lld%s: %s\n", c.request.ToString().c_str(),
                c.source.c_str(), hrc::host::OutcomeName(c.outcome),
                static_cast<long long>(c.vtime), c.by_host ? " (made by the host)" : "",
                c.result.dump().c_str());
    done_ = c.outcome;
    cv_.notify_all();
  }
  void OnHostNotice(hrc::host::Notice n) override {
    std::lock_guard<std::mutex> l(mu_);
    std::printf("notice    %s %s: %s\n", hrc::host::NoticeKindName(n.kind), n.plugin_id.c_str(),
                n.message.c_str());
  }
  hrc::host::VTime NowVtime() const override { return now.load(); }

  std::atomic<hrc::host::VTime> now{0};  // virtual time, stepped by main for worlds

  std::optional<hrc::host::Outcome> Wait(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait_for(l, timeout, [&] { return done_.has_value(); });
    return done_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<hrc::host::Outcome> done_;  // guarded by mu_
};

// For the first, id-discovering load: says nothing.
class QuietSink final : public hrc::host::HostSink {
 public:
  QuietSink() = default;
  QuietSink(const QuietSink&) = delete;
  QuietSink& operator=(const QuietSink&) = delete;
  void OnProposal(hrc::host::Proposal) override {}
  void OnCompletion(hrc::host::Completion) override {}
  void OnHostNotice(hrc::host::Notice) override {}
  hrc::host::VTime NowVtime() const override { return 0; }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Load hrcd plugins with the real host checks; optionally run one action."};
  std::vector<std::string> paths;
  std::string action, args = "{}", config = "{}";
  int timeout_ms = 5000;
  app.add_option("paths", paths, "plugin .so files or directories")->required();
  app.add_option("--action", action, "run this action once (request id 1.0)");
  app.add_option("--args", args, "the action's arguments, a JSON object");
  app.add_option("--config", config, "config section given to every loaded plugin (JSON)");
  app.add_option("--timeout-ms", timeout_ms, "wall-clock wait for the completion");
  CLI11_PARSE(app, argc, argv);

  hrc::host::HostOptions opt;
  nlohmann::json cfg = nlohmann::json::parse(config, nullptr, false);
  nlohmann::json jargs = nlohmann::json::parse(args, nullptr, false);
  if (cfg.is_discarded() || !cfg.is_object() || jargs.is_discarded() || !jargs.is_object()) {
    std::fprintf(stderr, "--config and --args must be JSON objects\n");
    return 2;
  }
  for (const auto& p : paths) {
    if (std::filesystem::is_directory(p)) {
      opt.plugin_dirs.emplace_back(p);
    } else {
      opt.plugin_files.emplace_back(p);
    }
  }
  PrintingSink sink;
  // Config goes to every plugin: ids are only known after loading, so load twice.
  {
    QuietSink quiet;
    auto probe = hrc::host::PluginHost::Create(opt, &quiet);
    if (!probe.ok()) {
      std::fprintf(stderr, "refused: %s\n", probe.status().ToString().c_str());
      return 2;
    }
    for (const auto& i : (*probe)->List()) opt.plugin_config[i.id] = cfg;
  }
  auto host = hrc::host::PluginHost::Create(opt, &sink);
  if (!host.ok()) {
    std::fprintf(stderr, "refused: %s\n", host.status().ToString().c_str());
    return 2;
  }
  for (const auto& i : (*host)->List()) std::printf("%s\n", i.ToJson().dump(2).c_str());
  if (action.empty()) return 0;
  hrc::host::ActionRequest req{hrc::host::RequestId{1, 0}, action, jargs, hrc::host::kNoTime};
  hrc::Status s = (*host)->Dispatch(req);
  if (!s.ok()) {
    std::fprintf(stderr, "dispatch: %s\n", s.ToString().c_str());
    return 2;
  }
  // A world answers only when virtual time advances: step it like the core would.
  for (int step = 0; step < 1000 && !sink.Wait(std::chrono::milliseconds(0)); ++step) {
    std::optional<hrc::host::VTime> next;
    std::string who;
    for (const auto& w : (*host)->Worlds()) {
      auto t = (*host)->NextTime(w);
      if (t.ok() && t->has_value() && (!next || **t < *next)) {
        next = **t;
        who = w;
      }
    }
    if (!next) break;
    std::printf("advance   %s to %lld\n", who.c_str(), static_cast<long long>(*next));
    sink.now = *next;
    (void)(*host)->Advance(who, *next);
  }
  auto outcome = sink.Wait(std::chrono::milliseconds(timeout_ms));
  if (!outcome) {
    std::printf("no completion within %d ms\n", timeout_ms);
    return 1;
  }
  return *outcome == hrc::host::Outcome::kOk ? 0 : 1;
}
