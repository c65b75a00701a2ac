// plugins/allocation/hrc_alloc_main.cc — hrc-alloc, the offline allocation tool (issue 5's
// commands, moved out of hrcctl so that hrcctl links no plugin code; docs/allocation.md,
// "Commands (hrc-alloc)"):
//   hrc-alloc run INSTANCE.yaml|json      every policy on your own instance file: makespans
//                                         and the Gantt chart (docs/allocation.md, "Your
//                                         own instance file")
//   hrc-alloc capability [TASK]           Table III for a task (or every task's C) from config
//   hrc-alloc allocate FILE|-             decide one allocation request JSON, print the decision
//   hrc-alloc gantt --from-sim [...]      Gantt chart (Fig. 8) of a simulated crusher run
//   hrc-alloc workload --from-sim [...]   workload curve (Fig. 9) of a simulated crusher run
//   hrc-alloc gantt|workload --data-dir DIR  the same for the last run in a daemon's log
//   hrc-alloc why TASK --data-dir DIR     the allocation decision that started TASK, and why
//   hrc-alloc summary --data-dir DIR      who did what, makespan vs sequential and the lower
//                                         bound, peak workload, time over the limit
//                                         (also spelled `allocation summary`, as in hrcctl)
// The plugin side sees only api/ and this folder (docs/architecture.md, "Parts and
// arrows"), so a daemon's log is read through hrcctl's own offline commands, run as a
// child process: `hrcctl log dump DIR --json` for the records and `hrcctl replay DIR
// --until SEQ --json` for the final state; `hrcctl status --json` names a running
// daemon's data_dir. hrcctl is --hrcctl PATH, else $HRCCTL, else the hrcctl beside this
// executable, else the one on PATH. The task intervals come from the by_/started_/ended_
// descriptors of the final state, energies and the limit from the run's recorded
// allocation config section.
//
// Exit codes as hrcctl's: 0 ok, 1 the check failed / bad data, 2 usage or I/O error,
// 3 daemon unreachable.
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "plugins/allocation/adapter.h"
#include "plugins/allocation/capability.h"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/charts.h"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/instance_file.h"
#include "plugins/allocation/sim.h"

namespace hrc::alloccli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;
inline constexpr int kExitUsage = 2;

namespace {

using nlohmann::json;

std::string g_hrcctl;  // --hrcctl

// The hrcctl to read logs with: --hrcctl, $HRCCTL, beside this executable, or PATH's.
std::string Hrcctl() {
  if (!g_hrcctl.empty()) return g_hrcctl;
  if (const char* e = std::getenv("HRCCTL"); e && *e) return e;
  std::error_code ec;
  auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    auto sib = self.parent_path() / "hrcctl";
    if (std::filesystem::exists(sib, ec)) return sib.string();
  }
  return "hrcctl";
}

struct Captured {
  int rc = 0;
  std::string out;
};

