// plugins/allocation/decide.cc — request/decision JSON and the three policies
// (decide.h; formats in docs/allocation.md).
#include "plugins/allocation/decide.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "plugins/allocation/greedy_rule.h"
#include "plugins/allocation/planner.h"

namespace hrc::alloc {

using nlohmann::json;

const char* PolicyName(Policy p) {
  switch (p) {
    case Policy::kGreedy:
      return "greedy";
    case Policy::kSequential:
      return "sequential";
    case Policy::kPlanned:
      return "planned";
  }
  return "?";
}

std::optional<Policy> ParsePolicy(const std::string& s) {
  if (s == "greedy") return Policy::kGreedy;
  if (s == "sequential") return Policy::kSequential;
  if (s == "planned") return Policy::kPlanned;
  return std::nullopt;
}

namespace {

const char* StatusName(TaskStatus s) {
  switch (s) {
    case TaskStatus::kReady:
      return "ready";
    case TaskStatus::kBlocked:
      return "blocked";
    case TaskStatus::kRunning:
      return "running";
  }
  return "?";
}

Status Bad(const std::string& m) { return InvalidArgument("allocation request: " + m); }

constexpr int64_t kMaxPlacements = 1'000'000'000'000;

Result<double> Num(const json& j, const char* key, const std::string& where, double dflt,
                   bool required = false) {
  if (!j.contains(key)) {
    if (required) return Bad(where + ": missing '" + key + "'");
    return dflt;
  }
  if (!j[key].is_number()) return Bad(where + "." + key + ": expected a number");
  double v = j[key].get<double>();
  if (!std::isfinite(v)) return Bad(where + "." + key + ": must be finite");
  return v;
}

Result<std::string> Str(const json& j, const char* key, const std::string& where,
                        bool required = true) {
  if (!j.contains(key)) {
    if (required) return Bad(where + ": missing '" + key + "'");
    return std::string();
  }
  if (!j[key].is_string()) return Bad(where + "." + key + ": expected a string");
  return j[key].get<std::string>();
}

Result<std::vector<std::string>> StrList(const json& j, const char* key, const std::string& where) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  if (!j[key].is_array()) return Bad(where + "." + key + ": expected a list of strings");
  for (const auto& v : j[key]) {
    if (!v.is_string()) return Bad(where + "." + key + ": expected a list of strings");
    out.push_back(v.get<std::string>());
  }
  return out;
}

#define HRC_ASSIGN(lhs, expr)                 \
  do {                                        \
    auto hrc_r_ = (expr);                     \
    if (!hrc_r_.ok()) return hrc_r_.status(); \
    lhs = std::move(*hrc_r_);                 \
  } while (0)

json PlanJson(const Plan& p) { return {{"order", p.order}, {"agent", p.agent}}; }

Result<Plan> PlanFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) return Bad(where + ": expected an object");
  Plan p;
  HRC_ASSIGN(p.order, StrList(j, "order", where));
  HRC_ASSIGN(p.agent, StrList(j, "agent", where));
  if (p.order.size() != p.agent.size()) return Bad(where + ": order and agent differ in length");
  return p;
}

}  // namespace

