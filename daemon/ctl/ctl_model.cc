// daemon/ctl/ctl_model.cc — `hrcctl model FILE [--dot] [--json] [--explore N]`: validates a
// task-model file offline and prints its summary (states, edges, inputs, actions) or its
// errors (file:line:column each); --dot writes the Graphviz graph (paper 000 Fig. 7
// colours); --explore runs the bounded explicit exploration of daemon/model/model.h.
#include <cstdio>
#include <iostream>
#include <string>

#include "daemon/ctl/commands.h"
#include "daemon/model/model.h"

namespace hrc::ctl {
namespace {

struct ModelArgs {
  std::string file;
  bool dot = false;
  bool json = false;
  size_t explore = 0;
};

int RunModel(const ModelArgs& a) {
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
      "model", "Validate a task-model file; print its summary, its errors, or its DOT graph");
  cmd->add_option("file", args->file, "model YAML file (e.g. config/models/table_assembly.yaml)")
      ->required();
  cmd->add_flag("--dot", args->dot, "write the Graphviz DOT graph to stdout");
  cmd->add_flag("--json", args->json, "print the model as JSON");
  cmd->add_option("--explore", args->explore,
                  "explore up to N reachable states and report dead ends");
  cmd->callback([args, exit_code] { *exit_code = RunModel(*args); });
}

}  // namespace

HRC_CTL_COMMANDS(20, AddModelCommands);

}  // namespace hrc::ctl
