// plugins/allocation/exact.cc — branch-and-bound reference (exact.h).
//
// Nodes extend a partial schedule by one (task, agent) whose start is not earlier than
// the previous start (ties: increasing task index), start = max(agent free, predecessors
// finished). Bound at a node: max of the partial makespan, every unscheduled task's
// earliest start + its longest fastest-duration tail, and the fractional two-agent load
// split of the remaining work from the agents' free times. Children are tried best
// finish first; the incumbent starts from the list schedule improved by local search.
#include "plugins/allocation/exact.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace hrc::alloc {
namespace {

constexpr double kEps = 1e-9;

struct Searcher {
  const Problem& p;
  const ExactOptions& o;
  std::chrono::steady_clock::time_point t0;
  ExactResult res;
  std::vector<double> fastest, tail;  // tail: longest path from a task's start, fastest
  std::vector<int> ratio_order;       // two agents: by dur0/dur1 ascending
  // Node state.
  std::vector<double> start, finish, free;
  std::vector<int> agent, missing;
  std::vector<bool> done;
  double human_t = 0, human_x = 0;
  bool stop = false;

  explicit Searcher(const Problem& pr, const ExactOptions& op) : p(pr), o(op) {}

  bool TimeUp() {
    if (res.nodes >= o.node_limit) return true;
    if (o.time_limit_s > 0 && (res.nodes & 1023) == 0) {
      double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (el > o.time_limit_s) return true;
    }
    return false;
  }

  double Bound(double last_start, double partial) {
    double lb = partial;
    // Earliest starts in topological sweep of unscheduled tasks (index order is not
    // topological in general; iterate to a fixpoint over a precomputed topo order).
    std::vector<double> est(p.n, 0);
    double min_free = 1e300;
    for (double f : free) min_free = std::min(min_free, std::max(f, last_start));
    for (int i : topo) {
      if (done[i]) continue;
      double s = std::max({p.ready[i], last_start, min_free});
      for (int q : p.preds[i]) s = std::max(s, done[q] ? finish[q] : est[q] + fastest[q]);
      est[i] = s;
      lb = std::max(lb, s + tail[i]);
    }
    if (p.m == 2) {
      double l0 = std::max(free[0], last_start), l1 = std::max(free[1], last_start);
      double lp;
      for (int i = 0; i < p.n; ++i) {
        if (done[i]) continue;
        if (p.dur[i][1] < 0)
          l0 += p.dur[i][0];
        else if (p.dur[i][0] < 0)
          l1 += p.dur[i][1];
      }
      for (int i : ratio_order)
        if (!done[i]) l1 += p.dur[i][1];
      lp = std::max(l0, l1);
      for (int i : ratio_order) {
        if (done[i]) continue;
        if (l0 >= l1) break;
        double x = std::min(1.0, (l1 - l0) / (p.dur[i][0] + p.dur[i][1]));
        l0 += x * p.dur[i][0];
        l1 -= x * p.dur[i][1];
        lp = std::min(lp, std::max(l0, l1));
      }
      lb = std::max(lb, lp);
    }
    return lb;
  }

  std::vector<int> topo;

