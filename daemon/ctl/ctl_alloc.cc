// daemon/ctl/ctl_alloc.cc — allocation subcommands of hrcctl (issue 5), offline:
//   hrcctl capability [TASK]            Table III for a task (or every task's C) from config
//   hrcctl allocate FILE|-              decide one allocation request JSON, print the decision
//   hrcctl gantt --from-sim [...]       Gantt chart (Fig. 8) of a simulated crusher run
//   hrcctl workload --from-sim [...]    workload curve (Fig. 9) of a simulated crusher run
// gantt and workload from a daemon run's log (--data-dir) need the daemon integration and
// are not wired yet: they say so and exit 2 (docs/allocation.md, "Not yet wired").
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "daemon/ctl/commands.h"
#include "plugins/allocation/capability.h"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/charts.h"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/sim.h"

namespace hrc::ctl {
namespace {

struct AllocArgs {
  std::string config = "config";
  std::string cell = "crusher";
  std::string task;
  std::string file;
  bool json = false;
  bool from_sim = false;
  std::string data_dir;
  std::string policy = "greedy";
  double limit = 0.25;
  uint64_t seed = 1;
  double noise = 0.0;
  std::string svg;
};

int RunCapability(const AllocArgs& a) {
  auto cell = alloc::LoadCell(a.config, a.cell);
  if (!cell.ok()) {
    std::cerr << cell.status().ToString() << "\n";
    return kExitUsage;
  }
  if (!a.task.empty()) {
    const alloc::TaskSpec* t = cell->FindTask(a.task);
    if (!t) {
      std::cerr << "capability: no task '" << a.task << "' in " << a.config << "/cells/" << a.cell
                << "/tasks.yaml\n";
      return kExitUsage;
    }
    if (a.json) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& ag : cell->agents) {
        alloc::TaskCapability c = alloc::EvaluateTask(*t, ag, *cell);
        nlohmann::json subs = nlohmann::json::array();
        for (const auto& s : c.subtasks) {
          nlohmann::json el = nlohmann::json::array();
          for (const auto& e : s.elementary)
            el.push_back({{"kind", e.kind},
                          {"object", e.object},
                          {"target", e.target},
                          {"c", e.c},
                          {"failed", e.failed}});
          subs.push_back({{"name", s.name}, {"c", s.c}, {"elementary", el}});
        }
        j.push_back({{"agent", c.agent}, {"C", c.C}, {"subtasks", subs}});
      }
      std::cout << j.dump(2) << "\n";
      return kExitOk;
    }
    std::cout << alloc::FormatCapabilityTable(*t, *cell);
    return kExitOk;
  }
  std::printf("%-5s %-36s", "task", "name");
  for (const auto& ag : cell->agents) std::printf(" %6s", ag.id.c_str());
  std::printf("  human_only\n");
  for (const auto& t : cell->tasks) {
    std::printf("%-5s %-36s", t.id.c_str(), t.name.c_str());
    for (const auto& ag : cell->agents) std::printf(" %6d", alloc::EvaluateTask(t, ag, *cell).C);
    std::printf("  %s\n", t.human_only ? "yes" : "");
  }
  return kExitOk;
}

int RunAllocate(const AllocArgs& a) {
  std::stringstream ss;
  if (a.file == "-") {
    ss << std::cin.rdbuf();
  } else {
    std::ifstream f(a.file);
    if (!f) {
      std::cerr << "allocate: cannot open " << a.file << "\n";
      return kExitUsage;
    }
    ss << f.rdbuf();
  }
  nlohmann::json req = nlohmann::json::parse(ss.str(), nullptr, false);
  if (req.is_discarded()) {
    std::cerr << "allocate: " << a.file << " is not JSON\n";
    return kExitUsage;
  }
  auto d = alloc::DecideJson(req);
  if (!d.ok()) {
    std::cerr << d.status().ToString() << "\n";
    return kExitCheckFailed;
  }
  std::cout << d->dump(a.json ? -1 : 2) << "\n";
  return kExitOk;
}

