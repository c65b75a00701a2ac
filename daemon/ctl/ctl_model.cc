// daemon/ctl/ctl_model.cc — `hrcctl model [FILE] [--dot] [--json] [--explore N] [--socket PATH]`.
// With FILE it works offline: validates the task-model file and prints its summary (states,
// edges, inputs, actions) or its errors (file:line:column each); --dot writes the Graphviz
// graph (paper 000 Fig. 7 colours); --explore runs the bounded explicit exploration of
// daemon/model/model.h. Without FILE it asks the running hrcd for its model (socket method
// model.get, see docs/protocol.md) through QueryDaemonModel of ctl_socket.cc; exit 3 when
// the daemon is unreachable. One subcommand for both so `model` means the same everywhere.
#include <cstdio>
#include <iostream>
#include <string>

#include "daemon/ctl/commands.h"
#include "daemon/model/model.h"

namespace hrc::ctl {

// Defined in ctl_socket.cc: prints the daemon's model (JSON, or DOT text with dot; the
// JSON-RPC result as one line with as_json) and returns the exit code (commands.h). An empty
// socket means the default lookup ($HRCD_SOCKET, hrcd.yaml, /var/lib/hrcd/hrcd.sock).
int QueryDaemonModel(const std::string& socket, bool dot, bool as_json);

namespace {

struct ModelArgs {
  std::string file;
  std::string socket;
  bool dot = false;
  bool json = false;
  size_t explore = 0;
};

int RunModel(const ModelArgs& a) {
  if (a.file.empty()) {
    if (a.explore) {
      std::cerr << "hrcctl model: --explore needs a model FILE (it explores offline)\n";
      return kExitUsage;
    }
    return QueryDaemonModel(a.socket, a.dot, a.json);
  }
  if (!a.socket.empty()) {
    std::cerr << "hrcctl model: give either FILE (offline) or --socket PATH (the daemon's "
                 "model), not both\n";
    return kExitUsage;
  }
  auto loaded = model::LoadModelFile(a.file);
  if (!loaded.ok()) {
    std::cerr << loaded.status().message() << "\n";
    return loaded.status().code() == Code::kNotFound ? kExitUsage : kExitCheckFailed;
  }
  const model::Model& m = **loaded;
  if (a.dot) {
    std::cout << model::ToDot(m);
    return kExitOk;
  }
  model::ModelSummary s = model::Summarize(m);
  if (a.json) {
    nlohmann::json j = model::ModelToJson(m);
    if (a.explore) {
      auto r = model::Explore(m, a.explore);
      j["explore"] = {{"states", r.states},
                      {"edges", r.edges},
                      {"complete", r.complete},
                      {"finals", r.finals},
                      {"dead_ends", r.dead_ends},
                      {"configurations", r.configurations},
                      {"configurations_with_descriptors", r.configurations_with_descriptors}};
    }
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << a.file << ": ok — model " << s.name << "\n"
            << "  control states (atomic + final): " << s.control_states << "\n"
            << "  all states (incl. compound, parallel, regions): " << s.all_states << "\n"
            << "  edges (transitions + failure/timeout branches): " << s.edges << "\n"
            << "  transitions (on/after): " << s.transitions << "\n"
            << "  descriptors: " << s.descriptors << "\n"
            << "  inputs: " << s.inputs << "\n"
            << "  actions (" << s.actions.size() << "):";
  for (const auto& act : s.actions) std::cout << " " << act;
  std::cout << "\n  source sha256: " << s.source_hash << "\n";
  if (a.explore) {
    auto r = model::Explore(m, a.explore);
    std::cout << "  explored: " << r.states << " states, " << r.edges << " steps"
              << (r.complete ? "" : " (bound hit)") << ", " << r.finals << " final, "
              << r.configurations << " configurations, " << r.configurations_with_descriptors
              << " (configuration, descriptors) pairs\n";
    for (const auto& d : r.dead_ends) std::cout << "  dead end: " << d << "\n";
    if (!r.dead_ends.empty()) return kExitCheckFailed;
  }
  return kExitOk;
}

void AddModelCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<ModelArgs>();
  CLI::App* cmd = app.add_subcommand(
      "model", "a task model: FILE validated offline (summary, errors, --dot); no FILE: hrcd's");
  cmd->add_option("file", args->file,
                  "model YAML file (e.g. config/models/table_assembly.yaml); omit it to ask "
                  "the daemon");
  cmd->add_flag("--dot", args->dot, "write the Graphviz DOT graph to stdout");
  cmd->add_flag("--json", args->json,
                "print the model as JSON (without FILE: the JSON-RPC result on one line)");
  cmd->add_option("--explore", args->explore,
                  "with FILE: explore up to N reachable states and report dead ends");
  cmd->add_option("--socket", args->socket,
                  "without FILE: hrcd's socket (default: $HRCD_SOCKET, else socket.path of "
                  "hrcd.yaml, else /var/lib/hrcd/hrcd.sock)");
  cmd->callback([args, exit_code] { *exit_code = RunModel(*args); });
}

}  // namespace

HRC_CTL_COMMANDS(20, AddModelCommands);

}  // namespace hrc::ctl
