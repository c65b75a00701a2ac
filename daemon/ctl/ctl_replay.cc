// daemon/ctl/ctl_replay.cc — `hrcctl replay DIR [--verify] [--until SEQ] [--model FILE]`:
// folds a recorded log offline under its recorded model (or --model, a what-if),
// recomputes every step record and compares it with the recorded one
// (daemon/core/replay.h). Exit 0 when it matches, 1 at the first divergence,
// 2 when the log cannot be read.
#include <cstdio>
#include <iostream>

#include "daemon/core/replay.h"
#include "daemon/ctl/commands.h"
#include "daemon/ctl/state_text.h"

namespace hrc::ctl {
namespace {

struct ReplayArgs {
  std::string dir;
  bool verify = false;
  uint64_t until = 0;
  std::string model;
  bool json = false;
};

void AddReplayCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand("replay", "fold a recorded log again and compare");
  cmd->add_option("dir", args->dir, "data directory of hrcd")->required();
  cmd->add_flag("--verify", args->verify, "compare every step record (default on)");
  cmd->add_option("--until", args->until, "stop after SEQ and print the state there");
  cmd->add_option("--model", args->model, "fold under this model instead (what-if)");
  cmd->add_flag("--json", args->json, "machine-readable output");
  cmd->callback([args, exit_code] {
    core::ReplayOptions o;
    if (args->until > 0) o.until = args->until;
    o.model_file = args->model;
    auto rep = core::ReplayDir(args->dir, o);
    if (!rep.ok()) {
      std::fprintf(stderr, "hrcctl replay: %s\n", rep.status().ToString().c_str());
      *exit_code = kExitUsage;
      return;
    }
    nlohmann::json out = {{"records", rep->records}, {"inputs", rep->inputs},
                          {"steps_checked", rep->steps_checked}, {"runs", rep->runs},
                          {"reruns_checked", rep->reruns_checked},
                          {"state_hash", rep->state_hash}};
    if (rep->divergence) {
      const auto& d = *rep->divergence;
      out["divergence"] = {{"seq", d.seq}, {"field", d.field}, {"recorded", d.recorded},
                           {"recomputed", d.recomputed}, {"state_before", d.state_before},
                           {"message", d.message}};
      if (args->json) {
        std::cout << out.dump() << "\n";
      } else {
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
    } else {
      std::cout << "replay ok: " << rep->records << " records, " << rep->inputs
                << " inputs folded, " << rep->steps_checked << " step records match, "
                << rep->runs << " run(s), " << rep->reruns_checked
                << " pure-plugin result(s) re-run, final state " << rep->state_hash << "\n";
    }
    *exit_code = kExitOk;
  });
}

HRC_CTL_COMMANDS(60, AddReplayCommands);

}  // namespace
}  // namespace hrc::ctl