Result<Request> RequestFromJson(const json& j) {
  if (!j.is_object()) return Bad("expected a JSON object");
  Request r;
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    return Bad("version must be 1");
  std::string policy;
  HRC_ASSIGN(policy, Str(j, "policy", "request"));
  auto p = ParsePolicy(policy);
  if (!p) return Bad("policy '" + policy + "': expected greedy, sequential or planned");
  r.policy = *p;
  HRC_ASSIGN(r.now_s, Num(j, "now_s", "request", 0, true));
  if (r.now_s < 0) return Bad("now_s must be >= 0");
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned() &&
        !(j["seed"].is_number_integer() && j["seed"].get<int64_t>() >= 0))
      return Bad("seed: expected a non-negative integer");
    r.seed = j["seed"].get<uint64_t>();
  }
  if (!j.contains("agents") || !j["agents"].is_array() || j["agents"].empty())
    return Bad("agents: expected a non-empty list");
  std::map<std::string, int> agent_idx;
  for (std::size_t i = 0; i < j["agents"].size(); ++i) {
    const json& a = j["agents"][i];
    std::string w = "agents[" + std::to_string(i) + "]";
    if (!a.is_object()) return Bad(w + ": expected an object");
    RequestAgent ra;
    HRC_ASSIGN(ra.id, Str(a, "id", w));
    std::string kind;
    HRC_ASSIGN(kind, Str(a, "kind", w));
    if (kind != "human" && kind != "robot") return Bad(w + ".kind: expected human or robot");
    ra.kind = kind == "human" ? AgentKind::kHuman : AgentKind::kRobot;
    if (!a.contains("available") || !a["available"].is_boolean())
      return Bad(w + ".available: expected true or false");
    ra.available = a["available"].get<bool>();
    HRC_ASSIGN(ra.running_task, Str(a, "running_task", w, false));
    HRC_ASSIGN(ra.free_at_s, Num(a, "free_at_s", w, r.now_s));
    if (ra.available != ra.running_task.empty())
      return Bad(w + ": an agent is available exactly when it has no running_task");
    if (!agent_idx.emplace(ra.id, static_cast<int>(i)).second)
      return Bad(w + ": duplicate id " + ra.id);
    r.agents.push_back(std::move(ra));
  }
  int humans = 0;
  for (const auto& a : r.agents) humans += a.kind == AgentKind::kHuman;
  if (humans > 1) return Bad("agents: at most one human");
  if (!j.contains("tasks") || !j["tasks"].is_array()) return Bad("tasks: expected a list");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < j["tasks"].size(); ++i) {
    const json& t = j["tasks"][i];
    std::string w = "tasks[" + std::to_string(i) + "]";
    if (!t.is_object()) return Bad(w + ": expected an object");
    RequestTask rt;
    HRC_ASSIGN(rt.id, Str(t, "id", w));
    w += " (" + rt.id + ")";
    if (!ids.insert(rt.id).second) return Bad(w + ": duplicate id");
    HRC_ASSIGN(rt.after, StrList(t, "after", w));
    std::string st;
    HRC_ASSIGN(st, Str(t, "status", w));
    if (st == "ready")
      rt.status = TaskStatus::kReady;
    else if (st == "blocked")
      rt.status = TaskStatus::kBlocked;
    else if (st == "running")
      rt.status = TaskStatus::kRunning;
    else
      return Bad(w + ".status: expected ready, blocked or running");
    HRC_ASSIGN(rt.agent, Str(t, "agent", w, false));
    if (!t.contains("duration_s") || !t["duration_s"].is_object())
      return Bad(w + ".duration_s: expected a map agent id -> seconds or null");
    bool any = false;
    for (const auto& a : r.agents) {
      const json& d = t["duration_s"].contains(a.id) ? t["duration_s"][a.id] : json(nullptr);
      if (d.is_null()) {
        rt.duration.push_back(std::nullopt);
      } else if (d.is_number() && std::isfinite(d.get<double>()) && d.get<double>() > 0) {
        rt.duration.push_back(d.get<double>());
        any = true;
      } else {
        return Bad(w + ".duration_s." + a.id + ": expected a positive number or null");
      }
    }
    for (auto it = t["duration_s"].begin(); it != t["duration_s"].end(); ++it)
      if (!agent_idx.count(it.key())) return Bad(w + ".duration_s: unknown agent " + it.key());
    if (!any) return Bad(w + ": no capable agent");
    HRC_ASSIGN(rt.energy, Num(t, "energy", w, 0));
    if (rt.energy < 0) return Bad(w + ".energy must be >= 0");
    if ((rt.status == TaskStatus::kBlocked) == rt.after.empty())
      return Bad(w + ": status blocked exactly when 'after' lists unfinished predecessors");
    if (rt.status == TaskStatus::kRunning && !rt.after.empty())
      return Bad(w + ": a running task cannot have unfinished predecessors");
    r.tasks.push_back(std::move(rt));
  }
  for (const auto& t : r.tasks) {
    for (const auto& p : t.after)
      if (!ids.count(p))
        return Bad("tasks." + t.id + ".after: '" + p + "' is not an unfinished task");
    if (t.status == TaskStatus::kRunning) {
      auto it = agent_idx.find(t.agent);
      if (it == agent_idx.end() || r.agents[it->second].running_task != t.id)
        return Bad("tasks." + t.id + ": running, but no agent lists it as its running_task");
      if (!t.duration[it->second]) return Bad("tasks." + t.id + ": running on an incapable agent");
    }
  }
  for (const auto& a : r.agents)
    if (!a.available) {
      bool found = false;
      for (const auto& t : r.tasks)
        found = found || (t.id == a.running_task && t.status == TaskStatus::kRunning);
      if (!found)
        return Bad("agents." + a.id + ": running_task " + a.running_task +
                   " is not a running task");
    }
  if (j.contains("workload")) {
    const json& w = j["workload"];
    if (!w.is_object()) return Bad("workload: expected an object");
    HRC_ASSIGN(r.workload.limit, Num(w, "limit", "workload", 0.4));
    HRC_ASSIGN(r.workload.recovery_rate, Num(w, "recovery_rate", "workload", 0.5));
    HRC_ASSIGN(r.workload.excess_cap, Num(w, "excess_cap", "workload", 2.0));
    HRC_ASSIGN(r.workload.rest_energy, Num(w, "rest_energy", "workload", 0.0));
    if (r.workload.recovery_rate < 0 || r.workload.excess_cap < 0)
      return Bad("workload: recovery_rate and excess_cap must be >= 0");
  }
  if (j.contains("workload_state")) {
    const json& w = j["workload_state"];
    if (!w.is_object()) return Bad("workload_state: expected an object");
    auto& s = r.workload_state;
    HRC_ASSIGN(s.elapsed_s, Num(w, "elapsed_s", "workload_state", 0));
    HRC_ASSIGN(s.eq5_integral, Num(w, "eq5_integral", "workload_state", 0));
    HRC_ASSIGN(s.excess, Num(w, "excess", "workload_state", 0));
    HRC_ASSIGN(s.peak_excess, Num(w, "peak_excess", "workload_state", 0));
    HRC_ASSIGN(s.eq5_peak, Num(w, "eq5_peak", "workload_state", 0));
    HRC_ASSIGN(s.time_over_eq5_s, Num(w, "time_over_eq5_s", "workload_state", 0));
    HRC_ASSIGN(s.time_over_excess_s, Num(w, "time_over_excess_s", "workload_state", 0));
    HRC_ASSIGN(s.excess_violation, Num(w, "excess_violation", "workload_state", 0));
    if (s.elapsed_s < 0 || s.excess < 0)
      return Bad("workload_state: elapsed_s and excess must be >= 0");
  }
  if (j.contains("budget")) {
    const json& b = j["budget"];
    if (!b.is_object()) return Bad("budget: expected an object");
    for (auto [key, field, lo, hi] : {std::tuple{"iterations", &r.budget.iterations, 0, 10'000'000},
                                      std::tuple{"kick_after", &r.budget.kick_after, 1, 10'000'000},
                                      std::tuple{"kick_size", &r.budget.kick_size, 0, 1000}}) {
      if (!b.contains(key)) continue;
      if (!b[key].is_number_integer())
        return Bad(std::string("budget.") + key + ": expected an integer");
      int64_t v = b[key].get<int64_t>();
      if (v < lo || v > hi)
        return Bad(std::string("budget.") + key + ": out of range [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
      *field = static_cast<int>(v);
    }
    // A request recorded before the placement budget existed has none: no limit, as then.
    r.budget.placements = 0;
    if (b.contains("placements")) {
      if (!b["placements"].is_number_integer() || b["placements"].get<int64_t>() < 0 ||
          b["placements"].get<int64_t>() > kMaxPlacements)
        return Bad("budget.placements: expected an integer in [0, " +
                   std::to_string(kMaxPlacements) + "] (0: no limit)");
      r.budget.placements = b["placements"].get<int64_t>();
    }
  }
  if (j.contains("incumbent") && !j["incumbent"].is_null()) {
    Plan pl;
    HRC_ASSIGN(pl, PlanFromJson(j["incumbent"], "incumbent"));
    r.incumbent = std::move(pl);
  }
  return r;
}

