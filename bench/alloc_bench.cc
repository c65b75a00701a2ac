// bench/alloc_bench.cc — issue 5's benchmark: per instance and policy, the makespan, its
// gap to the exact optimum (where the reference solved it) and to the lower bound, idle
// times, the share of time both agents work, the worker's workload, and time per decision.
//
// Instances: the crusher cell (config/cells/crusher, durations calibrated — see
// docs/allocation.md), every *.json under --instances DIR (the instance JSON of
// docs/allocation.md), and the seeded generator: 10–100 tasks, three precedence densities,
// three robot slow-down factors, two shares of robot-incapable tasks, ten seeds each.
//
// Study A (makespan): generated instances without a workload limit, so all three policies
//   optimise the same thing; exact reference on sizes 10/20 (seeds 1–3) and 30 (seed 1).
// Study B (workload): generated instances at E_L = 0.2 with the planned policy's
//   constraint, exact reference under the same constraint, sizes 10 and 20, five seeds.
// Baselines in the same process: the lower bound and the exact optimum for makespan, the
// greedy decision for decision time; ratios printed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "plugins/allocation/adapter.h"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/exact.h"
#include "plugins/allocation/instance.h"
#include "plugins/allocation/planner.h"
#include "plugins/allocation/sim.h"

using namespace hrc::alloc;
using Clock = std::chrono::steady_clock;

