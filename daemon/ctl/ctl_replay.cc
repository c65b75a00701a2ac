// daemon/ctl/ctl_replay.cc — `hrcctl replay DIR [--verify] [--until SEQ] [--model FILE]
// [--plugin ID=PATH]...`: folds a recorded log offline under its recorded model (or
// --model, a what-if), recomputes every step record and compares it with the recorded one
// (daemon/core/replay.h), and re-runs every result of a re-runnable plugin through the
// recorded .so (daemon/core/rerun.h; --plugin ID=PATH: another build, a what-if), printing
// per request seq "same" or the first differing JSON path with both values. Exit 0 when
// everything matches, 1 at a divergence or any re-run difference, 2 when the log cannot be
// read or a recorded plugin file is gone or differs from its recorded hash.
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "daemon/core/replay.h"
#include "daemon/core/rerun.h"
#include "daemon/ctl/commands.h"
#include "daemon/ctl/state_text.h"

namespace hrc::ctl {
namespace {

struct ReplayArgs {
  std::string dir;
  bool verify = false;
  uint64_t until = 0;
  std::string model;
  std::vector<std::string> plugins;  // ID=PATH
  bool verbose = false;
  bool json = false;
};

nlohmann::json CheckJson(const core::RerunCheck& c) {
  nlohmann::json j = {{"seq", c.seq},
                      {"request", c.request},
                      {"action", c.action},
                      {"plugin", c.plugin},
                      {"same", c.same}};
  if (!c.same) {
    const auto& d = c.difference;
    j["path"] = d.path;
    j["recorded"] = d.recorded_present ? d.recorded : nlohmann::json();
    j["rerun"] = d.rerun_present ? d.rerun : nlohmann::json();
    if (!d.recorded_present) j["recorded_absent"] = true;
    if (!d.rerun_present) j["rerun_absent"] = true;
    j["message"] = c.message;
  }
  return j;
}

void AddReplayCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand("replay", "fold a recorded log again and compare");
  cmd->add_option("dir", args->dir, "data directory of hrcd")->required();
  cmd->add_flag("--verify", args->verify, "compare every step record (default on)");
  cmd->add_option("--until", args->until, "stop after SEQ and print the state there");
  cmd->add_option("--model", args->model, "fold under this model instead (what-if)");
  cmd->add_option("--plugin", args->plugins,
                  "ID=PATH: re-run plugin ID's results with this build instead of the "
                  "recorded one (what-if; its hash may differ)");
  cmd->add_flag("-v,--verbose", args->verbose, "print every re-run request, also the same ones");
  cmd->add_flag("--json", args->json, "machine-readable output");
  cmd->callback([args, exit_code] {
    core::ReplayOptions o;
    if (args->until > 0) o.until = args->until;
    o.model_file = args->model;
    core::PluginRerunOptions ro;
    for (const auto& p : args->plugins) {
      const auto eq = p.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == p.size()) {
        std::fprintf(stderr, "hrcctl replay: --plugin %s: expected ID=PATH\n", p.c_str());
        *exit_code = kExitUsage;
        return;
      }
      ro.plugin_files[p.substr(0, eq)] = p.substr(eq + 1);
    }
    // Re-runs belong to a whole-log check; --until only shows a state.
    core::PluginRerunner rerunner(ro);
    if (args->until == 0) o.rerunner = &rerunner;
    auto rep = core::ReplayDir(args->dir, o);
    if (!rep.ok()) {
      std::fprintf(stderr, "hrcctl replay: %s\n", rep.status().ToString().c_str());
      *exit_code = kExitUsage;
      return;
    }
    nlohmann::json out = {{"records", rep->records},
                          {"inputs", rep->inputs},
                          {"steps_checked", rep->steps_checked},
                          {"runs", rep->runs},
                          {"reruns_checked", rep->reruns_checked},
                          {"rerun_differences", rep->rerun_differences},
                          {"state_hash", rep->state_hash}};
    nlohmann::json plugins = nlohmann::json::array();
    for (const auto& p : rerunner.loaded()) {
      plugins.push_back({{"id", p.id},
                         {"file", p.file},
                         {"sha256", p.sha256},
                         {"recorded_sha256", p.recorded_sha256},
                         {"what_if", p.what_if},
                         {"actions", p.actions}});
    }
    out["rerun_plugins"] = plugins;
    nlohmann::json checks = nlohmann::json::array();
    for (const auto& c : rep->reruns) checks.push_back(CheckJson(c));
    out["reruns"] = checks;
    // The re-runs, for people: which build answered, then per request seq.
    auto print_reruns = [&] {
      for (const auto& p : rerunner.loaded()) {
        std::cout << "re-run " << p.id << " from " << p.file << " (sha256 "
                  << p.sha256.substr(0, 16) << "..."
                  << (p.what_if
                          ? (p.sha256 == p.recorded_sha256
                                 ? ", what-if: the recorded build"
                                 : ", what-if: recorded " + p.recorded_sha256.substr(0, 16) + "...")
                          : ", the recorded build")
                  << ")\n";
      }
      std::vector<uint64_t> same;
      for (const auto& c : rep->reruns) {
        if (!c.same) {
          std::cout << "  " << c.message << "\n";
        } else if (args->verbose) {
          std::cout << "  seq " << c.seq << " (request " << c.request << " " << c.action
                    << "): same\n";
        } else {
          same.push_back(c.seq);
        }
      }
      if (!same.empty()) {
        std::cout << "  same (" << same.size() << "): seq";
        for (size_t i = 0; i < same.size(); ++i) std::cout << (i ? ", " : " ") << same[i];
        std::cout << "\n";
      }
    };
    if (rep->divergence) {
      const auto& d = *rep->divergence;
      out["divergence"] = {{"seq", d.seq},
                           {"field", d.field},
                           {"recorded", d.recorded},
                           {"recomputed", d.recomputed},
                           {"state_before", d.state_before},
                           {"message", d.message}};
      if (args->json) {
        std::cout << out.dump() << "\n";
      } else {
        print_reruns();
        std::cout << "DIVERGED at seq " << d.seq << ": " << d.message << "\n"
                  << "  recorded:   " << d.recorded.dump() << "\n"
                  << "  recomputed: " << d.recomputed.dump() << "\n"
                  << "  state before: " << d.state_before.dump(2) << "\n";
      }
      *exit_code = kExitCheckFailed;
      return;
    }
    if (args->until > 0) out["state"] = rep->state;
    if (args->json) {
      std::cout << out.dump() << "\n";
    } else if (args->until > 0) {
      PrintStateText(rep->state, std::cout);
    } else if (rep->rerun_differences > 0) {
      uint64_t first_difference = 0;
      for (const auto& c : rep->reruns) {
        if (!c.same && first_difference == 0) first_difference = c.seq;
      }
      print_reruns();
      std::cout << "replay: the fold matches (" << rep->steps_checked << " step records), but "
                << rep->rerun_differences << " of " << rep->reruns.size()
                << " re-run plugin result(s) differ (first at seq " << first_difference << ")\n";
    } else {
      print_reruns();
      std::cout << "replay ok: " << rep->records << " records, " << rep->inputs
                << " inputs folded, " << rep->steps_checked << " step records match, " << rep->runs
                << " run(s), " << rep->reruns_checked
                << " pure-plugin result(s) re-run, final state " << rep->state_hash << "\n";
    }
    *exit_code = rep->rerun_differences > 0 ? kExitCheckFailed : kExitOk;
  });
}

HRC_CTL_COMMANDS(60, AddReplayCommands);

}  // namespace
}  // namespace hrc::ctl