json ToJson(const Request& r) {
  json j;
  j["version"] = r.version;
  j["policy"] = PolicyName(r.policy);
  j["now_s"] = r.now_s;
  j["seed"] = r.seed;
  j["agents"] = json::array();
  for (const auto& a : r.agents)
    j["agents"].push_back({{"id", a.id},
                           {"kind", AgentKindName(a.kind)},
                           {"available", a.available},
                           {"running_task", a.running_task},
                           {"free_at_s", a.free_at_s}});
  j["tasks"] = json::array();
  for (const auto& t : r.tasks) {
    json d = json::object();
    for (std::size_t a = 0; a < r.agents.size(); ++a)
      d[r.agents[a].id] = t.duration[a] ? json(*t.duration[a]) : json(nullptr);
    j["tasks"].push_back({{"id", t.id},
                          {"after", t.after},
                          {"status", StatusName(t.status)},
                          {"agent", t.agent},
                          {"duration_s", d},
                          {"energy", t.energy}});
  }
  j["workload"] = {{"limit", r.workload.limit},
                   {"recovery_rate", r.workload.recovery_rate},
                   {"excess_cap", r.workload.excess_cap},
                   {"rest_energy", r.workload.rest_energy}};
  const auto& s = r.workload_state;
  j["workload_state"] = {{"elapsed_s", s.elapsed_s},
                         {"eq5_integral", s.eq5_integral},
                         {"excess", s.excess},
                         {"peak_excess", s.peak_excess},
                         {"eq5_peak", s.eq5_peak},
                         {"time_over_eq5_s", s.time_over_eq5_s},
                         {"time_over_excess_s", s.time_over_excess_s},
                         {"excess_violation", s.excess_violation}};
  j["budget"] = {{"iterations", r.budget.iterations},
                 {"kick_after", r.budget.kick_after},
                 {"kick_size", r.budget.kick_size},
                 {"placements", r.budget.placements}};
  if (r.incumbent) j["incumbent"] = PlanJson(*r.incumbent);
  return j;
}