namespace {

struct Args {
  bool quick = false;
  std::string filter, json_out, instances_dir;
  double exact_limit_s = 10;
  // Node budget per exact solve: what normally stops an unproven search first, so the
  // reference is the same on any machine; 16M nodes take at most 5-7 s here, and the
  // longest proofs we measured took 9.3M nodes (docs/performance.md). The wall limit
  // stays as the cap.
  int64_t exact_nodes = 16'000'000;
  int seeds = 10;  // per (family, size) in study A
};

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct PolicyRow {
  double makespan = 0, idle_h = 0, idle_r = 0, both = 0, w_peak = 0, w_end = 0, over_eq5 = 0,
         over_x = 0, x_peak = 0, violation = 0;
  double first_decision_ms = 0, mean_decision_ms = 0;
  int decisions = 0;
};

struct Row {
  std::string family, name;
  int n = 0;
  double lb = 0;
  bool exact_run = false, exact_opt = false, exact_feasible = false;
  double exact = 0, exact_bound = 0, exact_s = 0;
  int64_t exact_nodes = 0;
  std::map<std::string, PolicyRow> pol;
};

// Where the benchmark's wall time goes (printed at the end).
struct Phases {
  std::map<std::string, double> sim_s;  // per policy: the simulated runs
  double retime_s = 0;                  // re-running the first decisions for their time
  double exact_s = 0;
  int exact_runs = 0, exact_node_stops = 0, exact_wall_stops = 0;
};
Phases g_phases;

PolicyRow RunPolicy(const Instance& inst, Policy p, int iterations) {
  const auto t_sim = Clock::now();
  SimOptions o;
  o.policy = p;
  o.record = true;
  o.budget.iterations = iterations;
  auto r = Simulate(inst, o);
  PolicyRow out;
  if (!r.ok()) {
    std::fprintf(stderr, "%s %s: %s\n", inst.name.c_str(), PolicyName(p),
                 r.status().ToString().c_str());
    std::exit(2);
  }
  out.makespan = r->makespan_s;
  out.idle_h = r->idle_s[0];
  out.idle_r = r->idle_s[1];
  out.both = r->both_busy_share;
  out.w_peak = r->final_workload.eq5_peak;
  out.w_end = Eq5(r->final_workload);
  out.over_eq5 = r->final_workload.time_over_eq5_s;
  out.over_x = r->final_workload.time_over_excess_s;
  out.x_peak = r->final_workload.peak_excess;
  out.violation = r->excess_violation;
  out.decisions = r->decisions;
  const auto t_retime = Clock::now();
  g_phases.sim_s[PolicyName(p)] += Seconds(t_sim, t_retime);
  // Time per decision: re-run the first recorded requests (JSON in, JSON out, as the
  // plugin) and check they replay identically. The first has every task remaining.
  double total = 0;
  const std::size_t timed = std::min<std::size_t>(r->requests.size(), 3);
  for (std::size_t i = 0; i < timed; ++i) {
    auto t0 = Clock::now();
    auto d = DecideJson(r->requests[i]);
    auto t1 = Clock::now();
    if (!d.ok() || d->dump() != r->decisions_json[i].dump()) {
      std::fprintf(stderr, "%s: decision %zu did not replay identically\n", inst.name.c_str(), i);
      std::exit(1);
    }
    total += Seconds(t0, t1);
    if (i == 0) out.first_decision_ms = 1e3 * Seconds(t0, t1);
  }
  out.mean_decision_ms = timed ? 1e3 * total / static_cast<double>(timed) : 0;
  g_phases.retime_s += Seconds(t_retime, Clock::now());
  return out;
}

int64_t g_exact_nodes = 0;  // Args::exact_nodes

void Exact(Row& row, const Instance& inst, double limit_s, bool constrained, double ub) {
  ExactOptions eo;
  eo.time_limit_s = limit_s;
  eo.node_limit = g_exact_nodes;
  eo.workload_constraint = constrained;
  eo.initial_upper_bound = ub;
  auto t0 = Clock::now();
  ExactResult ex = SolveExact(ProblemFromInstance(inst), eo);
  row.exact_s = Seconds(t0, Clock::now());
  row.exact_nodes = ex.nodes;
  g_phases.exact_s += row.exact_s;
  ++g_phases.exact_runs;
  if (!ex.optimal)
    ++(ex.nodes >= eo.node_limit ? g_phases.exact_node_stops : g_phases.exact_wall_stops);
  row.exact_run = true;
  row.exact_opt = ex.optimal;
  row.exact_feasible = ex.feasible;
  row.exact = ex.makespan;
  row.exact_bound = std::max(ex.bound, row.lb);
}

const int kIterations = 4000;

Row RunInstance(const std::string& family, const Instance& inst, bool exact, double limit_s,
                bool constrained) {
  Row row;
  row.family = family;
  row.name = inst.name;
  row.n = static_cast<int>(inst.tasks.size());
  row.lb = LowerBound(inst);
  for (Policy p : {Policy::kSequential, Policy::kGreedy, Policy::kPlanned})
    row.pol[PolicyName(p)] = RunPolicy(inst, p, kIterations);
  if (exact) {
    // The planned makespan is a valid upper bound only when its schedule is feasible.
    const PolicyRow& pl = row.pol["planned"];
    double ub = (!constrained || pl.violation <= 1e-9) ? pl.makespan : 0;
    Exact(row, inst, limit_s, constrained, ub);
  }
  return row;
}

double Gap(double v, double ref) { return ref > 0 ? 100.0 * (v / ref - 1.0) : 0; }

std::string Pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%+.2f%%", v);
  return b;
}

struct Agg {
  int n = 0, with_opt = 0;
  double g_lb = 0, p_lb = 0, s_lb = 0, g_opt = 0, p_opt = 0, closed_num = 0, closed_den = 0,
         closed_lb_num = 0, closed_lb_den = 0;
  int opt_proven = 0;
};

}  // namespace