// Runs hrcctl with `args`; its stdout is captured, its stderr passes through.
Result<Captured> RunHrcctl(const std::vector<std::string>& args) {
  const std::string exe = Hrcctl();
  int fd[2];
  if (pipe(fd) != 0) return Internal(std::string("pipe: ") + std::strerror(errno));
  std::vector<std::string> argv_s = {exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  pid_t pid = fork();
  if (pid < 0) return Internal(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    dup2(fd[1], 1);
    close(fd[0]);
    close(fd[1]);
    execvp(argv[0], argv.data());
    std::fprintf(stderr, "hrc-alloc: cannot run %s: %s (give --hrcctl PATH or set HRCCTL)\n",
                 exe.c_str(), std::strerror(errno));
    _exit(127);
  }
  close(fd[1]);
  Captured c;
  char buf[65536];
  for (;;) {
    ssize_t n = read(fd[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    c.out.append(buf, static_cast<std::size_t>(n));
  }
  close(fd[0]);
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  c.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  if (c.rc == 127) return NotFound("cannot run " + exe + " (give --hrcctl PATH or set HRCCTL)");
  return c;
}

// The data_dir of the daemon on `socket` ("" = hrcctl's default), or "" after saying why
// (with *exit_code set: 3 when no daemon answers, as hrcctl's).
std::string DaemonDataDir(const std::string& socket, int* exit_code) {
  std::vector<std::string> args = {"status", "--json"};
  if (!socket.empty()) args.insert(args.end(), {"--socket", socket});
  auto c = RunHrcctl(args);
  if (!c.ok()) {
    std::fprintf(stderr, "hrc-alloc: %s\n", c.status().ToString().c_str());
    *exit_code = kExitUsage;
    return "";
  }
  if (c->rc != 0) {
    *exit_code = c->rc;
    return "";
  }
  json j = json::parse(c->out, nullptr, false);
  std::string dir = j.is_object() ? j.value("data_dir", std::string()) : std::string();
  if (dir.empty()) {
    std::fprintf(stderr,
                 "hrc-alloc: the daemon's status names no data_dir (an older hrcd?); "
                 "give --data-dir DIR\n");
    *exit_code = kExitCheckFailed;
  }
  return dir;
}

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
// Record types (docs/events.md): run_start, step, action_result; inputs are class 0x01.
constexpr int kRunStart = 0x0301, kStep = 0x0201, kActionResult = 0x0101;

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
  json state;                       // the replayed state at the end of the log
  std::string warning;              // the replay diverged: where
};

// The last run of `dir`: its allocation results (hrcctl log dump) and its final state
// (hrcctl replay --until). Errors name the dir and the seq.
Result<RunLog> ReadRunLog(const std::string& dir) {
  auto dump = RunHrcctl({"log", "dump", dir, "--json"});
  if (!dump.ok()) return dump.status();
  if (dump->rc != 0)
    return InvalidArgument("reading " + dir + ": `hrcctl log dump " + dir + " --json` exited " +
                           std::to_string(dump->rc));
  RunLog out;
  std::map<std::string, bool> issued;  // allocate request ids of the last run
  uint64_t last_seq = 0;
  std::istringstream lines(dump->out);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    json rec = json::parse(line, nullptr, false);
    if (!rec.is_object()) return InvalidArgument(dir + ": hrcctl log dump printed a non-JSON line");
    const uint64_t seq = rec.value("seq", uint64_t{0});
    const int type = rec.value("type", 0);
    last_seq = std::max(last_seq, seq);
    if (!rec.contains("payload") || !rec["payload"].is_object()) continue;
    const json& p = rec["payload"];
    if (type == kRunStart) {
      out = RunLog{};
      out.run_seq = seq;
      issued.clear();
      const json& cell = p.value("config", json::object()).value("cell", json::object());
      const json plugins = cell.value("plugins", json::object());
      std::string id = "hrc.allocation.hfsm";
      for (const auto& route : cell.value("actions", json::array()))
        if (route.is_object() && route.value("match", std::string()).rfind("allocation", 0) == 0)
          id = route.value("plugin", id);
      out.plugin_id = id;
      if (plugins.contains(id)) out.section = plugins[id];
      out.last_vtime = p.value("vtime", int64_t{0});
    } else if (type == kStep) {
      for (const auto& q : p.value("requests", json::array()))
        if (q.is_object() && q.value("action", std::string()) == kAllocAction)
          issued[q.value("id", std::string())] = true;
    } else if ((type >> 8) == 1) {  // an input
      out.last_vtime = p.value("vtime", out.last_vtime);
      if (type == kActionResult && p.value("outcome", std::string()) == "ok") {
        const std::string req = p.value("request", std::string());
        if (issued.count(req))
          out.allocs.push_back(
              {seq, p.value("vtime", int64_t{0}), req, p.value("result", json::object())});
      }
    }
  }
  if (out.run_seq == 0) return InvalidArgument(dir + ": the log has no run_start record");
  uint64_t until = last_seq;
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto rep = RunHrcctl({"replay", dir, "--until", std::to_string(until), "--json"});
    if (!rep.ok()) return rep.status();
    json j = json::parse(rep->out, nullptr, false);
    if (!j.is_object())
      return InvalidArgument("replaying " + dir + ": `hrcctl replay` exited " +
                             std::to_string(rep->rc) + " without a JSON report");
    if (j.contains("state")) {
      out.state = j["state"];
      return out;
    }
    if (!j.contains("divergence") || attempt == 1)
      return InvalidArgument("replaying " + dir + ": no state (exit " + std::to_string(rep->rc) +
                             ")");
    const json& d = j["divergence"];
    const uint64_t at = d.value("seq", uint64_t{0});
    if (at <= 1) return InvalidArgument("replaying " + dir + ": diverged at the first record");
    out.warning = "the replay diverged at seq " + std::to_string(at) + " (" +
                  d.value("message", std::string()) + "); the state used is the one before it";
    until = at - 1;
  }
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

// ---------------------------------------------------------------- run INSTANCE

struct RunArgs {
  std::string file;
  std::vector<std::string> policies;  // empty: all three
  uint64_t seed = 1;
  double noise = 0.0;
  std::string svg;  // prefix: PREFIX-<policy>.svg
  int width = 72;
  bool json = false;
  int iterations = -1;  // -1: PlannerBudget's default
};

// One lane per agent, `width` columns over [0, span]: a bar is its task id padded with
// '-' to its length and closed by '|'; '.' where the agent is idle.
void PrintTextGantt(const std::vector<std::string>& agents,
                    const std::vector<alloc::GanttBar>& bars, double span, int width) {
  std::size_t name_w = 0;
  for (const auto& a : agents) name_w = std::max(name_w, a.size());
  const double scale = span > 0 ? width / span : 0;
  for (const auto& a : agents) {
    std::string lane(static_cast<std::size_t>(width), '.');
    for (const auto& b : bars) {
      if (b.agent != a) continue;
      int c0 = static_cast<int>(b.start_s * scale + 0.5);
      int c1 = std::max(c0 + 1, static_cast<int>(b.end_s * scale + 0.5));
      c1 = std::min(c1, width);
      for (int c = c0; c < c1; ++c) lane[c] = '-';
      for (int k = 0; k < static_cast<int>(b.task.size()) && c0 + k < c1 - 1; ++k)
        lane[c0 + k] = b.task[k];
      if (c1 - 1 >= c0) lane[c1 - 1] = '|';
    }
    std::printf("  %-*s %s\n", static_cast<int>(name_w), a.c_str(), lane.c_str());
  }
  std::printf("  %-*s 0%*s%.1f s\n", static_cast<int>(name_w), "", width - 1, "", span);
}

int RunInstance(const RunArgs& a) {
  auto inst = alloc::LoadInstanceFile(a.file);
  if (!inst.ok()) {
    std::cerr << "hrc-alloc run: " << inst.status().ToString() << "\n";
    return kExitUsage;
  }
  std::vector<alloc::Policy> policies;
  for (const auto& p : a.policies) {
    auto pp = alloc::ParsePolicy(p);
    if (!pp) {
      std::cerr << "hrc-alloc run: --policy '" << p
                << "': expected greedy, sequential or planned\n";
      return kExitUsage;
    }
    policies.push_back(*pp);
  }
  if (policies.empty())
    policies = {alloc::Policy::kSequential, alloc::Policy::kGreedy, alloc::Policy::kPlanned};
  std::vector<std::string> agents;
  for (const auto& ag : inst->agents) agents.push_back(ag.id);
  const double lb = alloc::LowerBound(*inst);
  json out = {{"instance", inst->name},
              {"tasks", inst->tasks.size()},
              {"lower_bound_s", lb},
              {"policies", json::array()}};
  std::vector<std::pair<alloc::Policy, alloc::SimResult>> runs;
  for (auto p : policies) {
    alloc::SimOptions o;
    o.policy = p;
    o.seed = a.seed;
    o.noise = a.noise;
    if (a.iterations >= 0) o.budget.iterations = a.iterations;
    auto r = alloc::Simulate(*inst, o);
    if (!r.ok()) {
      std::cerr << "hrc-alloc run: " << alloc::PolicyName(p) << ": " << r.status().ToString()
                << "\n";
      return kExitCheckFailed;
    }
    if (!a.svg.empty()) {
      const std::string path = a.svg + "-" + alloc::PolicyName(p) + ".svg";
      std::ofstream f(path);
      f << alloc::GanttSvg(r->agents, r->bars,
                           inst->name + ", " + alloc::PolicyName(p) + " (hrc-alloc run)");
      if (!f) {
        std::cerr << "hrc-alloc run: cannot write " << path << "\n";
        return kExitUsage;
      }
    }
    runs.emplace_back(p, std::move(*r));
  }
  double seq_mk = 0;
  for (const auto& [p, r] : runs)
    if (p == alloc::Policy::kSequential) seq_mk = r.makespan_s;
  double span = 0;
  for (const auto& [p, r] : runs) span = std::max(span, r.makespan_s);
  if (a.json) {
    for (const auto& [p, r] : runs) {
      json bars = json::array();
      for (const auto& b : r.bars)
        bars.push_back(
            {{"task", b.task}, {"agent", b.agent}, {"start_s", b.start_s}, {"end_s", b.end_s}});
      out["policies"].push_back({{"policy", alloc::PolicyName(p)},
                                 {"makespan_s", r.makespan_s},
                                 {"time_over_excess_s", r.final_workload.time_over_excess_s},
                                 {"bars", bars}});
    }
    std::cout << out.dump() << "\n";
    return kExitOk;
  }
  std::printf("%s: %zu tasks, agents", inst->name.c_str(), inst->tasks.size());
  for (const auto& ag : inst->agents)
    std::printf(" %s (%s)", ag.id.c_str(), alloc::AgentKindName(ag.kind));
  std::printf(", E_L %.3g\n", inst->workload.limit);
  std::printf("%-12s %11s %14s %16s\n", "policy", "makespan_s", "vs_sequential", "time_X>X_max_s");
  for (const auto& [p, r] : runs) {
    std::printf("%-12s %11.3f", alloc::PolicyName(p), r.makespan_s);
    if (seq_mk > 0)
      std::printf(" %+13.1f%%", 100.0 * (r.makespan_s / seq_mk - 1.0));
    else
      std::printf(" %14s", "");
    std::printf(" %16.3f\n", r.final_workload.time_over_excess_s);
  }
  std::printf("%-12s %11.3f\n", "lower bound", lb);
  for (const auto& [p, r] : runs) {
    std::printf("\n%s: makespan %.3f s\n", alloc::PolicyName(p), r.makespan_s);
    PrintTextGantt(agents, r.bars, span, a.width);
    for (const auto& b : r.bars)
      std::printf("    %-8s %-8s %9.3f %9.3f\n", b.task.c_str(), b.agent.c_str(), b.start_s,
                  b.end_s);
  }
  return kExitOk;
}

void AddRunCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<RunArgs>();
  auto* c = app.add_subcommand(
      "run",
      "Run the policies on your own instance file (YAML or JSON; docs/allocation.md, \"Your "
      "own instance file\"): each policy's makespan and the Gantt chart");
  c->add_option("instance", a->file, "the instance file")->required();
  c->add_option("--policy", a->policies,
                "greedy | sequential | planned (repeat for several; default: all three)");
  c->add_option("--seed", a->seed, "simulation seed (planned's search, duration noise)")
      ->capture_default_str();
  c->add_option("--noise", a->noise, "duration noise (0 = the expected durations)")
      ->capture_default_str();
  c->add_option("--iterations", a->iterations,
                "planned's search budget per decision (default: the plugin's)");
  c->add_option("--svg", a->svg, "also write PREFIX-<policy>.svg Gantt charts");
  c->add_option("--width", a->width, "columns of the text Gantt chart")->capture_default_str();
  c->add_flag("--json", a->json, "JSON output");
  c->callback([a, exit_code] { *exit_code = RunInstance(*a); });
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

  // `summary`, and `allocation summary` as hrcctl spelled it.
  auto add_summary = [&](CLI::App* parent) {
    auto* sum = parent->add_subcommand(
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
  };
  add_summary(&app);
  auto* al2 = app.add_subcommand("allocation", "Allocation reports of a run (as in hrcctl)");
  al2->require_subcommand(1);
  add_summary(al2);
}

}  // namespace
}  // namespace hrc::alloccli

int main(int argc, char** argv) {
  CLI::App app{
      "hrc-alloc — the allocation policies of paper 001 offline: on your own instance file\n"
      "(run), on the cell's config (capability, gantt/workload --from-sim), on one request\n"
      "(allocate), and reports of a daemon run's log (why, summary, gantt/workload\n"
      "--data-dir; the log is read through hrcctl). Exit codes: 0 ok, 1 check failed,\n"
      "2 usage or I/O error, 3 daemon unreachable.",
      "hrc-alloc"};
  app.require_subcommand(1);
  app.add_option("--hrcctl", hrc::alloccli::g_hrcctl,
                 "the hrcctl that reads logs (default: $HRCCTL, the one beside hrc-alloc, PATH)");
  int exit_code = hrc::alloccli::kExitOk;
  hrc::alloccli::AddRunCommand(app, &exit_code);
  hrc::alloccli::AddAllocCommands(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : hrc::alloccli::kExitUsage;
  }
  return exit_code;
}
