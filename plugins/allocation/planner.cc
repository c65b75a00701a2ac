// plugins/allocation/planner.cc — dispatcher, list scheduling, local search and the greedy
// rule over a Problem (planner.h). Everything here is deterministic: ties break by index,
// the only randomness is the seeded Rng of Improve().
#include "plugins/allocation/planner.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "plugins/allocation/greedy_rule.h"
#include "plugins/allocation/rng.h"

namespace hrc::alloc {
namespace {

constexpr double kEps = 1e-9;

// Lexicographic (violation, makespan) with a relative tolerance: Schedule::Better.
bool ScoreBetter(double v, double mk, double ov, double omk) {
  if (v < ov - kEps * (1 + ov)) return true;
  if (v > ov + kEps * (1 + ov)) return false;
  return mk < omk - kEps * (1 + omk);
}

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
  return ScoreBetter(violation, makespan, o.violation, o.makespan);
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

namespace {

// The dispatcher of Dispatch() for the local search: the same arithmetic in the same
// order, keeping the state before every position of the order (agents' free times, the
// makespan so far, the worker's excess track), so that after a move only the suffix from
// the first changed position is dispatched again. Results are bit-identical to Dispatch().
class SuffixDispatcher {
 public:
  explicit SuffixDispatcher(const Problem& p)
      : pos(p.n),
        p_(p),
        free_((p.n + 1) * p.m),
        mk_(p.n + 1),
        x_(p.n + 1),
        ht_(p.n + 1),
        start_(p.n),
        finish_(p.n),
        cur_free_(p.m) {}

  // Takes `e` as the current encoding (pos updated); call EvalFrom(0) to dispatch it.
  void Load(const Encoding& e) {
    enc = e;
    for (int k = 0; k < p_.n; ++k) pos[enc.order[k]] = k;
  }

  // Re-dispatches positions k.. of enc (positions before k must be unchanged since the
  // last evaluation); sets violation and makespan; counts the placements.
  void EvalFrom(int k) {
    const int m = p_.m;
    placements += p_.n - k;
    if (k == 0) {
      double mk = p_.now;
      for (int a = 0; a < m; ++a) {
        free_[a] = p_.agent_free[a];
        mk = std::max(mk, free_[a]);
      }
      mk_[0] = mk;
      ExcessTrack x{p_.ws.excess, 0};
      double t = p_.now;
      if (p_.human >= 0 && p_.human_busy_energy_until > t) {
        x.Segment(p_.human_running_energy, p_.human_busy_energy_until - t, p_.wp);
        t = p_.human_busy_energy_until;
      }
      x_[0] = x;
      ht_[0] = t;
    }
    std::vector<double>& free = cur_free_;
    for (int a = 0; a < m; ++a) free[a] = free_[k * m + a];
    double mk = mk_[k];
    ExcessTrack x = x_[k];
    double t = ht_[k];
    for (int q = k; q < p_.n; ++q) {
      const int i = enc.order[q];
      const int a = enc.assign[i];
      double st = std::max(free[a], p_.ready[i]);
      for (int pr : p_.preds[i]) st = std::max(st, finish_[pr]);
      start_[i] = st;
      finish_[i] = st + p_.dur[i][a];
      free[a] = finish_[i];
      mk = std::max(mk, finish_[i]);
      if (a == p_.human) {
        x.Segment(p_.wp.rest_energy, st - t, p_.wp);
        x.Segment(p_.energy[i], finish_[i] - st, p_.wp);
        t = finish_[i];
      }
      for (int b = 0; b < m; ++b) free_[(q + 1) * m + b] = free[b];
      mk_[q + 1] = mk;
      x_[q + 1] = x;
      ht_[q + 1] = t;
    }
    makespan = mk;
    violation = 0;
    if (p_.human >= 0) {
      x.Tail(p_.wp);
      violation = x.viol;
    }
  }

  Encoding enc;
  std::vector<int> pos;  // position of each task in enc.order
  double violation = 0, makespan = 0;
  int64_t placements = 0;  // tasks dispatched so far (the budget's unit)