json ToJson(const Decision& d) {
  json j;
  j["version"] = 1;
  j["starts"] = json::array();
  for (const auto& s : d.starts) j["starts"].push_back({{"task", s.task}, {"agent", s.agent}});
  j["wait"] = d.starts.empty();
  j["reason"] = d.reason;
  if (d.plan) j["plan"] = PlanJson(*d.plan);
  j["predicted_makespan_s"] = d.predicted_makespan_s;
  return j;
}

Result<Decision> DecisionFromJson(const json& j) {
  if (!j.is_object() || !j.contains("starts") || !j["starts"].is_array())
    return InvalidArgument("allocation decision: expected an object with 'starts'");
  Decision d;
  for (const auto& s : j["starts"]) {
    if (!s.is_object() || !s.contains("task") || !s["task"].is_string() || !s.contains("agent") ||
        !s["agent"].is_string())
      return InvalidArgument("allocation decision: starts[] need string task and agent");
    d.starts.push_back({s["task"].get<std::string>(), s["agent"].get<std::string>()});
  }
  if (j.contains("reason")) d.reason = j["reason"];
  if (j.contains("plan")) {
    Plan p;
    HRC_ASSIGN(p, PlanFromJson(j["plan"], "decision plan"));
    d.plan = std::move(p);
  }
  if (j.contains("predicted_makespan_s") && j["predicted_makespan_s"].is_number())
    d.predicted_makespan_s = j["predicted_makespan_s"].get<double>();
  return d;
}

