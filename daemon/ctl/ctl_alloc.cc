// daemon/ctl/ctl_alloc.cc — allocation subcommands of hrcctl (issue 5), all offline:
//   hrcctl capability [TASK]              Table III for a task (or every task's C) from config
//   hrcctl allocate FILE|-                decide one allocation request JSON, print the decision
//   hrcctl gantt --from-sim [...]         Gantt chart (Fig. 8) of a simulated crusher run
//   hrcctl workload --from-sim [...]      workload curve (Fig. 9) of a simulated crusher run
//   hrcctl gantt|workload --data-dir DIR  the same for the last run in a daemon's log
//   hrcctl why TASK --data-dir DIR        the allocation decision that started TASK, and why
//   hrcctl allocation summary --data-dir DIR   who did what, makespan vs sequential and the
//                                         lower bound, peak workload, time over the limit
// A log is read with the store's reader (read-only, works beside a live daemon); the task
// intervals come from the by_/started_/ended_ descriptors of the final state (the log
// replayed to its end), energies and the limit from the run's recorded allocation config
// section. Against a running daemon, `--socket PATH` (or no --data-dir: the default socket)
// asks daemon.status for its data directory and reads the log there: a Unix socket is
// always on this machine.
//
// This file also registers replay's pure re-run of allocation.allocate
// (core::RegisterPureRerun, at static initialisation): hrcctl links it only in full
// builds, so `hrcctl replay` of a core-only build does not re-run allocations.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "daemon/ctl/commands.h"
#include "plugins/allocation/adapter.h"
#include "plugins/allocation/capability.h"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/charts.h"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/sim.h"
#include "store/store.h"

