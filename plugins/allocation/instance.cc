// plugins/allocation/instance.cc — instance JSON, construction from a cell, the seeded
// generator and the makespan lower bound (instance.h; formats in docs/allocation.md).
#include "plugins/allocation/instance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <queue>

#include "plugins/allocation/capability.h"
#include "plugins/allocation/rng.h"

namespace hrc::alloc {

using nlohmann::json;

int Instance::HumanIndex() const {
  for (std::size_t i = 0; i < agents.size(); ++i)
    if (agents[i].kind == AgentKind::kHuman) return static_cast<int>(i);
  return -1;
}

std::vector<int> TopologicalOrder(const Instance& inst) {
  const int n = static_cast<int>(inst.tasks.size());
  std::vector<int> indeg(n, 0);
  std::vector<std::vector<int>> succ(n);
  for (int i = 0; i < n; ++i)
    for (int p : inst.tasks[i].preds) {
      if (p < 0 || p >= n) return {};
      succ[p].push_back(i);
      ++indeg[i];
    }
  std::priority_queue<int, std::vector<int>, std::greater<int>> q;
  for (int i = 0; i < n; ++i)
    if (!indeg[i]) q.push(i);
  std::vector<int> out;
  while (!q.empty()) {
    int i = q.top();
    q.pop();
    out.push_back(i);
    for (int s : succ[i])
      if (--indeg[s] == 0) q.push(s);
  }
  if (static_cast<int>(out.size()) != n) return {};
  return out;
}

Status Validate(const Instance& inst) {
  const std::string w = "instance '" + inst.name + "'";
  if (inst.agents.empty()) return InvalidArgument(w + ": no agents");
  std::map<std::string, int> ids;
  for (const auto& a : inst.agents)
    if (!ids.emplace(a.id, 0).second) return InvalidArgument(w + ": duplicate agent " + a.id);
  ids.clear();
  for (std::size_t i = 0; i < inst.tasks.size(); ++i) {
    const auto& t = inst.tasks[i];
    if (!ids.emplace(t.id, 0).second) return InvalidArgument(w + ": duplicate task " + t.id);
    if (t.duration.size() != inst.agents.size())
      return InvalidArgument(w + ": task " + t.id + ": one duration per agent expected");
    bool any = false;
    for (const auto& d : t.duration) {
      if (d && !(std::isfinite(*d) && *d > 0))
        return InvalidArgument(w + ": task " + t.id + ": durations must be positive and finite");
      any = any || d.has_value();
    }
    if (!any) return InvalidArgument(w + ": task " + t.id + ": no capable agent");
    if (!std::isfinite(t.energy) || t.energy < 0)
      return InvalidArgument(w + ": task " + t.id + ": energy must be finite and >= 0");
    for (int p : t.preds)
      if (p < 0 || p >= static_cast<int>(inst.tasks.size()) || p == static_cast<int>(i))
        return InvalidArgument(w + ": task " + t.id + ": bad predecessor index");
  }
  if (TopologicalOrder(inst).size() != inst.tasks.size())
    return InvalidArgument(w + ": precedence has a cycle");
  return Status::Ok();
}

json ToJson(const Instance& inst) {
  json j;
  j["version"] = 1;
  j["name"] = inst.name;
  j["agents"] = json::array();
  for (const auto& a : inst.agents)
    j["agents"].push_back({{"id", a.id}, {"kind", AgentKindName(a.kind)}});
  j["workload"] = {{"limit", inst.workload.limit},
                   {"recovery_rate", inst.workload.recovery_rate},
                   {"excess_cap", inst.workload.excess_cap},
                   {"rest_energy", inst.workload.rest_energy}};
  j["tasks"] = json::array();
  for (const auto& t : inst.tasks) {
    json jt;
    jt["id"] = t.id;
    jt["after"] = json::array();
    for (int p : t.preds) jt["after"].push_back(inst.tasks[p].id);
    jt["duration_s"] = json::object();
    for (std::size_t a = 0; a < inst.agents.size(); ++a)
      jt["duration_s"][inst.agents[a].id] = t.duration[a] ? json(*t.duration[a]) : json(nullptr);
    jt["energy"] = t.energy;
    j["tasks"].push_back(jt);
  }
  return j;
}

namespace {

Result<double> GetNum(const json& j, const char* key, const std::string& w, double dflt,
                      bool required) {
  if (!j.contains(key)) {
    if (required) return InvalidArgument(w + ": missing '" + key + "'");
    return dflt;
  }
  if (!j[key].is_number()) return InvalidArgument(w + ": '" + key + "' must be a number");
  return j[key].get<double>();
}

}  // namespace

Result<Instance> InstanceFromJson(const json& j) {
  if (!j.is_object()) return InvalidArgument("instance: expected an object");
  if (j.value("version", 0) != 1) return InvalidArgument("instance: version must be 1");
  Instance inst;
  if (j.contains("name") && j["name"].is_string()) inst.name = j["name"].get<std::string>();
  if (!j.contains("agents") || !j["agents"].is_array())
    return InvalidArgument("instance: 'agents' must be a list");
  for (const auto& a : j["agents"]) {
    if (!a.is_object() || !a.contains("id") || !a["id"].is_string())
      return InvalidArgument("instance: agents[]: need a string 'id'");
    std::string kind = a.value("kind", std::string("robot"));
    if (kind != "human" && kind != "robot")
      return InvalidArgument("instance: agent " + a["id"].get<std::string>() +
                             ": kind human|robot");
    inst.agents.push_back(
        {a["id"].get<std::string>(), kind == "human" ? AgentKind::kHuman : AgentKind::kRobot});
  }
  if (j.contains("workload")) {
    const json& w = j["workload"];
    if (!w.is_object()) return InvalidArgument("instance: 'workload' must be an object");
    auto l = GetNum(w, "limit", "instance: workload", 0.4, false);
    auto r = GetNum(w, "recovery_rate", "instance: workload", 0.5, false);
    auto c = GetNum(w, "excess_cap", "instance: workload", 2.0, false);
    auto e = GetNum(w, "rest_energy", "instance: workload", 0.0, false);
    for (auto* x : {&l, &r, &c, &e})
      if (!x->ok()) return x->status();
    inst.workload = {*l, *r, *c, *e};
  }
  if (!j.contains("tasks") || !j["tasks"].is_array())
    return InvalidArgument("instance: 'tasks' must be a list");
  std::map<std::string, int> idx;
  for (std::size_t i = 0; i < j["tasks"].size(); ++i) {
    const json& t = j["tasks"][i];
    std::string w = "instance: tasks[" + std::to_string(i) + "]";
    if (!t.is_object() || !t.contains("id") || !t["id"].is_string())
      return InvalidArgument(w + ": need a string 'id'");
    InstanceTask it;
    it.id = t["id"].get<std::string>();
    idx[it.id] = static_cast<int>(i);
    if (!t.contains("duration_s") || !t["duration_s"].is_object())
      return InvalidArgument(w + ": 'duration_s' must map agent id -> seconds or null");
    for (const auto& a : inst.agents) {
      const json& d = t["duration_s"].contains(a.id) ? t["duration_s"][a.id] : json(nullptr);
      if (d.is_null())
        it.duration.push_back(std::nullopt);
      else if (d.is_number())
        it.duration.push_back(d.get<double>());
      else
        return InvalidArgument(w + ": duration_s." + a.id + " must be a number or null");
    }
    auto e = GetNum(t, "energy", w, 0.0, false);
    if (!e.ok()) return e.status();
    it.energy = *e;
    inst.tasks.push_back(std::move(it));
  }
  for (std::size_t i = 0; i < j["tasks"].size(); ++i) {
    const json& t = j["tasks"][i];
    if (!t.contains("after")) continue;
    if (!t["after"].is_array())
      return InvalidArgument("instance: " + inst.tasks[i].id + ".after must be a list");
    for (const auto& p : t["after"]) {
      if (!p.is_string() || !idx.count(p.get<std::string>()))
        return InvalidArgument("instance: " + inst.tasks[i].id + ".after names an unknown task");
      inst.tasks[i].preds.push_back(idx[p.get<std::string>()]);
    }
  }
  HRC_RETURN_IF_ERROR(Validate(inst));
  return inst;
}

Result<Instance> InstanceFromCell(const Cell& cell, const WorkloadParams& wp) {
  Instance inst;
  inst.name = cell.name;
  inst.workload = wp;
  for (const auto& a : cell.agents) inst.agents.push_back({a.id, a.kind});
  std::map<std::string, int> idx;
  for (std::size_t i = 0; i < cell.tasks.size(); ++i) idx[cell.tasks[i].id] = static_cast<int>(i);
  for (const auto& t : cell.tasks) {
    InstanceTask it;
    it.id = t.id;
    for (const auto& p : t.after) it.preds.push_back(idx.at(p));
    for (const auto& a : cell.agents) {
      std::optional<double> d =
          a.kind == AgentKind::kHuman ? t.duration_human_s : t.duration_robot_s;
      if (d && EvaluateTask(t, a, cell).C == 0) d.reset();
      it.duration.push_back(d);
    }
    auto e = Energy(cell.workload, t.posture);
    if (!e.ok()) return e.status().Prefixed("task " + t.id);
    it.energy = *e;
    inst.tasks.push_back(std::move(it));
  }
  HRC_RETURN_IF_ERROR(Validate(inst));
  return inst;
}

Instance Generate(const GeneratorParams& p) {
  Rng rng(p.seed * 0x100000001B3ull + static_cast<uint64_t>(p.tasks));
  Instance inst;
  char name[160];
  std::snprintf(name, sizeof name, "gen-n%d-d%.2f-s%.2f-i%.2f-seed%llu", p.tasks, p.density,
                p.robot_slowdown, p.robot_incapable_share, static_cast<unsigned long long>(p.seed));
  inst.name = name;
  inst.agents = {{"human", AgentKind::kHuman}, {"robot", AgentKind::kRobot}};
  inst.workload = p.workload;
  const int window = 8;  // arcs only between tasks at most this far apart: assembly-like depth
  for (int i = 0; i < p.tasks; ++i) {
    InstanceTask t;
    t.id = "G" + std::to_string(i + 1);
    for (int k = std::max(0, i - window); k < i; ++k)
      if (rng.Unit() < p.density) t.preds.push_back(k);
    double h = 2.0 + 10.0 * rng.Unit();  // 2-12 s, crusher-like
    double noise = 0.7 + 0.6 * rng.Unit();
    t.duration = {h, p.robot_slowdown * h * noise};
    bool incapable = rng.Unit() < p.robot_incapable_share;
    if (incapable) t.duration[1].reset();
    t.energy = 0.05 + 0.45 * rng.Unit();
    inst.tasks.push_back(std::move(t));
  }
  return inst;
}

double LowerBound(const Instance& inst) {
  const int n = static_cast<int>(inst.tasks.size());
  const int m = static_cast<int>(inst.agents.size());
  auto fastest = [&](int i) {
    double best = 1e300;
    for (const auto& d : inst.tasks[i].duration)
      if (d) best = std::min(best, *d);
    return best;
  };
  // Critical path with the fastest capable durations.
  std::vector<double> finish(n, 0);
  double cp = 0;
  for (int i : TopologicalOrder(inst)) {
    double s = 0;
    for (int p : inst.tasks[i].preds) s = std::max(s, finish[p]);
    finish[i] = s + fastest(i);
    cp = std::max(cp, finish[i]);
  }
  // Work only one agent can do, and the fractional split of the rest.
  std::vector<double> fixed(m, 0);
  double lp = 0;
  if (m == 2) {
    struct Flex {
      double a, b;
    };
    std::vector<Flex> flex;
    for (const auto& t : inst.tasks) {
      if (t.duration[0] && t.duration[1])
        flex.push_back({*t.duration[0], *t.duration[1]});
      else if (t.duration[0])
        fixed[0] += *t.duration[0];
      else
        fixed[1] += *t.duration[1];
    }
    // min T s.t. fixed0 + sum x_i a_i <= T, fixed1 + sum (1-x_i) b_i <= T, x in [0,1].
    // Give agent 0 the tasks with the smallest a/b first; T(k) along the sorted prefix is
    // the max of two monotone sequences; the LP optimum is at their crossing.
    std::sort(flex.begin(), flex.end(),
              [](const Flex& x, const Flex& y) { return x.a * y.b < y.a * x.b; });
    double load0 = fixed[0], load1 = fixed[1];
    for (const auto& f : flex) load1 += f.b;
    lp = std::max(load0, load1);
    for (const auto& f : flex) {
      // Move task from agent 1 to agent 0 fractionally: loads change by x a and -x b.
      if (load0 >= load1) break;
      double x = std::min(1.0, (load1 - load0) / (f.a + f.b));
      load0 += x * f.a;
      load1 -= x * f.b;
      lp = std::min(lp, std::max(load0, load1));
    }
  } else {
    for (const auto& t : inst.tasks) {
      int cnt = 0, who = 0;
      for (int a = 0; a < m; ++a)
        if (t.duration[a]) ++cnt, who = a;
      if (cnt == 1) fixed[who] += *t.duration[who];
    }
    double total = 0;
    for (int i = 0; i < n; ++i) total += fastest(i);
    lp = total / m;
  }
  double lb = std::max(cp, lp);
  for (double f : fixed) lb = std::max(lb, f);
  return lb;
}

}  // namespace hrc::alloc