namespace {

// The remaining not-running tasks as a dispatcher problem; index i of the problem is
// index `rem[i]` of r.tasks.
struct Built {
  Problem p;
  std::vector<int> rem;
};

Built Build(const Request& r) {
  Built b;
  Problem& p = b.p;
  std::map<std::string, int> tidx, aidx;
  for (std::size_t a = 0; a < r.agents.size(); ++a) aidx[r.agents[a].id] = static_cast<int>(a);
  std::map<std::string, double> running_end;
  for (const auto& t : r.tasks)
    if (t.status == TaskStatus::kRunning)
      running_end[t.id] = std::max(r.now_s, r.agents[aidx[t.agent]].free_at_s);
  for (std::size_t i = 0; i < r.tasks.size(); ++i)
    if (r.tasks[i].status != TaskStatus::kRunning) {
      tidx[r.tasks[i].id] = static_cast<int>(b.rem.size());
      b.rem.push_back(static_cast<int>(i));
    }
  p.n = static_cast<int>(b.rem.size());
  p.m = static_cast<int>(r.agents.size());
  p.now = r.now_s;
  p.wp = r.workload;
  p.ws = r.workload_state;
  p.dur.assign(p.n, std::vector<double>(p.m, -1));
  p.preds.resize(p.n);
  p.succs.resize(p.n);
  p.ready.assign(p.n, r.now_s);
  for (int i = 0; i < p.n; ++i) {
    const RequestTask& t = r.tasks[b.rem[i]];
    for (int a = 0; a < p.m; ++a)
      if (t.duration[a]) p.dur[i][a] = *t.duration[a];
    p.energy.push_back(t.energy);
    for (const auto& q : t.after) {
      auto it = tidx.find(q);
      if (it != tidx.end()) {
        p.preds[i].push_back(it->second);
        p.succs[it->second].push_back(i);
      } else {
        p.ready[i] = std::max(p.ready[i], running_end[q]);
      }
    }
  }
  p.agent_free.assign(p.m, r.now_s);
  for (int a = 0; a < p.m; ++a) {
    const RequestAgent& ag = r.agents[a];
    if (ag.kind == AgentKind::kHuman) p.human = a;
    if (!ag.available) {
      p.agent_free[a] = std::max(r.now_s, ag.free_at_s);
      if (ag.kind == AgentKind::kHuman) {
        p.human_busy_energy_until = p.agent_free[a];
        for (const auto& t : r.tasks)
          if (t.id == ag.running_task) p.human_running_energy = t.energy;
      }
    }
  }
  return b;
}

json WorkloadReason(const Request& r, WorkloadVariant v) {
  const auto& s = r.workload_state;
  bool over = v == WorkloadVariant::kEq5 ? OverLimitEq5(s) : OverLimitExcess(s, r.workload);
  return {{"variant", WorkloadVariantName(v)},   {"W", Eq5(s)},
          {"limit", r.workload.limit},           {"excess", s.excess},
          {"excess_cap", r.workload.excess_cap}, {"over", over}};
}

json Durations(const Request& r, const RequestTask& t) {
  json d = json::object();
  for (std::size_t a = 0; a < r.agents.size(); ++a)
    d[r.agents[a].id] = t.duration[a] ? json(*t.duration[a]) : json(nullptr);
  return d;
}

json AgentNames(const Request& r, const std::vector<int>& idx) {
  json out = json::array();
  for (int a : idx) out.push_back(r.agents[a].id);
  return out;
}

json Capable(const Request& r, const RequestTask& t) {
  std::vector<int> c;
  for (std::size_t a = 0; a < r.agents.size(); ++a)
    if (t.duration[a]) c.push_back(static_cast<int>(a));
  return AgentNames(r, c);
}

json Available(const Request& r) {
  std::vector<int> av;
  for (std::size_t a = 0; a < r.agents.size(); ++a)
    if (r.agents[a].available) av.push_back(static_cast<int>(a));
  return AgentNames(r, av);
}

Decision DecideGreedy(const Request& r) {
  Built b = Build(r);
  std::vector<int> ready;
  for (int i = 0; i < b.p.n; ++i)
    if (r.tasks[b.rem[i]].status == TaskStatus::kReady) ready.push_back(i);
  std::vector<bool> avail(r.agents.size());
  for (std::size_t a = 0; a < r.agents.size(); ++a) avail[a] = r.agents[a].available;
  json why = json::array();
  auto picks = GreedyRule(ready, avail, b.p.dur, b.p.human, OverLimitEq5(r.workload_state), &why);
  Decision d;
  for (const auto& pk : picks)
    d.starts.push_back({r.tasks[b.rem[pk.task]].id, r.agents[pk.agent].id});
  json tasks = json::array();
  for (const auto& w : why) {
    const RequestTask& t = r.tasks[b.rem[w["task"].get<int>()]];
    int ag = w["agent"].get<int>();
    tasks.push_back(
        {{"task", t.id},
         {"capable", Capable(r, t)},
         {"capable_available", AgentNames(r, w["capable_available"].get<std::vector<int>>())},
         {"durations", Durations(r, t)},
         {"rule", w["rule"]},
         {"agent", ag >= 0 ? json(r.agents[ag].id) : json(nullptr)}});
  }
  d.reason = {{"policy", "greedy"},
              {"available", Available(r)},
              {"workload", WorkloadReason(r, WorkloadVariant::kEq5)},
              {"tasks", tasks}};
  return d;
}

Decision DecideSequential(const Request& r) {
  Decision d;
  json tasks = json::array();
  bool running = false;
  for (const auto& t : r.tasks) running = running || t.status == TaskStatus::kRunning;
  std::string rule;
  if (running) {
    rule = "one task at a time: a task is running";
  } else {
    for (const auto& t : r.tasks) {
      if (t.status != TaskStatus::kReady) continue;
      int best = -1;
      for (std::size_t a = 0; a < r.agents.size(); ++a)
        if (t.duration[a] && (best < 0 || *t.duration[a] < *t.duration[best]))
          best = static_cast<int>(a);
      d.starts.push_back({t.id, r.agents[best].id});
      rule = "lowest expected duration";
      tasks.push_back({{"task", t.id},
                       {"capable", Capable(r, t)},
                       {"durations", Durations(r, t)},
                       {"rule", rule},
                       {"agent", r.agents[best].id}});
      break;
    }
    if (d.starts.empty()) rule = "no ready task";
  }
  d.reason = {
      {"policy", "sequential"}, {"available", Available(r)}, {"rule", rule}, {"tasks", tasks}};
  return d;
}

// The incumbent plan, when it still covers exactly the remaining tasks with capable
// agents in a topological order.
std::optional<Encoding> IncumbentEncoding(const Request& r, const Built& b) {
  if (!r.incumbent) return std::nullopt;
  const Plan& pl = *r.incumbent;
  if (static_cast<int>(pl.order.size()) != b.p.n) return std::nullopt;
  std::map<std::string, int> tidx, aidx;
  for (int i = 0; i < b.p.n; ++i) tidx[r.tasks[b.rem[i]].id] = i;
  for (std::size_t a = 0; a < r.agents.size(); ++a) aidx[r.agents[a].id] = static_cast<int>(a);
  Encoding e;
  e.assign.assign(b.p.n, -1);
  std::vector<bool> placed(b.p.n, false);
  for (std::size_t k = 0; k < pl.order.size(); ++k) {
    auto t = tidx.find(pl.order[k]);
    auto a = aidx.find(pl.agent[k]);
    if (t == tidx.end() || a == aidx.end() || placed[t->second]) return std::nullopt;
    if (b.p.dur[t->second][a->second] < 0) return std::nullopt;
    for (int q : b.p.preds[t->second])
      if (!placed[q]) return std::nullopt;
    placed[t->second] = true;
    e.order.push_back(t->second);
    e.assign[t->second] = a->second;
  }
  return e;
}

Decision DecidePlanned(const Request& r) {
  Built b = Build(r);
  const Problem& p = b.p;
  Decision d;
  json cands = json::object();
  Encoding best;
  Schedule best_s;
  bool have = false;
  SearchStats stats;
  auto consider = [&](const char* name, const Encoding& e) {
    Schedule s = Dispatch(p, e.order, e.assign);
    cands[name] = {{"makespan_s", s.makespan}, {"violation", s.violation}};
    if (!have || s.Better(best_s)) {
      best = e;
      best_s = s;
      have = true;
    }
  };
  if (p.n > 0) {
    if (auto inc = IncumbentEncoding(r, b)) consider("incumbent", *inc);
    consider("greedy", GreedyEncoding(p));
    consider("list", ListSchedule(p));
    Encoding improved = Improve(p, best, r.budget, r.seed, &stats);
    consider("search", improved);
  }
  json tasks = json::array();
  std::set<int> started;
  for (int k = 0; have && k < p.n; ++k) {
    int i = best.order[k];
    const RequestTask& t = r.tasks[b.rem[i]];
    int a = best.assign[i];
    if (t.status != TaskStatus::kReady || !r.agents[a].available) continue;
    if (best_s.start[i] > r.now_s + 1e-9) continue;
    d.starts.push_back({t.id, r.agents[a].id});
    started.insert(i);
    json alt = json::object();
    tasks.push_back({{"task", t.id},
                     {"capable", Capable(r, t)},
                     {"durations", Durations(r, t)},
                     {"agent", r.agents[a].id},
                     {"planned_finish_s", best_s.finish[i]},
                     {"rule", "planned start now"}});
  }
  Plan plan;
  for (int k = 0; have && k < p.n; ++k) {
    int i = best.order[k];
    if (started.count(i)) continue;
    plan.order.push_back(r.tasks[b.rem[i]].id);
    plan.agent.push_back(r.agents[best.assign[i]].id);
  }
  d.plan = plan;
  d.predicted_makespan_s = have ? best_s.makespan : r.now_s;
  d.reason = {
      {"policy", "planned"},
      {"available", Available(r)},
      {"workload", WorkloadReason(r, WorkloadVariant::kExcess)},
      {"candidates", cands},
      {"plan_makespan_s", d.predicted_makespan_s},
      {"plan_violation", have ? best_s.violation : 0.0},
      {"iterations", stats.iterations},
      {"placements", stats.placements},
      {"passes", stats.passes},
      {"budget", {{"iterations", r.budget.iterations}, {"placements", r.budget.placements}}},
      {"tasks", tasks}};
  return d;
}

}  // namespace

Result<Decision> Decide(const Request& r) {
  switch (r.policy) {
    case Policy::kGreedy:
      return DecideGreedy(r);
    case Policy::kSequential:
      return DecideSequential(r);
    case Policy::kPlanned:
      return DecidePlanned(r);
  }
  return Internal("allocation: unknown policy");
}

Result<json> DecideJson(const json& request) {
  auto r = RequestFromJson(request);
  if (!r.ok()) return r.status();
  auto d = Decide(*r);
  if (!d.ok()) return d.status();
  json j = ToJson(*d);
  j["policy"] = PolicyName(r->policy);
  j["now_s"] = r->now_s;
  return j;
}

}  // namespace hrc::alloc