// kind: "gantt" or "workload".
int RunChart(const AllocArgs& a, const std::string& kind) {
  if (!a.from_sim) {
    std::cerr << kind << ": drawing from a daemon run's log (--data-dir) is not wired yet; "
              << "use --from-sim for a simulated run (docs/allocation.md, \"Not yet wired\")\n";
    return kExitUsage;
  }
  auto policy = alloc::ParsePolicy(a.policy);
  if (!policy) {
    std::cerr << kind << ": --policy must be greedy, sequential or planned\n";
    return kExitUsage;
  }
  auto cell = alloc::LoadCell(a.config, a.cell);
  if (!cell.ok()) {
    std::cerr << cell.status().ToString() << "\n";
    return kExitUsage;
  }
  alloc::WorkloadParams wp;
  wp.limit = a.limit;
  auto inst = alloc::InstanceFromCell(*cell, wp);
  if (!inst.ok()) {
    std::cerr << inst.status().ToString() << "\n";
    return kExitCheckFailed;
  }
  alloc::SimOptions o;
  o.policy = *policy;
  o.seed = a.seed;
  o.noise = a.noise;
  auto r = alloc::Simulate(*inst, o);
  if (!r.ok()) {
    std::cerr << r.status().ToString() << "\n";
    return kExitCheckFailed;
  }
  char title[160];
  std::snprintf(title, sizeof title, "%s, %s, E_L = %.2f, seed %llu (simulated)", a.cell.c_str(),
                a.policy.c_str(), a.limit, static_cast<unsigned long long>(a.seed));
  if (!a.svg.empty()) {
    std::ofstream f(a.svg);
    f << (kind == "gantt" ? alloc::GanttSvg(r->agents, r->bars, title)
                          : alloc::WorkloadSvg(r->workload, a.limit, title, true));
    if (!f) {
      std::cerr << kind << ": cannot write " << a.svg << "\n";
      return kExitUsage;
    }
  }
  if (kind == "gantt") {
    std::printf("%s: makespan %.2f s\n", title, r->makespan_s);
    for (const auto& b : r->bars)
      std::printf("%-5s %-6s %8.2f %8.2f\n", b.task.c_str(), b.agent.c_str(), b.start_s, b.end_s);
  } else {
    std::printf("%s\n%10s %8s %8s %8s\n", title, "t_s", "E", "W", "X");
    for (const auto& p : r->workload)
      std::printf("%10.2f %8.3f %8.3f %8.3f\n", p.t_s, p.energy, p.eq5, p.excess);
  }
  return kExitOk;
}

void AddAllocCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<AllocArgs>();
  auto* cap = app.add_subcommand("capability",
                                 "Print the capability table (paper 001 Table III) of a task");
  cap->add_option("task", args->task, "task id, e.g. T26; all tasks' C when omitted");
  cap->add_option("--config", args->config, "config directory")->capture_default_str();
  cap->add_option("--cell", args->cell, "cell name")->capture_default_str();
  cap->add_flag("--json", args->json, "JSON output");
  cap->callback([args, exit_code] { *exit_code = RunCapability(*args); });

  auto* al =
      app.add_subcommand("allocate", "Decide one allocation request JSON (docs/allocation.md)");
  al->add_option("file", args->file, "request file, or - for stdin")->required();
  al->add_flag("--json", args->json, "compact output");
  al->callback([args, exit_code] { *exit_code = RunAllocate(*args); });

  for (const char* kind : {"gantt", "workload"}) {
    auto* c = app.add_subcommand(kind, std::string(kind) == "gantt"
                                           ? "Gantt chart of a run (paper 001 Fig. 8)"
                                           : "Worker's workload over time (paper 001 Fig. 9)");
    c->add_flag("--from-sim", args->from_sim, "simulate the cell instead of reading a run's log");
    c->add_option("--data-dir", args->data_dir, "daemon data directory (not wired yet)");
    c->add_option("--config", args->config, "config directory")->capture_default_str();
    c->add_option("--cell", args->cell, "cell name")->capture_default_str();
    c->add_option("--policy", args->policy, "greedy | sequential | planned")->capture_default_str();
    c->add_option("--limit", args->limit, "workload limit E_L")->capture_default_str();
    c->add_option("--seed", args->seed, "simulation seed")->capture_default_str();
    c->add_option("--noise", args->noise, "duration noise (0 = expected durations)")
        ->capture_default_str();
    c->add_option("--svg", args->svg, "write the chart as SVG");
    std::string k = kind;
    c->callback([args, exit_code, k] { *exit_code = RunChart(*args, k); });
  }
}

}  // namespace

HRC_CTL_COMMANDS(50, AddAllocCommands);

}  // namespace hrc::ctl