  void Dfs(int depth, double last_start, int last_task, double partial) {
    if (stop) return;
    ++res.nodes;
    if (TimeUp()) {
      stop = true;
      return;
    }
    if (depth == p.n) {
      if (!res.feasible || partial < res.makespan - kEps) {
        res.feasible = true;
        res.makespan = partial;
        res.schedule.agent = agent;
        res.schedule.start = start;
        res.schedule.finish = finish;
        res.schedule.makespan = partial;
        res.schedule.violation = 0;
      }
      return;
    }
    if (res.feasible && Bound(last_start, partial) >= res.makespan - kEps) return;
    struct Child {
      int t, a;
      double s, f;
    };
    std::vector<Child> kids;
    for (int i = 0; i < p.n; ++i) {
      if (done[i] || missing[i]) continue;
      double ready = p.ready[i];
      for (int q : p.preds[i]) ready = std::max(ready, finish[q]);
      for (int a = 0; a < p.m; ++a) {
        if (p.dur[i][a] < 0) continue;
        double s = std::max(free[a], ready);
        if (s < last_start - kEps) continue;
        if (std::fabs(s - last_start) <= kEps && i < last_task) continue;
        kids.push_back({i, a, s, s + p.dur[i][a]});
      }
    }
    std::sort(kids.begin(), kids.end(), [](const Child& x, const Child& y) {
      if (x.f != y.f) return x.f < y.f;
      if (x.t != y.t) return x.t < y.t;
      return x.a < y.a;
    });
    for (const Child& c : kids) {
      if (res.feasible && std::max(partial, c.f) >= res.makespan - kEps) continue;
      double ht = human_t, hx = human_x;
      if (c.a == p.human && o.workload_constraint) {
        // Excess along the worker's timeline; prune when it passes the cap.
        double t = human_t, x = human_x;
        auto seg = [&](double e, double dt, bool& over) {
          if (dt <= 0) return;
          double diff = e - p.wp.limit;
          double rate = diff > 0 ? diff : p.wp.recovery_rate * diff;
          x = std::max(0.0, x + rate * dt);
          if (x > p.wp.excess_cap + kEps) over = true;
        };
        bool over = false;
        seg(p.wp.rest_energy, c.s - t, over);
        seg(p.energy[c.t], c.f - c.s, over);
        if (over) continue;
        human_t = c.f;
        human_x = x;
      }
      double fa = free[c.a];
      done[c.t] = true;
      agent[c.t] = c.a;
      start[c.t] = c.s;
      finish[c.t] = c.f;
      free[c.a] = c.f;
      for (int s : p.succs[c.t]) --missing[s];
      Dfs(depth + 1, c.s, c.t, std::max(partial, c.f));
      for (int s : p.succs[c.t]) ++missing[s];
      free[c.a] = fa;
      done[c.t] = false;
      human_t = ht;
      human_x = hx;
      if (stop) return;
    }
  }
};

}  // namespace

ExactResult SolveExact(const Problem& p, const ExactOptions& o) {
  Searcher s(p, o);
  s.t0 = std::chrono::steady_clock::now();
  s.fastest.assign(p.n, 1e300);
  for (int i = 0; i < p.n; ++i)
    for (double d : p.dur[i])
      if (d >= 0) s.fastest[i] = std::min(s.fastest[i], d);
  // Topological order by Kahn, index-smallest first.
  std::vector<int> indeg(p.n);
  for (int i = 0; i < p.n; ++i) indeg[i] = static_cast<int>(p.preds[i].size());
  for (int k = 0; k < p.n; ++k)
    for (int i = 0; i < p.n; ++i)
      if (indeg[i] == 0) {
        s.topo.push_back(i);
        indeg[i] = -1;
        for (int c : p.succs[i]) --indeg[c];
        break;
      }
  s.tail.assign(p.n, 0);
  for (auto it = s.topo.rbegin(); it != s.topo.rend(); ++it) {
    double t = 0;
    for (int c : p.succs[*it]) t = std::max(t, s.tail[c]);
    s.tail[*it] = s.fastest[*it] + t;
  }
  if (p.m == 2) {
    for (int i = 0; i < p.n; ++i)
      if (p.dur[i][0] >= 0 && p.dur[i][1] >= 0) s.ratio_order.push_back(i);
    std::stable_sort(s.ratio_order.begin(), s.ratio_order.end(), [&](int a, int b) {
      return p.dur[a][0] * p.dur[b][1] < p.dur[b][0] * p.dur[a][1];
    });
  }
  s.start.assign(p.n, 0);
  s.finish.assign(p.n, 0);
  s.agent.assign(p.n, -1);
  s.done.assign(p.n, false);
  s.missing.resize(p.n);
  for (int i = 0; i < p.n; ++i) s.missing[i] = static_cast<int>(p.preds[i].size());
  s.free = p.agent_free;
  s.human_t = std::max(p.now, p.human_busy_energy_until);
  s.human_x = p.ws.excess;
  if (o.initial_upper_bound > 0) {
    // A known schedule of this makespan exists: search only for a strictly better one.
    s.res.makespan = o.initial_upper_bound + 1e-7;
    s.res.feasible = true;
    s.res.schedule.makespan = -1;  // marks "not ours"
  }
  double partial = p.now;
  for (double f : p.agent_free) partial = std::max(partial, f);
  const double root = s.Bound(p.now, partial);
  s.Dfs(0, p.now, -1, partial);
  ExactResult& r = s.res;
  r.optimal = !s.stop;
  if (r.schedule.makespan < 0) {  // nothing better than the given bound was found
    r.makespan = o.initial_upper_bound;
    r.schedule = Schedule{};
    r.schedule.makespan = o.initial_upper_bound;
  }
  r.bound = r.optimal ? r.makespan : std::min(root, r.makespan);
  return r;
}

}  // namespace hrc::alloc