// --budget (docs/performance.md, "Allocation: the budget and the incumbent"): the planned
// policy's default budget and the incumbent plan carried in the short form.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double Pctile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// The crusher model's loop on the short args (the plugin's path under hrcd): at each
// instant every idle agent asks, human first; time moves to the next expected completion.
double DriveShort(const AllocSetup& s, std::vector<double>* ms_per_request) {
  const Instance& inst = s.instance;
  struct T {
    std::string status = "pending", by = "none";
    int64_t started = 0, ended = 0;
  };
  std::vector<T> ts(inst.tasks.size());
  auto dur = [&](std::size_t i, const std::string& who) {
    const std::string& id = who == "human" ? s.human_id : s.robot_id;
    for (std::size_t k = 0; k < inst.agents.size(); ++k)
      if (inst.agents[k].id == id) return std::llround(*inst.tasks[i].duration[k] * 1000);
    return 0ll;
  };
  int64_t now = 0;
  for (int guard = 0; guard < 10000; ++guard) {
    for (const char* agent : {"human", "robot"}) {
      bool busy = false;
      for (const auto& t : ts) busy = busy || t.status == agent;
      if (busy) continue;
      nlohmann::json a = {{"agent", agent},
                          {"now", now},
                          {"status", nlohmann::json::object()},
                          {"by", nlohmann::json::object()},
                          {"started", nlohmann::json::object()},
                          {"ended", nlohmann::json::object()}};
      for (std::size_t i = 0; i < ts.size(); ++i) {
        const std::string& id = inst.tasks[i].id;
        a["status"]["status_" + id] = ts[i].status;
        a["by"]["by_" + id] = ts[i].by;
        a["started"]["started_" + id] = ts[i].started;
        a["ended"]["ended_" + id] = ts[i].ended;
      }
      auto t0 = Clock::now();
      auto r = AllocateShort(s, a);
      if (ms_per_request) ms_per_request->push_back(1e3 * Seconds(t0, Clock::now()));
      if (!r.ok()) {
        std::fprintf(stderr, "drive: %s\n", r.status().ToString().c_str());
        std::exit(2);
      }
      if ((*r)["decision"] != "start") continue;
      for (std::size_t i = 0; i < ts.size(); ++i)
        if (inst.tasks[i].id == (*r)["task"]) ts[i] = {agent, agent, now, 0};
    }
    int64_t next = INT64_MAX;
    for (std::size_t i = 0; i < ts.size(); ++i)
      if (ts[i].status == "human" || ts[i].status == "robot")
        next = std::min<int64_t>(next, ts[i].started + dur(i, ts[i].status));
    if (next == INT64_MAX) break;
    now = next;
    for (std::size_t i = 0; i < ts.size(); ++i)
      if ((ts[i].status == "human" || ts[i].status == "robot") &&
          ts[i].started + dur(i, ts[i].status) == now)
        ts[i].status = "done", ts[i].ended = now;
  }
  return static_cast<double>(now) / 1000.0;
}