namespace hrc::ctl {

// ctl_socket.cc: the data_dir of the daemon on `socket` ("" = default), or "" after
// printing why (with *exit_code set).
std::string DaemonDataDir(const std::string& socket, int* exit_code);

namespace {

using nlohmann::json;

// replay --verify re-runs every ok allocation.allocate result (adapter.h, RerunAllocate)
// and every ok allocation.energy result (RerunEnergy: Eq. 4 of the recorded args under
// the recorded stiffnesses and rest angles).
[[maybe_unused]] const bool kAllocRerunRegistered = [] {
  core::RegisterPureRerun(
      "allocation.allocate",
      [](const std::string&, const json& args, const json& recorded) -> std::optional<json> {
        return alloc::RerunAllocate(args, recorded);
      });
  core::RegisterPureRerun(
      "allocation.energy",
      [](const std::string&, const json& args, const json& recorded) -> std::optional<json> {
        return alloc::RerunEnergy(args, recorded);
      });
  return true;
}();

struct AllocArgs {
  std::string config = "config";
  std::string cell = "crusher";
  std::string task;
  std::string file;
  bool json = false;
  bool from_sim = false;
  std::string data_dir;
  std::string socket;  // the daemon to ask for its data_dir when --data-dir is not given
  std::string policy = "greedy";
  double limit = 0.25;
  uint64_t seed = 1;
  double noise = 0.0;
  std::string svg;
};

// ---------------------------------------------------------------- a run's log

constexpr const char* kAllocAction = "allocation.allocate";

struct AllocResult {
  uint64_t seq = 0;   // of the action_result
  int64_t vtime = 0;  // ns
  std::string request;
  json result;
};

struct RunLog {
  uint64_t run_seq = 0;             // seq of the last run_start
  json section;                     // the allocation plugin's recorded config section
  std::string plugin_id;            // whose section it is
  std::vector<AllocResult> allocs;  // ok allocate results of the last run, in log order
  int64_t last_vtime = 0;           // of the last folded input
  json state;                       // StateJson at the end of the log (replayed)
  std::string warning;              // the replay diverged: where
  std::string model_path;           // the model file as the run recorded it
};

// The last run of `dir`: its allocation results (from the records) and its final state
// (the core's replay). Errors name the dir and the seq.
Result<RunLog> ReadRunLog(const std::string& dir) {
  store::Options so;
  so.dir = dir;
  so.read_only = true;
  auto st = store::Store::Open(so);
  if (!st.ok()) return st.status().Prefixed("opening " + dir);
  auto rd = (*st)->ReadFrom(1);
  if (!rd.ok()) return rd.status();
  RunLog out;
  std::map<std::string, bool> issued;  // allocate request ids of the last run
  store::Record r;
  while (true) {
    auto more = (*rd)->Next(&r);
    if (!more.ok()) return more.status();
    if (!*more) break;
    const auto cls = core::ClassOf(r.type);
    if (r.type != core::rt::kRunStart && r.type != core::rt::kStep &&
        r.type != core::rt::kActionResult && cls != core::RecordClass::kInput)
      continue;
    auto payload = core::Decode(r.payload, r.type, r.seq);
    if (!payload.ok()) return payload.status();
    if (r.type == core::rt::kRunStart) {
      out = RunLog{};
      out.run_seq = r.seq;
      issued.clear();
      const json& cell = payload->value("config", json::object()).value("cell", json::object());
      const json plugins = cell.value("plugins", json::object());
      std::string id = "hrc.allocation.hfsm";
      for (const auto& route : cell.value("actions", json::array()))
        if (route.is_object() && route.value("match", std::string()).rfind("allocation", 0) == 0)
          id = route.value("plugin", id);
      out.plugin_id = id;
      if (plugins.contains(id)) out.section = plugins[id];
      out.model_path = cell.value("model_path", std::string());
      out.last_vtime = payload->value("vtime", int64_t{0});
    } else if (r.type == core::rt::kStep) {
      for (const auto& q : payload->value("requests", json::array()))
        if (q.is_object() && q.value("action", std::string()) == kAllocAction)
          issued[q.value("id", std::string())] = true;
    } else {
      auto e = core::InputFromJson(r.type, *payload, r.seq);
      if (!e.ok()) return e.status();
      out.last_vtime = e->vtime;
      if (r.type == core::rt::kActionResult && e->outcome == "ok" &&
          issued.count(e->request.ToString()))
        out.allocs.push_back({r.seq, e->vtime, e->request.ToString(), e->result});
    }
  }
  if (out.run_seq == 0) return InvalidArgument(dir + ": the log has no run_start record");
  core::ReplayOptions o;
  o.pure_reruns.clear();  // the state is all we need here
  // Workaround: replay loads the recorded model text without its directory, so a
  // tasks_file: relative to the model file (crusher_unit.yaml) resolves against the
  // current directory. Replay from the recorded model's directory when it exists.
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string abs_dir = fs::absolute(dir, ec).string();
  const fs::path cwd = fs::current_path(ec);
  bool moved = false;
  if (!out.model_path.empty() && fs::is_directory(fs::path(out.model_path).parent_path(), ec)) {
    fs::current_path(fs::path(out.model_path).parent_path(), ec);
    moved = !ec;
  }
  auto rep = core::ReplayDir(moved ? abs_dir : dir, o);
  if (moved) fs::current_path(cwd, ec);
  if (!rep.ok()) return rep.status().Prefixed("replaying " + dir);
  if (rep->divergence)
    out.warning = "the replay diverged at seq " + std::to_string(rep->divergence->seq) + " (" +
                  rep->divergence->message + "); the state used is the one there";
  out.state = rep->state;
  return out;
}

// The allocation setup of the run: its recorded config section, or --config/--cell.
Result<alloc::AllocSetup> RunSetup(const RunLog& log, const AllocArgs& a) {
  if (log.section.is_object() && log.section.contains("cell")) {
    auto s = alloc::SetupFromConfig(log.section);
    if (!s.ok())
      return s.status().Prefixed("the run's config section plugins." + log.plugin_id +
                                 " (run_start seq " + std::to_string(log.run_seq) + ")");
    return s;
  }
  json c = {{"config_dir", a.config}, {"cell", a.cell}, {"e_limit", a.limit}};
  auto s = alloc::SetupFromConfig(c);
  if (!s.ok())
    return s.status().Prefixed("the run records no allocation config section (plugins." +
                               log.plugin_id + "); from --config " + a.config + " --cell " +
                               a.cell);
  return s;
}

// The final state's task descriptors as the model's short args, with the measured
// energies (esum_/esamples_) when the model records them (else the profile energies).
Result<alloc::ShortArgs> FinalArgs(const RunLog& log, const alloc::AllocSetup& s) {
  const json desc = log.state.value("state", json::object()).value("descriptors", json::object());
  json args = {{"agent", "robot"},          {"now", log.last_vtime / 1'000'000},
               {"status", json::object()},  {"by", json::object()},
               {"started", json::object()}, {"ended", json::object()}};
  for (const auto& t : s.instance.tasks)
    for (const char* g : {"status", "by", "started", "ended"}) {
      std::string k = std::string(g) + "_" + t.id;
      if (desc.contains(k)) args[g][k] = desc[k];
    }
  if (!s.instance.tasks.empty() && desc.contains("esum_" + s.instance.tasks[0].id)) {
    args["energy"] = json::object();
    args["samples"] = json::object();
    for (const auto& t : s.instance.tasks) {
      if (desc.contains("esum_" + t.id)) args["energy"]["esum_" + t.id] = desc["esum_" + t.id];
      if (desc.contains("esamples_" + t.id))
        args["samples"]["esamples_" + t.id] = desc["esamples_" + t.id];
    }
  }
  auto a = alloc::ParseShortArgs(s, args);
  if (!a.ok())
    return a.status().Prefixed(
        "the final state (seq " + std::to_string(log.state.value("seq", uint64_t{0})) +
        "): its task descriptors status_/by_/started_/ended_ do not read as allocation args "
        "(a crusher_unit-style model that records by/started/ended is needed)");
  return a;
}

struct RunChartData {
  alloc::AllocSetup setup;
  std::vector<alloc::GanttBar> bars;
  std::vector<alloc::TaskInterval> intervals;  // parallel to bars: energy, samples
  std::vector<alloc::WorkloadPoint> curve;
  // The duration_update of each allocate result that has one, in log order, once per
  // (task, agent) (a result answering a request the model had cancelled repeats one);
  // each with "vtime_s" and "seq" of its action_result.
  json duration_updates = json::array();
  alloc::WorkloadState ws;
  double makespan_s = 0;
  bool finished = true;
  std::string title;
};

Result<RunChartData> LoadRunChart(const AllocArgs& a) {
  auto log = ReadRunLog(a.data_dir);
  if (!log.ok()) return log.status();
  if (!log->warning.empty()) std::cerr << "warning: " << log->warning << "\n";
  auto s = RunSetup(*log, a);
  if (!s.ok()) return s.status();
  auto args = FinalArgs(*log, *s);
  if (!args.ok()) return args.status();
  RunChartData d;
  d.setup = *s;
  const auto iv = alloc::Intervals(*s, *args);
  const double origin = static_cast<double>(alloc::OriginMs(*args)) / 1000.0;
  double end = origin;
  for (const auto& i : iv) {
    d.bars.push_back({i.task, i.agent, i.start_s - origin, i.end_s - origin});
    end = std::max(end, i.end_s);
  }
  d.intervals = iv;
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& r : log->allocs) {
    if (!r.result.contains("duration_update") || !r.result["duration_update"].is_object()) continue;
    json u = r.result["duration_update"];
    if (!seen.insert({u.value("task", std::string()), u.value("agent", std::string())}).second)
      continue;
    u["vtime_s"] = static_cast<double>(r.vtime) / 1e9;
    u["seq"] = r.seq;
    d.duration_updates.push_back(u);
  }
  for (const auto& t : args->tasks) d.finished = d.finished && t.status == "done";
  d.makespan_s = end - origin;
  d.ws = alloc::IntegrateWorkload(iv, s->human_id, origin, end, s->instance.workload, &d.curve);
  char title[200];
  std::snprintf(title, sizeof title, "%s, %s, E_L = %.2f, run at seq %llu of %s%s",
                s->instance.name.c_str(), alloc::PolicyName(s->policy), s->instance.workload.limit,
                static_cast<unsigned long long>(log->run_seq), a.data_dir.c_str(),
                d.finished ? "" : " (unfinished)");
  d.title = title;
  return d;
}

int RunWhy(const AllocArgs& a) {
  auto log = ReadRunLog(a.data_dir);
  if (!log.ok()) {
    std::cerr << "why: " << log.status().ToString() << "\n";
    return kExitUsage;
  }
  const AllocResult* hit = nullptr;
  for (const auto& r : log->allocs)
    if (r.result.value("decision", std::string()) == "start" &&
        r.result.value("task", std::string()) == a.task) {
      hit = &r;
      break;
    }
  if (!hit) {
    std::cerr << "why: no allocation.allocate result in the last run of " << a.data_dir
              << " (run_start seq " << log->run_seq << ", " << log->allocs.size()
              << " allocate results) started " << a.task << "\n";
    return kExitCheckFailed;
  }
  const json answer = hit->result.value("answer", json::object());
  const json reason = answer.value("reason", json::object());
  json entry;
  for (const auto& t : reason.value("tasks", json::array()))
    if (t.is_object() && t.value("task", std::string()) == a.task) entry = t;
  if (a.json) {
    std::cout << json({{"seq", hit->seq},
                       {"vtime_ns", hit->vtime},
                       {"request", hit->request},
                       {"agent", hit->result.value("agent", std::string())},
                       {"task", a.task},
                       {"policy", hit->result.value("policy", std::string())},
                       {"task_reason", entry},
                       {"reason", reason}})
                     .dump()
              << "\n";
    return kExitOk;
  }
  std::printf("%s: started by the %s at t = %.3f s (action_result seq %llu, request %s)\n",
              a.task.c_str(), hit->result.value("agent", std::string("?")).c_str(),
              static_cast<double>(hit->vtime) / 1e9, static_cast<unsigned long long>(hit->seq),
              hit->request.c_str());
  std::printf("  policy:    %s\n", hit->result.value("policy", std::string("?")).c_str());
  if (!entry.is_null()) {
    std::printf("  rule:      %s\n", entry.value("rule", std::string("?")).c_str());
    std::printf("  agent:     %s\n", entry.value("agent", json()).dump().c_str());
    std::printf("  capable:   %s\n", entry.value("capable", json()).dump().c_str());
    if (entry.contains("capable_available"))
      std::printf("  capable and available: %s\n", entry["capable_available"].dump().c_str());
    std::printf("  expected durations (s): %s\n", entry.value("durations", json()).dump().c_str());
    if (entry.contains("planned_finish_s"))
      std::printf("  planned finish: %.3f s\n", entry["planned_finish_s"].get<double>());
  }
  if (reason.contains("available"))
    std::printf("  available agents: %s\n", reason["available"].dump().c_str());
  if (reason.contains("workload")) {
    const json& w = reason["workload"];
    std::printf("  workload (%s): W = %.4f, limit %.3f, excess X = %.4f (cap %.3f), over: %s\n",
                w.value("variant", std::string("?")).c_str(), w.value("W", 0.0),
                w.value("limit", 0.0), w.value("excess", 0.0), w.value("excess_cap", 0.0),
                w.value("over", false) ? "yes" : "no");
  }
  if (reason.contains("rule"))
    std::printf("  rule of the decision: %s\n", reason["rule"].get<std::string>().c_str());
  if (reason.contains("plan_makespan_s"))
    std::printf("  plan makespan: %.3f s, plan violation %.4f\n",
                reason["plan_makespan_s"].get<double>(), reason.value("plan_violation", 0.0));
  return kExitOk;
}

int RunSummary(const AllocArgs& a) {
  auto d = LoadRunChart(a);
  if (!d.ok()) {
    std::cerr << "allocation summary: " << d.status().ToString() << "\n";
    return kExitUsage;
  }
  const alloc::Instance& inst = d->setup.instance;
  alloc::SimOptions so;
  so.policy = alloc::Policy::kSequential;
  auto seq = alloc::Simulate(inst, so);
  if (!seq.ok()) {
    std::cerr << "allocation summary: sequential baseline: " << seq.status().ToString() << "\n";
    return kExitCheckFailed;
  }
  const double lb = alloc::LowerBound(inst);
  std::map<std::string, double> busy;
  for (const auto& b : d->bars) busy[b.agent] += b.end_s - b.start_s;
  if (a.json) {
    json bars = json::array();
    for (size_t i = 0; i < d->bars.size(); ++i) {
      const auto& b = d->bars[i];
      json row = {{"task", b.task}, {"agent", b.agent}, {"start_s", b.start_s}, {"end_s", b.end_s}};
      if (b.agent == d->setup.human_id) {  // the worker's energy: measured mean or profile
        row["energy"] = d->intervals[i].energy;
        row["energy_samples"] = d->intervals[i].samples;
      }
      bars.push_back(row);
    }
    std::cout << json({{"title", d->title},
                       {"finished", d->finished},
                       {"tasks", bars},
                       {"makespan_s", d->makespan_s},
                       {"sequential_makespan_s", seq->makespan_s},
                       {"lower_bound_s", lb},
                       {"busy_s", busy},
                       {"eq5_peak", d->ws.eq5_peak},
                       {"peak_excess", d->ws.peak_excess},
                       {"time_over_eq5_s", d->ws.time_over_eq5_s},
                       {"time_over_excess_s", d->ws.time_over_excess_s},
                       {"excess_violation", d->ws.excess_violation},
                       {"duration_updates", d->duration_updates}})
                     .dump()
              << "\n";
    return kExitOk;
  }
  std::printf("%s\n%-5s %-6s %9s %9s %8s  %s\n", d->title.c_str(), "task", "agent", "start_s",
              "end_s", "dur_s", "energy (worker: measured mean of n samples, or profile)");
  for (size_t i = 0; i < d->bars.size(); ++i) {
    const auto& b = d->bars[i];
    std::printf("%-5s %-6s %9.3f %9.3f %8.3f", b.task.c_str(), b.agent.c_str(), b.start_s, b.end_s,
                b.end_s - b.start_s);
    if (b.agent == d->setup.human_id) {
      const auto& iv = d->intervals[i];
      if (iv.samples > 0)
        std::printf("  %.4f (n=%lld)", iv.energy, static_cast<long long>(iv.samples));
      else
        std::printf("  %.4f (profile)", iv.energy);
    }
    std::printf("\n");
  }
  int per_agent = 0;
  for (const auto& [agent, t] : busy) {
    int n = 0;
    for (const auto& b : d->bars) n += b.agent == agent;
    std::printf("%s: %d tasks, busy %.3f s\n", agent.c_str(), n, t);
    per_agent += n;
  }
  std::printf("tasks done: %d of %zu\n", per_agent, inst.tasks.size());
  std::printf("makespan: %.3f s%s\n", d->makespan_s, d->finished ? "" : " (so far: unfinished)");
  std::printf("sequential makespan (expected durations, same instance): %.3f s", seq->makespan_s);
  if (seq->makespan_s > 0)
    std::printf(" (gain %.1f %%)", 100.0 * (1.0 - d->makespan_s / seq->makespan_s));
  std::printf("\nlower bound (same instance): %.3f s\n", lb);
  std::printf(
      "workload: peak W (Eq. 5) %.4f, time with W > 0: %.3f s; peak excess X %.4f "
      "(cap %.3f), time with X > cap: %.3f s, violation %.4f\n",
      d->ws.eq5_peak, d->ws.time_over_eq5_s, d->ws.peak_excess, inst.workload.excess_cap,
      d->ws.time_over_excess_s, d->ws.excess_violation);
  std::printf("duration updates (from the allocation results): %zu\n", d->duration_updates.size());
  for (const auto& u : d->duration_updates)
    std::printf("  t=%8.3f s  %-4s %-6s observed %7.3f s, expected %7.3f -> %7.3f s (seq %llu)\n",
                u.value("vtime_s", 0.0), u.value("task", std::string("?")).c_str(),
                u.value("agent", std::string("?")).c_str(), u.value("observed_s", 0.0),
                u.value("expected_before_s", 0.0), u.value("expected_after_s", 0.0),
                static_cast<unsigned long long>(u.value("seq", uint64_t{0})));
  return kExitOk;
}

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

// --data-dir as given, else the running daemon's (--socket or the default socket).
bool ResolveDataDir(AllocArgs* a, int* exit_code) {
  if (!a->data_dir.empty()) return true;
  a->data_dir = DaemonDataDir(a->socket, exit_code);
  return !a->data_dir.empty();
}

// kind: "gantt" or "workload".
int RunChart(const AllocArgs& a, const std::string& kind) {
  if (!a.from_sim) {
    if (a.data_dir.empty()) {
      std::cerr << kind << ": give --data-dir DIR (a daemon run's log) or --from-sim\n";
      return kExitUsage;
    }
    auto d = LoadRunChart(a);
    if (!d.ok()) {
      std::cerr << kind << ": " << d.status().ToString() << "\n";
      return kExitUsage;
    }
    const double limit = d->setup.instance.workload.limit;
    std::vector<std::string> agents;
    for (const auto& ag : d->setup.instance.agents) agents.push_back(ag.id);
    if (!a.svg.empty()) {
      std::ofstream f(a.svg);
      f << (kind == "gantt" ? alloc::GanttSvg(agents, d->bars, d->title)
                            : alloc::WorkloadSvg(d->curve, limit, d->title, true));
      if (!f) {
        std::cerr << kind << ": cannot write " << a.svg << "\n";
        return kExitUsage;
      }
    }
    if (kind == "gantt") {
      std::printf("%s: makespan %.3f s\n", d->title.c_str(), d->makespan_s);
      for (const auto& b : d->bars)
        std::printf("%-5s %-6s %8.3f %8.3f\n", b.task.c_str(), b.agent.c_str(), b.start_s, b.end_s);
    } else {
      std::printf("%s\n%10s %8s %8s %8s\n", d->title.c_str(), "t_s", "E", "W", "X");
      for (const auto& p : d->curve)
        std::printf("%10.3f %8.3f %8.3f %8.3f\n", p.t_s, p.energy, p.eq5, p.excess);
    }
    return kExitOk;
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
    c->add_option("--data-dir", args->data_dir,
                  "a daemon's data directory: chart its last run from the log");
    c->add_option("--socket", args->socket,
                  "without --data-dir: the running daemon whose run to chart (default "
                  "socket as for hrcctl status)");
    c->add_option("--config", args->config, "config directory")->capture_default_str();
    c->add_option("--cell", args->cell, "cell name")->capture_default_str();
    c->add_option("--policy", args->policy, "greedy | sequential | planned")->capture_default_str();
    c->add_option("--limit", args->limit,
                  "workload limit E_L (--from-sim; --data-dir takes the run's e_limit)")
        ->capture_default_str();
    c->add_option("--seed", args->seed, "simulation seed")->capture_default_str();
    c->add_option("--noise", args->noise, "duration noise (0 = expected durations)")
        ->capture_default_str();
    c->add_option("--svg", args->svg, "write the chart as SVG");
    std::string k = kind;
    c->callback([args, exit_code, k] {
      if (!args->from_sim && !ResolveDataDir(args.get(), exit_code)) return;
      *exit_code = RunChart(*args, k);
    });
  }

  auto* why = app.add_subcommand(
      "why",
      "Why a task went to its agent: the allocation decision that started it, from a "
      "run's log (--data-dir DIR, or the running daemon's: --socket / the default socket)");
  why->add_option("task", args->task, "task id, e.g. T20")->required();
  why->add_option("--data-dir", args->data_dir, "the daemon's data directory");
  why->add_option("--socket", args->socket, "without --data-dir: ask this running daemon");
  why->add_flag("--json", args->json, "JSON output");
  why->callback([args, exit_code] {
    if (ResolveDataDir(args.get(), exit_code)) *exit_code = RunWhy(*args);
  });

  auto* al2 = app.add_subcommand("allocation", "Allocation reports of a run");
  al2->require_subcommand(1);
  auto* sum = al2->add_subcommand(
      "summary",
      "Who did which task, makespan against the sequential baseline and the lower "
      "bound, peak workload and time over the limit (--data-dir DIR or a running daemon)");
  sum->add_option("--data-dir", args->data_dir, "the daemon's data directory");
  sum->add_option("--socket", args->socket, "without --data-dir: ask this running daemon");
  sum->add_option("--config", args->config,
                  "config directory, when the run records no allocation config section")
      ->capture_default_str();
  sum->add_option("--cell", args->cell, "cell name, likewise")->capture_default_str();
  sum->add_flag("--json", args->json, "JSON output");
  sum->callback([args, exit_code] {
    if (ResolveDataDir(args.get(), exit_code)) *exit_code = RunSummary(*args);
  });
}

}  // namespace

HRC_CTL_COMMANDS(50, AddAllocCommands);

}  // namespace hrc::ctl
