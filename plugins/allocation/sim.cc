// plugins/allocation/sim.cc — discrete-event simulation of an assembly under a policy
// (sim.h). Every decision goes through the same JSON request/decision path as the
// plugin, so what the benchmark measures is what the daemon runs.
#include "plugins/allocation/sim.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "plugins/allocation/duration.h"
#include "plugins/allocation/rng.h"

namespace hrc::alloc {

using nlohmann::json;

namespace {

constexpr double kEps = 1e-9;

struct Running {
  int task = -1;
  double start = 0, expected_end = 0, actual_end = 0;
  bool deviation_checked = false;
};

}  // namespace

Result<SimResult> Simulate(const Instance& inst, const SimOptions& o) {
  HRC_RETURN_IF_ERROR(Validate(inst));
  const int n = static_cast<int>(inst.tasks.size());
  const int m = static_cast<int>(inst.agents.size());
  const int human = inst.HumanIndex();
  Rng rng(o.seed);
  DurationModel dm;
  for (const auto& t : inst.tasks)
    for (int a = 0; a < m; ++a)
      if (t.duration[a]) dm.base[{t.id, inst.agents[a].id}] = *t.duration[a];
  std::map<std::string, int> tidx;
  for (int i = 0; i < n; ++i) tidx[inst.tasks[i].id] = i;

  SimResult res;
  res.limit = inst.workload.limit;
  for (const auto& a : inst.agents) res.agents.push_back(a.id);
  std::vector<bool> done(n, false), started(n, false);
  std::vector<Running> run(m);
  std::vector<double> busy(m, 0);
  WorkloadState ws;
  double now = 0;
  int finished = 0;
  std::optional<Plan> incumbent;
  uint64_t decision_counter = 0;

  auto human_energy = [&]() {
    if (human < 0 || run[human].task < 0) return inst.workload.rest_energy;
    return inst.tasks[run[human].task].energy;
  };
  auto point = [&]() { res.workload.push_back({now, human_energy(), Eq5(ws), ws.excess}); };
  point();
  const int max_decisions = 20 * n + 100;
  while (finished < n) {
    // --- decision at `now` ---
    Request r;
    r.policy = o.policy;
    r.now_s = now;
    r.seed = o.seed * 1000003ull + decision_counter++;
    r.workload = inst.workload;
    r.workload_state = ws;
    r.budget = o.budget;
    r.incumbent = incumbent;
    for (int a = 0; a < m; ++a) {
      RequestAgent ra;
      ra.id = inst.agents[a].id;
      ra.kind = inst.agents[a].kind;
      ra.available = run[a].task < 0;
      if (!ra.available) {
        ra.running_task = inst.tasks[run[a].task].id;
        ra.free_at_s = run[a].expected_end;
      } else {
        ra.free_at_s = now;
      }
      r.agents.push_back(ra);
    }
    for (int i = 0; i < n; ++i) {
      if (done[i]) continue;
      RequestTask t;
      t.id = inst.tasks[i].id;
      for (int q : inst.tasks[i].preds)
        if (!done[q]) t.after.push_back(inst.tasks[q].id);
      t.status = TaskStatus::kBlocked;
      if (t.after.empty()) t.status = TaskStatus::kReady;
      for (int a = 0; a < m; ++a)
        if (run[a].task == i) t.status = TaskStatus::kRunning, t.agent = inst.agents[a].id;
      for (int a = 0; a < m; ++a) t.duration.push_back(Expected(dm, t.id, inst.agents[a].id));
      t.energy = inst.tasks[i].energy;
      r.tasks.push_back(std::move(t));
    }
    json req = ToJson(r);
    auto dj = DecideJson(req);
    if (!dj.ok()) return dj.status().Prefixed("simulate at t=" + std::to_string(now));
    auto dec = DecisionFromJson(*dj);
    if (!dec.ok()) return dec.status();
    ++res.decisions;
    if (res.decisions > max_decisions)
      return Internal("simulate: too many decisions (policy loops)");
    if (o.record) {
      res.requests.push_back(req);
      res.decisions_json.push_back(*dj);
    }
    incumbent = dec->plan;
    for (const auto& s : dec->starts) {
      auto ti = tidx.find(s.task);
      int a = -1;
      for (int k = 0; k < m; ++k)
        if (inst.agents[k].id == s.agent) a = k;
      if (ti == tidx.end() || a < 0 || run[a].task >= 0 || started[ti->second])
        return Internal("simulate: policy started " + s.task + " on " + s.agent + " illegally");
      int i = ti->second;
      for (int q : inst.tasks[i].preds)
        if (!done[q])
          return Internal("simulate: policy started " + s.task + " before its predecessors");
      auto exp = Expected(dm, s.task, s.agent);
      if (!exp) return Internal("simulate: " + s.agent + " cannot do " + s.task);
      double truth = *inst.tasks[i].duration[a];
      double actual = truth * (1 + o.noise * (rng.Unit() + rng.Unit() - 1));
      started[i] = true;
      run[a] = {i, now, now + *exp, now + actual, false};
      res.bars.push_back({s.task, s.agent, now, now + actual});
    }
    bool any_running = false;
    for (const auto& rr : run) any_running = any_running || rr.task >= 0;
    if (!any_running)
      return Internal("simulate: policy " + std::string(PolicyName(o.policy)) +
                      " started nothing with nothing running at t=" + std::to_string(now));
    point();
    // --- next event: a completion, or (planned) an overrun of an expected end ---
    double next = 1e300;
    for (const auto& rr : run) {
      if (rr.task < 0) continue;
      next = std::min(next, rr.actual_end);
      if (o.policy == Policy::kPlanned && !rr.deviation_checked && rr.expected_end > now + kEps &&
          rr.expected_end < rr.actual_end - kEps)
        next = std::min(next, rr.expected_end);
    }
    ws = Advance(ws, human_energy(), next - now, inst.workload);
    for (int a = 0; a < m; ++a)
      if (run[a].task >= 0) busy[a] += next - now;
    now = next;
    for (int a = 0; a < m; ++a) {
      Running& rr = run[a];
      if (rr.task < 0) continue;
      if (rr.actual_end <= now + kEps) {
        done[rr.task] = true;
        ++finished;
        if (o.learn_durations) {
          auto u = Update(dm, inst.tasks[rr.task].id, inst.agents[a].id, rr.actual_end - rr.start);
          if (!u.ok()) return u.status();
          dm = *u;
        }
        rr = Running{};
      } else if (rr.expected_end <= now + kEps) {
        rr.deviation_checked = true;
      }
    }
    point();
  }
  res.makespan_s = now;
  res.final_workload = ws;
  res.excess_violation = ws.excess_violation + ExcessViolationTail(ws, inst.workload);
  for (int a = 0; a < m; ++a) res.idle_s.push_back(now - busy[a]);
  // Share of time every agent is busy: sweep over bar ends.
  std::vector<std::pair<double, int>> ev;
  for (const auto& b : res.bars) {
    ev.push_back({b.start_s, +1});
    ev.push_back({b.end_s, -1});
  }
  std::sort(ev.begin(), ev.end());
  int cnt = 0;
  double last = 0, all = 0;
  for (const auto& [t, d] : ev) {
    if (cnt == m) all += t - last;
    cnt += d;
    last = t;
  }
  res.both_busy_share = now > 0 ? all / now : 0;
  return res;
}

}  // namespace hrc::alloc