int BudgetStudy() {
  std::printf("# Planned: budget per decision and the incumbent plan (placements default %lld)\n",
              static_cast<long long>(PlannerBudget{}.placements));
  auto cell = LoadCell(std::string(HRC_SOURCE_DIR) + "/config", "crusher");
  if (!cell.ok()) return 2;
  // 1. Time per decision at the default budget: every recorded request of a planned run,
  //    re-timed JSON in -> JSON out, beside greedy on the same requests.
  std::printf(
      "\n| instance | tasks | decisions | planned p50 ms | planned p99 ms | planned max ms |"
      " planned CPU p50 ms | planned CPU p99 ms | greedy p50 ms | ratio p50 |"
      " placements per decision |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::pair<std::string, Instance>> timed;
  for (double lim : {0.4, 0.25}) {
    WorkloadParams wp;
    wp.limit = lim;
    Instance inst = *InstanceFromCell(*cell, wp);
    char n[32];
    std::snprintf(n, sizeof n, "crusher-EL%.2f", lim);
    timed.push_back({n, inst});
  }
  for (int seed = 1; seed <= 2; ++seed) {
    GeneratorParams g;
    g.tasks = 100;
    g.density = 0.3;
    g.robot_slowdown = 1.5;
    g.robot_incapable_share = 0.1;
    g.seed = static_cast<uint64_t>(seed);
    g.workload.limit = 10;
    Instance inst = Generate(g);
    timed.push_back({"gen100-d0.3-s" + std::to_string(seed), inst});
  }
  for (const auto& [name, inst] : timed) {
    SimOptions o;
    o.policy = Policy::kPlanned;
    o.record = true;
    auto r = Simulate(inst, o);
    if (!r.ok()) return 2;
    std::vector<double> pm, gm, cpu;
    double placements = 0;
    for (const auto& req : r->requests) {
      auto t0 = Clock::now();
      const double c0 = ThreadCpuMs();
      auto d = DecideJson(req);
      cpu.push_back(ThreadCpuMs() - c0);
      pm.push_back(1e3 * Seconds(t0, Clock::now()));
      if (d.ok()) placements += (*d)["reason"].value("placements", 0.0);
      nlohmann::json g = req;
      g["policy"] = "greedy";
      t0 = Clock::now();
      auto dg = DecideJson(g);
      gm.push_back(1e3 * Seconds(t0, Clock::now()));
      (void)dg;
    }
    std::printf("| %s | %zu | %zu | %.1f | %.1f | %.1f | %.1f | %.1f | %.3f | %.0f | %.0f |\n",
                name.c_str(), inst.tasks.size(), pm.size(), Pctile(pm, 0.5), Pctile(pm, 0.99),
                Pctile(pm, 1.0), Pctile(cpu, 0.5), Pctile(cpu, 0.99), Pctile(gm, 0.5),
                Pctile(pm, 0.5) / std::max(1e-9, Pctile(gm, 0.5)),
                placements / std::max<double>(1, static_cast<double>(pm.size())));
  }
  // 2. The 28-task crusher: the default budget against 250x the old default's iterations.
  std::printf(
      "\n| instance | budget | first plan s | simulated run s | vs 250x |\n"
      "|---|---|---|---|---|\n");
  for (double lim : {0.25, 0.4}) {
    WorkloadParams wp;
    wp.limit = lim;
    Instance inst = *InstanceFromCell(*cell, wp);
    struct B {
      const char* name;
      PlannerBudget b;
    };
    PlannerBudget old_b;
    old_b.iterations = 4000;
    old_b.placements = 0;
    PlannerBudget big = old_b;
    big.iterations = 250 * 4000;
    std::vector<B> bs = {{"old default: 4000 iterations", old_b},
                         {"new default", PlannerBudget{}},
                         {"250x: 1000000 iterations", big}};
    std::vector<std::pair<double, double>> res;
    for (const auto& b : bs) {
      Request req = [&] {
        Request q;
        q.policy = Policy::kPlanned;
        q.seed = 1;
        q.workload = inst.workload;
        for (const auto& ag : inst.agents) q.agents.push_back({ag.id, ag.kind, true, "", 0});
        for (const auto& t : inst.tasks) {
          RequestTask rt;
          rt.id = t.id;
          for (int pq : t.preds) rt.after.push_back(inst.tasks[pq].id);
          rt.status = rt.after.empty() ? TaskStatus::kReady : TaskStatus::kBlocked;
          rt.duration = t.duration;
          rt.energy = t.energy;
          q.tasks.push_back(rt);
        }
        q.budget = b.b;
        return q;
      }();
      auto d = Decide(req);
      SimOptions o;
      o.policy = Policy::kPlanned;
      o.budget = b.b;
      auto r = Simulate(inst, o);
      res.push_back({d.ok() ? d->predicted_makespan_s : 0, r.ok() ? r->makespan_s : 0});
    }
    for (std::size_t k = 0; k < bs.size(); ++k)
      std::printf("| crusher-EL%.2f | %s | %.1f | %.1f | %+.1f%% |\n", lim, bs[k].name,
                  res[k].first, res[k].second, Gap(res[k].second, res.back().second));
  }
  // 3. Offline (the simulator passes each decision's plan on) against the short form under
  //    the plugin's path, with and without the incumbent, at the old and the new default.
  std::printf(
      "\n| instance | budget | offline (simulator) s | short form, incumbent carried s |"
      " short form, each re-plan from scratch s | requests | p99 ms per request "
      "(carried) |\n|---|---|---|---|---|---|---|\n");
  for (double lim : {0.4, 0.25})
    for (int nb = 0; nb < 2; ++nb) {
      WorkloadParams wp;
      wp.limit = lim;
      Instance inst = *InstanceFromCell(*cell, wp);
      PlannerBudget b;
      if (nb == 0) b.iterations = 4000, b.placements = 0;
      SimOptions o;
      o.policy = Policy::kPlanned;
      o.budget = b;
      auto off = Simulate(inst, o);
      double drive[2];
      std::vector<double> ms;
      for (int carry = 1; carry >= 0; --carry) {
        auto s = SetupFromInstance(
            inst, {{"policy", "planned"},
                   {"e_limit", lim},
                   {"learn_durations", false},
                   {"carry_incumbent", carry == 1},
                   {"budget", {{"iterations", b.iterations}, {"placements", b.placements}}}});
        if (!s.ok()) return 2;
        drive[carry] = DriveShort(*s, carry ? &ms : nullptr);
      }
      std::printf("| crusher-EL%.2f | %s | %.1f | %.1f | %.1f | %zu | %.1f |\n", lim,
                  nb == 0 ? "old default (4000 iterations)" : "new default",
                  off.ok() ? off->makespan_s : 0, drive[1], drive[0], ms.size(), Pctile(ms, 0.99));
    }
  return 0;
}

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--budget") return BudgetStudy();
  for (int i = 1; i < argc; ++i) {
    std::string s = argv[i];
    if (s == "--quick")
      a.quick = true;
    else if (s == "--filter" && i + 1 < argc)
      a.filter = argv[++i];
    else if (s == "--json" && i + 1 < argc)
      a.json_out = argv[++i];
    else if (s == "--instances" && i + 1 < argc)
      a.instances_dir = argv[++i];
    else if (s == "--exact-limit" && i + 1 < argc)
      a.exact_limit_s = std::atof(argv[++i]);
    else if (s == "--exact-nodes" && i + 1 < argc)
      a.exact_nodes = std::max<int64_t>(1, std::atoll(argv[++i]));
    else if (s == "--seeds" && i + 1 < argc)
      a.seeds = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr,
                   "usage: alloc_bench [--quick] [--filter SUBSTR] [--json FILE] "
                   "[--instances DIR] [--exact-limit S] [--exact-nodes N] [--seeds N]\n");
      return 2;
    }
  }
  g_exact_nodes = a.exact_nodes;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const auto t_all = Clock::now();
  const std::clock_t cpu0 = std::clock();
  std::vector<Row> rows;

  // --- Crusher: the paper's figures beside ours (calibration, not reproduction) ---
  std::printf("# Crusher unit (paper 001), durations of our own calibrated to greedy's gain\n");
  std::printf(
      "| E_L | policy | makespan s | vs sequential | paper | human idle s | robot idle s |"
      " both busy | W end | W peak | time W>0 s | X peak | time X>X_max s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  auto cell = LoadCell(std::string(HRC_SOURCE_DIR) + "/config", "crusher");
  if (!cell.ok()) {
    std::fprintf(stderr, "%s\n", cell.status().ToString().c_str());
    return 2;
  }
  for (double lim : {0.4, 0.25}) {
    WorkloadParams wp;
    wp.limit = lim;
    Instance inst = *InstanceFromCell(*cell, wp);
    char fam[32];
    std::snprintf(fam, sizeof fam, "crusher-EL%.2f", lim);
    inst.name = fam;
    Row row = RunInstance(fam, inst, true, a.exact_limit_s, false);
    const double seq = row.pol["sequential"].makespan;
    for (const char* p : {"sequential", "greedy", "planned"}) {
      const PolicyRow& r = row.pol[p];
      const char* paper = std::strcmp(p, "greedy") ? "" : (lim > 0.3 ? "-31%" : "-34%");
      std::printf(
          "| %.2f | %s | %.1f | %+.1f%% | %s | %.1f | %.1f | %.0f%% | %.3f | %.3f | %.1f | %.2f | "
          "%.1f |\n",
          lim, p, r.makespan, Gap(r.makespan, seq), paper, r.idle_h, r.idle_r, 100 * r.both,
          r.w_end, r.w_peak, r.over_eq5, r.x_peak, r.over_x);
    }
    std::printf("| %.2f | exact (makespan only) | %.1f%s | %+.1f%% | | | | | | | | | |\n", lim,
                row.exact, row.exact_opt ? "" : " (not proven)", Gap(row.exact, seq));
    std::printf("| %.2f | lower bound | %.1f | %+.1f%% | | | | | | | | | |\n", lim, row.lb,
                Gap(row.lb, seq));
    // The constrained reference: the best schedule that keeps X(t) <= X_max.
    Row rc = row;
    Exact(rc, inst, a.exact_limit_s, true,
          row.pol["planned"].violation <= 1e-9 ? row.pol["planned"].makespan : 0);
    char ex[64];
    if (rc.exact_feasible)
      std::snprintf(ex, sizeof ex, "%.1f%s", rc.exact, rc.exact_opt ? "" : " (not proven)");
    else
      std::snprintf(ex, sizeof ex, "%s", rc.exact_opt ? "infeasible" : "none found in limit");
    std::printf("| %.2f | exact with X<=X_max | %s | %+.1f%% | | | | | | | | | |\n", lim, ex,
                rc.exact_feasible ? Gap(rc.exact, seq) : 0.0);
    rows.push_back(row);
  }

  // --- instance files ---
  if (!a.instances_dir.empty()) {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(a.instances_dir))
      if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream in(f);
      auto inst = InstanceFromJson(nlohmann::json::parse(in, nullptr, false));
      if (!inst.ok()) {
        std::fprintf(stderr, "%s: %s\n", f.c_str(), inst.status().ToString().c_str());
        return 2;
      }
      rows.push_back(RunInstance("file", *inst, inst->tasks.size() <= 30, a.exact_limit_s, false));
    }
  }

  // --- Study A: generated, makespan only ---
  const std::vector<int> sizes =
      a.quick ? std::vector<int>{10, 20} : std::vector<int>{10, 20, 30, 50, 100};
  const int seeds = a.quick ? 2 : a.seeds;
  const double densities[] = {0.1, 0.3, 0.6}, slowdowns[] = {1.0, 1.5, 2.5}, shares[] = {0.1, 0.4};
  std::map<std::string, Agg> fam_agg;
  std::map<int, std::vector<double>> first_ms;  // size -> planned first-decision times
  std::map<int, std::vector<double>> greedy_first_ms;
  for (double d : densities)
    for (double sl : slowdowns)
      for (double sh : shares) {
        char fam[64];
        std::snprintf(fam, sizeof fam, "d%.1f-slow%.1f-inc%.1f", d, sl, sh);
        if (!a.filter.empty() && std::string(fam).find(a.filter) == std::string::npos) continue;
        for (int n : sizes)
          for (int s = 1; s <= seeds; ++s) {
            GeneratorParams g;
            g.tasks = n;
            g.density = d;
            g.robot_slowdown = sl;
            g.robot_incapable_share = sh;
            g.seed = static_cast<uint64_t>(s);
            g.workload.limit = 1e9;  // study A: no workload limit
            Instance inst = Generate(g);
            bool exact = (n <= 20 && s <= (a.quick ? 1 : 3)) || (n == 30 && s == 1);
            Row row = RunInstance(fam, inst, exact, a.quick ? 2.0 : a.exact_limit_s, false);
            first_ms[n].push_back(row.pol["planned"].first_decision_ms);
            greedy_first_ms[n].push_back(row.pol["greedy"].first_decision_ms);
            Agg& ag = fam_agg[fam];
            ++ag.n;
            const double G = row.pol["greedy"].makespan, P = row.pol["planned"].makespan,
                         S = row.pol["sequential"].makespan;
            ag.g_lb += Gap(G, row.lb);
            ag.p_lb += Gap(P, row.lb);
            ag.s_lb += Gap(S, row.lb);
            ag.closed_lb_num += G - P;
            ag.closed_lb_den += G - row.lb;
            if (row.exact_run && row.exact_opt) {
              ++ag.with_opt;
              ag.g_opt += Gap(G, row.exact);
              ag.p_opt += Gap(P, row.exact);
              ag.closed_num += G - P;
              ag.closed_den += G - row.exact;
            }
            rows.push_back(std::move(row));
          }
      }
  std::printf("\n# Study A: generated instances, makespan only (no workload limit)\n");
  std::printf(
      "| family | instances | solved exactly | greedy vs opt | planned vs opt | greedy gap closed "
      "(opt) |"
      " sequential vs LB | greedy vs LB | planned vs LB | greedy gap closed (LB) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  double all_p_opt = 0, all_num = 0, all_den = 0, all_lb_num = 0, all_lb_den = 0;
  int all_opt = 0;
  for (const auto& [fam, ag] : fam_agg) {
    std::printf(
        "| %s | %d | %d | %+.2f%% | %+.2f%% | %s | %+.1f%% | %+.1f%% | %+.1f%% | %.0f%% |\n",
        fam.c_str(), ag.n, ag.with_opt, ag.with_opt ? ag.g_opt / ag.with_opt : 0,
        ag.with_opt ? ag.p_opt / ag.with_opt : 0,
        ag.closed_den > 1e-9 ? Pct(100 * ag.closed_num / ag.closed_den).c_str() : "greedy optimal",
        ag.s_lb / ag.n, ag.g_lb / ag.n, ag.p_lb / ag.n,
        ag.closed_lb_den > 1e-9 ? 100 * ag.closed_lb_num / ag.closed_lb_den : 100.0);
    all_p_opt += ag.p_opt;
    all_opt += ag.with_opt;
    all_num += ag.closed_num;
    all_den += ag.closed_den;
    all_lb_num += ag.closed_lb_num;
    all_lb_den += ag.closed_lb_den;
  }
  if (all_opt)
    std::printf("\nplanned vs proven optimum, mean over %d instances: %+.2f%% (goal <= 3%%)\n",
                all_opt, all_p_opt / all_opt);
  if (all_den > 0)
    std::printf("greedy's gap to the optimum closed by planned: %.0f%% (goal >= 50%%)\n",
                100 * all_num / all_den);
  if (all_lb_den > 0)
    std::printf("greedy's gap to the lower bound closed by planned: %.0f%%\n",
                100 * all_lb_num / all_lb_den);
  int exact_runs = 0, exact_proven = 0;
  double exact_max_s = 0;
  for (const auto& r : rows)
    if (r.exact_run && r.family != "file" && r.family.rfind("crusher", 0) != 0) {
      ++exact_runs;
      exact_proven += r.exact_opt;
      exact_max_s = std::max(exact_max_s, r.exact_s);
    }
  std::printf("exact reference: %d runs, %d proven optimal, longest %.1f s\n", exact_runs,
              exact_proven, exact_max_s);
  std::printf(
      "\n# Time per decision (JSON in, JSON out), first decision of each run (all tasks "
      "remaining)\n");
  std::printf(
      "| tasks | planned mean ms | planned max ms | greedy mean ms | ratio planned/greedy "
      "|\n|---|---|---|---|---|\n");
  for (const auto& [n, v] : first_ms) {
    double mean = 0, mx = 0, gm = 0;
    for (double x : v) mean += x, mx = std::max(mx, x);
    for (double x : greedy_first_ms[n]) gm += x;
    mean /= static_cast<double>(v.size());
    gm /= static_cast<double>(greedy_first_ms[n].size());
    std::printf("| %d | %.2f | %.2f | %.3f | %.0f |\n", n, mean, mx, gm, gm > 0 ? mean / gm : 0);
  }

  // --- Study B: workload limit as a constraint ---
  std::printf(
      "\n# Study B: generated instances at E_L = 0.2 (planned keeps X <= X_max = 2, r = 0.5)\n");
  std::printf(
      "| family | instances | feasible (exact) | planned above X_max where feasible | greedy above "
      "X_max |"
      " planned mean time X>X_max s | greedy mean time X>X_max s | greedy mean time W>0 s |"
      " planned vs constrained opt | greedy makespan vs planned |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (double d : densities)
    for (double sl : slowdowns)
      for (double sh : shares) {
        char fam[64];
        std::snprintf(fam, sizeof fam, "d%.1f-slow%.1f-inc%.1f", d, sl, sh);
        if (!a.filter.empty() && std::string(fam).find(a.filter) == std::string::npos) continue;
        int cnt = 0, feas = 0, p_bad = 0, g_bad = 0, with_opt = 0;
        double p_over = 0, g_over = 0, g_w = 0, p_gap = 0, g_vs_p = 0;
        for (int n : {10, 20})
          for (int s = 1; s <= (a.quick ? 1 : 5); ++s) {
            GeneratorParams g;
            g.tasks = n;
            g.density = d;
            g.robot_slowdown = sl;
            g.robot_incapable_share = sh;
            g.seed = static_cast<uint64_t>(100 + s);
            g.workload.limit = 0.2;
            Instance inst = Generate(g);
            Row row = RunInstance(fam, inst, true, a.quick ? 2.0 : a.exact_limit_s, true);
            ++cnt;
            const PolicyRow& P = row.pol["planned"];
            const PolicyRow& G = row.pol["greedy"];
            if (row.exact_feasible) {
              ++feas;
              p_bad += P.violation > 1e-9;
              if (row.exact_opt) {
                ++with_opt;
                p_gap += Gap(P.makespan, row.exact);
              }
            }
            g_bad += G.violation > 1e-9;
            p_over += P.over_x;
            g_over += G.over_x;
            g_w += G.over_eq5;
            g_vs_p += Gap(G.makespan, P.makespan);
            rows.push_back(std::move(row));
          }
        std::printf("| %s | %d | %d | %d | %d | %.1f | %.1f | %.1f | %s | %+.1f%% |\n", fam, cnt,
                    feas, p_bad, g_bad, p_over / cnt, g_over / cnt, g_w / cnt,
                    with_opt ? Pct(p_gap / with_opt).c_str() : "-", g_vs_p / cnt);
      }

  if (!a.json_out.empty()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : rows) {
      nlohmann::json j = {
          {"family", r.family}, {"name", r.name}, {"tasks", r.n}, {"lower_bound", r.lb}};
      if (r.exact_run)
        j["exact"] = {{"optimal", r.exact_opt}, {"feasible", r.exact_feasible},
                      {"makespan", r.exact},    {"bound", r.exact_bound},
                      {"seconds", r.exact_s},   {"nodes", r.exact_nodes}};
      for (const auto& [p, v] : r.pol)
        j["policies"][p] = {{"makespan", v.makespan},
                            {"idle_human", v.idle_h},
                            {"idle_robot", v.idle_r},
                            {"both_busy_share", v.both},
                            {"eq5_peak", v.w_peak},
                            {"eq5_end", v.w_end},
                            {"time_eq5_over", v.over_eq5},
                            {"time_excess_over", v.over_x},
                            {"excess_peak", v.x_peak},
                            {"excess_violation", v.violation},
                            {"first_decision_ms", v.first_decision_ms},
                            {"mean_decision_ms", v.mean_decision_ms},
                            {"decisions", v.decisions}};
      out.push_back(j);
    }
    std::ofstream(a.json_out) << out.dump(1) << "\n";
  }
  std::printf(
      "\n# Where the time went (wall s)\n| simulated runs: sequential | greedy | planned |"
      " decision re-timing | exact solves | exact runs | stopped by node budget |"
      " stopped by wall limit |\n|---|---|---|---|---|---|---|---|\n");
  std::printf("| %.1f | %.1f | %.1f | %.1f | %.1f | %d | %d | %d |\n", g_phases.sim_s["sequential"],
              g_phases.sim_s["greedy"], g_phases.sim_s["planned"], g_phases.retime_s,
              g_phases.exact_s, g_phases.exact_runs, g_phases.exact_node_stops,
              g_phases.exact_wall_stops);
  std::printf("exact budget per solve: %lld nodes, at most %.0f s wall\n",
              static_cast<long long>(a.exact_nodes), a.exact_limit_s);
  std::printf("\nwhole benchmark: %.1f s wall, %.1f s CPU (goal < 600 s)\n",
              Seconds(t_all, Clock::now()),
              static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC);
  return 0;
}