 private:
  const Problem& p_;
  std::vector<double> free_;  // [(position) * m + agent]: free times before that position
  std::vector<double> mk_;
  std::vector<ExcessTrack> x_;
  std::vector<double> ht_;  // the worker's timeline end before that position
  std::vector<double> start_, finish_;
  std::vector<double> cur_free_;
};

}  // namespace

Encoding Improve(const Problem& p, const Encoding& start, const PlannerBudget& b, uint64_t seed,
                 SearchStats* stats) {
  if (stats) *stats = SearchStats{};
  if (p.n == 0) return start;
  Rng rng(seed ^ 0xA5A5A5A55A5A5A5Aull);
  std::vector<int> flexible;
  for (int i = 0; i < p.n; ++i) {
    int c = 0;
    for (double d : p.dur[i]) c += d >= 0;
    if (c >= 2) flexible.push_back(i);
  }
  SuffixDispatcher cur(p);
  cur.Load(start);
  cur.EvalFrom(0);
  Encoding best = start;
  double best_v = cur.violation, best_mk = cur.makespan;
  double cur_v = best_v, cur_mk = best_mk;
  int since = 0;
  std::vector<int>& order = cur.enc.order;
  std::vector<int>& assign = cur.enc.assign;
  std::vector<int>& pos = cur.pos;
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
  // Moves one task from position `from` to position `to` (the rest keep their order).
  auto shift = [&](int from, int to) {
    if (from < to)
      std::rotate(order.begin() + from, order.begin() + from + 1, order.begin() + to + 1);
    else
      std::rotate(order.begin() + to, order.begin() + from, order.begin() + from + 1);
    for (int q = std::min(from, to); q <= std::max(from, to); ++q) pos[order[q]] = q;
  };
  // Pass 0: lexicographic (violation, makespan), equal moves accepted (plateaus are
  // walked). Pass 1, only when the best plan of pass 0 still goes above the limit: the same
  // budget again from `start`, now accepting while the plan goes above the limit every move
  // that does not raise the violation, whatever it does to the makespan, so the search
  // walks the plateaus of equal violation towards a feasible plan (pass 0 spends them
  // minimising the makespan of an infeasible one). The best of both is returned.
  // The placement budget: both passes together; the first stops at half of it while its
  // best is above the limit, so the second pass has the rest.
  const int64_t cap = b.placements > 0 ? b.placements : INT64_MAX;
  int iterations_used = 0, passes = 0;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      if (!(best_v > 0) || cur.placements >= cap) break;
      cur.Load(start);
      cur.EvalFrom(0);
      cur_v = cur.violation;
      cur_mk = cur.makespan;
      since = 0;
    }
    const bool walk_violation = pass == 1;
    ++passes;
    for (int it = 0; it < b.iterations; ++it) {
      if (cur.placements >= cap) break;
      if (pass == 0 && b.placements > 0 && best_v > 0 && cur.placements >= cap / 2) break;
      ++iterations_used;
      // The move is applied in place and undone when rejected; the random draws are those
      // of a move on a copy of the current encoding.
      const uint32_t move = rng.Below(4);
      int first = p.n;  // first changed position
      int undo_task[2] = {-1, -1}, undo_agent[2] = {0, 0};
      int moved_from = -1, moved_to = -1;
      if (move == 0 && !flexible.empty()) {  // flip
        int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int a = capable_other(i, assign[i]);
        if (a >= 0) {
          undo_task[0] = i, undo_agent[0] = assign[i];
          assign[i] = a;
          first = pos[i];
        }
      } else if (move == 1 && flexible.size() >= 2) {  // swap agents of two tasks
        int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int j = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
        int ai = assign[i], aj = assign[j];
        if (i != j && ai != aj && p.dur[i][aj] >= 0 && p.dur[j][ai] >= 0) {
          undo_task[0] = i, undo_agent[0] = ai;
          undo_task[1] = j, undo_agent[1] = aj;
          std::swap(assign[i], assign[j]);
          first = std::min(pos[i], pos[j]);
        }
      } else if (p.n >= 2) {  // shift one task within its precedence window (move 3: and flip it)
        int i = order[rng.Below(static_cast<uint32_t>(p.n))];
        if (move == 3 && !flexible.empty()) {
          i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
          int a = capable_other(i, assign[i]);
          if (a >= 0) {
            undo_task[0] = i, undo_agent[0] = assign[i];
            assign[i] = a;
            first = pos[i];
          }
        }
        const int k = pos[i];
        int lo = 0, hi = p.n - 1;
        for (int q : p.preds[i]) lo = std::max(lo, pos[q] + 1);
        for (int s : p.succs[i]) hi = std::min(hi, pos[s] - 1);
        if (hi > lo) {
          int to = lo + static_cast<int>(rng.Below(static_cast<uint32_t>(hi - lo + 1)));
          if (to != k) {
            shift(k, to);
            moved_from = k, moved_to = to;
            first = std::min(first, std::min(k, to));
          }
        }
      }
      if (first == p.n) continue;  // nothing changed
      cur.EvalFrom(first);
      const bool violation_not_worse =
          walk_violation && cur_v > 0 && !ScoreBetter(cur_v, 0, cur.violation, 0);
      if (!ScoreBetter(cur_v, cur_mk, cur.violation, cur.makespan) || violation_not_worse) {
        // accept equal or better: plateaus are walked
        cur_v = cur.violation;
        cur_mk = cur.makespan;
      } else {
        if (moved_from >= 0) shift(moved_to, moved_from);
        for (int u = 1; u >= 0; --u)
          if (undo_task[u] >= 0) assign[undo_task[u]] = undo_agent[u];
        cur.EvalFrom(first);
      }
      if (ScoreBetter(cur_v, cur_mk, best_v, best_mk)) {
        best = cur.enc;
        best_v = cur_v;
        best_mk = cur_mk;
        since = 0;
      } else if (++since >= b.kick_after && !flexible.empty()) {
        cur.Load(best);
        for (int k = 0; k < b.kick_size; ++k) {
          int i = flexible[rng.Below(static_cast<uint32_t>(flexible.size()))];
          int a = capable_other(i, assign[i]);
          if (a >= 0) assign[i] = a;
        }
        cur.EvalFrom(0);
        cur_v = cur.violation;
        cur_mk = cur.makespan;
        since = 0;
      }
    }
  }
  if (stats) {
    stats->iterations = iterations_used;
    stats->placements = cur.placements;
    stats->passes = passes;
  }
  return best;
}

}  // namespace hrc::alloc
