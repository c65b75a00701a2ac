// plugins/allocation/planner.cc — dispatcher, list scheduling, local search and the greedy
// rule over a Problem (planner.h). Everything here is deterministic: ties break by index,
// the only randomness is the seeded Rng of Improve().
#include "plugins/allocation/planner.h"

#include <algorithm>
#include <cmath>

#include "plugins/allocation/greedy_rule.h"
#include "plugins/allocation/rng.h"

namespace hrc::alloc {
namespace {

constexpr double kEps = 1e-9;

// The excess variant's X along one linear segment; adds the integral of (X - cap)^+.
struct ExcessTrack {
  double x = 0;
  double viol = 0;
  void Segment(double energy, double dt, const WorkloadParams& wp) {
    if (!(dt > 0)) return;
    const double diff = energy - wp.limit;
    const double rate = diff > 0 ? diff : wp.recovery_rate * diff;
    const double g0 = x - wp.excess_cap, g1 = g0 + rate * dt;
    if (g0 >= 0 && g1 >= 0) {
      viol += 0.5 * (g0 + g1) * dt;
    } else if (g0 > 0) {
      viol += g0 * g0 / (2 * -rate);
    } else if (g1 > 0) {
      viol += g1 * g1 / (2 * rate);
    }
    x = std::max(0.0, x + rate * dt);
  }
  // After the worker's last task: rest until X is back under the cap.
  void Tail(const WorkloadParams& wp) {
    const double rate = wp.recovery_rate * (wp.rest_energy - wp.limit);
    const double g0 = x - wp.excess_cap;
    if (g0 <= 0) return;
    if (rate < 0)
      viol += g0 * g0 / (2 * -rate);
    else
      viol += 1e6 * g0;  // no recovery at rest: an unbounded excess, penalise heavily
  }
};

}  // namespace

bool Schedule::Better(const Schedule& o) const {
  if (violation < o.violation - kEps * (1 + o.violation)) return true;
  if (violation > o.violation + kEps * (1 + o.violation)) return false;
  return makespan < o.makespan - kEps * (1 + o.makespan);
}

Problem ProblemFromInstance(const Instance& inst) {
  Problem p;
  p.n = static_cast<int>(inst.tasks.size());
  p.m = static_cast<int>(inst.agents.size());
  p.human = inst.HumanIndex();
  p.dur.assign(p.n, std::vector<double>(p.m, -1));
  p.preds.resize(p.n);
  p.succs.resize(p.n);
  for (int i = 0; i < p.n; ++i) {
    for (int a = 0; a < p.m; ++a)
      if (inst.tasks[i].duration[a]) p.dur[i][a] = *inst.tasks[i].duration[a];
    p.preds[i] = inst.tasks[i].preds;
    for (int q : p.preds[i]) p.succs[q].push_back(i);
    p.energy.push_back(inst.tasks[i].energy);
  }
  p.ready.assign(p.n, 0);
  p.agent_free.assign(p.m, 0);
  p.wp = inst.workload;
  return p;
}

Schedule Dispatch(const Problem& p, const std::vector<int>& order, const std::vector<int>& assign) {
  Schedule s;
  s.agent = assign;
  s.start.assign(p.n, 0);
  s.finish.assign(p.n, 0);
  std::vector<double> free = p.agent_free;
  double mk = p.now;
  for (double f : free) mk = std::max(mk, f);
  for (int i : order) {
    const int a = assign[i];
    double st = std::max(free[a], p.ready[i]);
    for (int q : p.preds[i]) st = std::max(st, s.finish[q]);
    s.start[i] = st;
    s.finish[i] = st + p.dur[i][a];
    free[a] = s.finish[i];
    mk = std::max(mk, s.finish[i]);
  }
  s.makespan = mk;
  if (p.human >= 0) {
    ExcessTrack x{p.ws.excess, 0};
    double t = p.now;
    if (p.human_busy_energy_until > t) {
      x.Segment(p.human_running_energy, p.human_busy_energy_until - t, p.wp);
      t = p.human_busy_energy_until;
    }
    for (int i : order) {  // the human's tasks appear in start order along `order`
      if (assign[i] != p.human) continue;
      x.Segment(p.wp.rest_energy, s.start[i] - t, p.wp);
      x.Segment(p.energy[i], s.finish[i] - s.start[i], p.wp);
      t = s.finish[i];
    }
    x.Tail(p.wp);
    s.violation = x.viol;
  }
  return s;
}

namespace {

std::vector<double> BottomLevel(const Problem& p, const std::vector<int>& topo) {
  std::vector<double> bl(p.n, 0);
  for (auto it = topo.rbegin(); it != topo.rend(); ++it) {
    int i = *it;
    double fastest = 1e300;
    for (double d : p.dur[i])
      if (d >= 0) fastest = std::min(fastest, d);
    double tail = 0;
    for (int s : p.succs[i]) tail = std::max(tail, bl[s]);
    bl[i] = fastest + tail;
  }
  return bl;
}

std::vector<int> Topo(const Problem& p) {
  std::vector<int> indeg(p.n, 0), out;
  for (int i = 0; i < p.n; ++i) indeg[i] = static_cast<int>(p.preds[i].size());
  std::vector<int> stack;
  for (int i = p.n - 1; i >= 0; --i)
    if (!indeg[i]) stack.push_back(i);
  while (!stack.empty()) {
    int i = stack.back();
    stack.pop_back();
    out.push_back(i);
    for (auto it = p.succs[i].rbegin(); it != p.succs[i].rend(); ++it)
      if (--indeg[*it] == 0) stack.push_back(*it);
  }
  return out;
}

}  // namespace

Encoding ListSchedule(const Problem& p) {
  Encoding e;
  e.assign.assign(p.n, 0);
  const std::vector<double> bl = BottomLevel(p, Topo(p));
  std::vector<int> missing(p.n);
  for (int i = 0; i < p.n; ++i) missing[i] = static_cast<int>(p.preds[i].size());
  std::vector<double> finish(p.n, 0), free = p.agent_free;
  std::vector<bool> done(p.n, false);
  ExcessTrack hx{p.ws.excess, 0};
  double ht = std::max(p.now, p.human_busy_energy_until);
  if (p.human >= 0 && p.human_busy_energy_until > p.now)
    hx.Segment(p.human_running_energy, p.human_busy_energy_until - p.now, p.wp);
  for (int step = 0; step < p.n; ++step) {
    int best = -1;
    for (int i = 0; i < p.n; ++i)
      if (!done[i] && missing[i] == 0 && (best < 0 || bl[i] > bl[best] + kEps)) best = i;
    double ready = p.ready[best];
    for (int q : p.preds[best]) ready = std::max(ready, finish[q]);
    int pick = -1;
    double pick_finish = 0;
    bool pick_ok = false;
    for (int a = 0; a < p.m; ++a) {
      if (p.dur[best][a] < 0) continue;
      double st = std::max(free[a], ready), f = st + p.dur[best][a];
      bool ok = true;
      if (a == p.human) {  // would the worker's excess pass the cap?
        ExcessTrack t = hx;
        t.Segment(p.wp.rest_energy, st - ht, p.wp);
        t.Segment(p.energy[best], f - st, p.wp);
        ok = t.viol <= hx.viol + kEps;
      }
      if (pick < 0 || (ok && !pick_ok) || (ok == pick_ok && f < pick_finish - kEps)) {
        pick = a;
        pick_finish = f;
        pick_ok = ok;
      }
    }
    const double st = pick_finish - p.dur[best][pick];
    if (pick == p.human) {
      hx.Segment(p.wp.rest_energy, st - ht, p.wp);
      hx.Segment(p.energy[best], pick_finish - st, p.wp);
      ht = pick_finish;
    }
    free[pick] = pick_finish;
    finish[best] = pick_finish;
    done[best] = true;
    e.order.push_back(best);
    e.assign[best] = pick;
    for (int s : p.succs[best]) --missing[s];
  }
  return e;
}

Encoding GreedyEncoding(const Problem& p) {
  // The greedy rule of the paper, run forward with the expected durations from the
  // problem's state: at each time an agent is free, ready tasks (index order) go to the
  // available capable agents by the rule of greedy_rule.h; Eq. 5 gates the worker.
  Encoding e;
  e.assign.assign(p.n, 0);
  std::vector<int> missing(p.n);
  for (int i = 0; i < p.n; ++i) missing[i] = static_cast<int>(p.preds[i].size());
  std::vector<double> finish(p.n, 0), free = p.agent_free;
  std::vector<bool> started(p.n, false), finished_flag(p.n, false);
  WorkloadState ws = p.ws;
  // Worker's timeline from `now`: segments of (end, energy).
  double wt = p.now;
  std::vector<int> human_tasks;  // in start order
  double t = p.now;
  int left = p.n;
  while (left > 0) {
    // Workload up to t along the worker's known timeline.
    auto energy_at = [&](double from, double to) {
      // Advance ws from `from` to `to` through the worker's intervals.
      double cur = from;
      if (p.human >= 0) {
        if (p.human_busy_energy_until > cur && cur < to) {
          double e1 = std::min(to, p.human_busy_energy_until);
          ws = Advance(ws, p.human_running_energy, e1 - cur, p.wp);
          cur = e1;
        }
        for (int i : human_tasks) {
          double s0 = e.assign[i] == p.human ? finish[i] - p.dur[i][p.human] : 0;
          if (finish[i] <= cur || s0 >= to) continue;
          if (s0 > cur) {
            ws = Advance(ws, p.wp.rest_energy, s0 - cur, p.wp);
            cur = s0;
          }
          double e1 = std::min(to, finish[i]);
          ws = Advance(ws, p.energy[i], e1 - cur, p.wp);
          cur = e1;
        }
      }
      if (to > cur) ws = Advance(ws, p.wp.rest_energy, to - cur, p.wp);
    };
    energy_at(wt, t);
    wt = t;
    std::vector<int> ready;
    for (int i = 0; i < p.n; ++i) {
      if (started[i] || missing[i] > 0 || p.ready[i] > t + kEps) continue;
      bool preds_done = true;
      for (int q : p.preds[i]) preds_done = preds_done && finish[q] <= t + kEps;
      if (preds_done) ready.push_back(i);
    }
    std::vector<bool> avail(p.m);
    for (int a = 0; a < p.m; ++a) avail[a] = free[a] <= t + kEps;
    std::vector<GreedyPick> picks =
        GreedyRule(ready, avail, p.dur, p.human, OverLimitEq5(ws), nullptr);
    for (const auto& pk : picks) {
      started[pk.task] = true;
      e.assign[pk.task] = pk.agent;
      e.order.push_back(pk.task);
      finish[pk.task] = t + p.dur[pk.task][pk.agent];
      free[pk.agent] = finish[pk.task];
      if (pk.agent == p.human) human_tasks.push_back(pk.task);
      for (int s : p.succs[pk.task]) --missing[s];
      --left;
    }
    if (left == 0) break;
    // Next event: an agent frees up, a task finishes, or a running predecessor ends.
    double next = 1e300;
    for (double f : free)
      if (f > t + kEps) next = std::min(next, f);
    for (int i = 0; i < p.n; ++i) {
      if (started[i] && finish[i] > t + kEps) next = std::min(next, finish[i]);
      if (!started[i] && p.ready[i] > t + kEps) next = std::min(next, p.ready[i]);
    }
    if (next >= 1e300) break;  // cannot happen for a valid problem: some task is startable
    t = next;
  }
  // Any task not placed (invalid problem) goes last on its first capable agent.
  for (int i = 0; i < p.n; ++i)
    if (!started[i]) {
      e.order.push_back(i);
      for (int a = 0; a < p.m; ++a)
        if (p.dur[i][a] >= 0) {
          e.assign[i] = a;
          break;
        }
    }
  // The greedy start order is a topological order (a task starts after its predecessors
  // finish, durations are positive), and Dispatch of it reproduces the greedy starts.
  return e;
}

Encoding Improve(const Problem& p, const Encoding& start, const PlannerBudget& b, uint64_t seed) {
  if (p.n == 0) return start;
  Rng rng(seed ^ 0xA5A5A5A55A5A5A5Aull);
  std::vector<int> flexible;
  for (int i = 0; i < p.n; ++i) {
    int c = 0;
    for (double d : p.dur[i]) c += d >= 0;
    if (c >= 2) flexible.push_back(i);
  }
  Encoding best = start, cur = start;
  Schedule best_s = Dispatch(p, best.order, best.assign), cur_s = best_s;
  int since = 0;
  std::vector<int> pos(p.n);
  auto capable_other = [&](int i, int not_a) {
    // A random capable agent other than not_a, or -1.
    int cnt = 0;
    for (int a = 0; a < p.m; ++a) cnt += a != not_a && p.dur[i][a] >= 0;
    if (!cnt) return -1;
    int k = static_cast<int>(rng.Below(static_cast<uint32_t>(cnt)));
    for (int a = 0; a < p.m; ++a)
      if (a != not_a && p.dur[i][a] >= 0 && k-- == 0) return a;
    return -1;
  };
  for (int it = 0; it < b.iterations; ++it) {
    Encoding cand = cur;
    const uint32_t move = rng.Below(4);
    bool changed = false;
    if (move == 0 && !flexible.empty()) {  // flip
      int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int a = capable_other(i, cand.assign[i]);
      if (a >= 0) cand.assign[i] = a, changed = true;
    } else if (move == 1 && flexible.size() >= 2) {  // swap agents of two tasks
      int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int j = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
      int ai = cand.assign[i], aj = cand.assign[j];
      if (i != j && ai != aj && p.dur[i][aj] >= 0 && p.dur[j][ai] >= 0) {
        std::swap(cand.assign[i], cand.assign[j]);
        changed = true;
      }
    } else if (p.n >= 2) {  // shift one task within its precedence window (move 3: and flip it)
      for (int k = 0; k < p.n; ++k) pos[cand.order[k]] = k;
      int i = cand.order[rng.Below(static_cast<uint32_t>(p.n))];
      if (move == 3 && !flexible.empty()) {
        i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int a = capable_other(i, cand.assign[i]);
        if (a >= 0) cand.assign[i] = a, changed = true;
      }
      const int k = pos[i];
      int lo = 0, hi = p.n - 1;
      for (int q : p.preds[i]) lo = std::max(lo, pos[q] + 1);
      for (int s : p.succs[i]) hi = std::min(hi, pos[s] - 1);
      if (hi > lo) {
        int to = lo + static_cast<int>(rng.Below(static_cast<uint32_t>(hi - lo + 1)));
        if (to != k) {
          cand.order.erase(cand.order.begin() + k);
          cand.order.insert(cand.order.begin() + to, i);
          changed = true;
        }
      }
    }
    if (!changed) continue;
    Schedule s = Dispatch(p, cand.order, cand.assign);
    if (!cur_s.Better(s)) {  // accept equal or better: plateaus are walked
      cur = std::move(cand);
      cur_s = s;
    }
    if (cur_s.Better(best_s)) {
      best = cur;
      best_s = cur_s;
      since = 0;
    } else if (++since >= b.kick_after && !flexible.empty()) {
      cur = best;
      for (int k = 0; k < b.kick_size; ++k) {
        int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int a = capable_other(i, cur.assign[i]);
        if (a >= 0) cur.assign[i] = a;
      }
      cur_s = Dispatch(p, cur.order, cur.assign);
      since = 0;
    }
  }
  return best;
}

}  // namespace hrc::alloc
