// plugins/allocation/adapter.cc — short args -> Request, Decision -> agent (adapter.h).
#include "plugins/allocation/adapter.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "plugins/allocation/duration.h"

namespace hrc::alloc {

using nlohmann::json;

namespace {

constexpr const char* kWhere = "allocation config";

Status BadConfig(const std::string& field, const std::string& m) {
  return InvalidArgument(std::string(kWhere) + ": field '" + field + "': " + m);
}

Result<double> ConfigNum(const json& c, const char* key, double dflt, double lo) {
  if (!c.contains(key)) return dflt;
  if (!c[key].is_number() || !std::isfinite(c[key].get<double>()))
    return BadConfig(key, "expected a finite number");
  double v = c[key].get<double>();
  if (v < lo) return BadConfig(key, "must be >= " + std::to_string(lo));
  return v;
}

Status BadArgs(const std::string& m) { return InvalidArgument("allocation.allocate args: " + m); }

bool IsInt(const json& v) { return v.is_number_integer() || v.is_number_unsigned(); }

}  // namespace

namespace {

// The section's own fields (everything but the cell files) into *s and *w.
Status ApplyConfig(const json& c, AllocSetup* out, WorkloadParams* wout) {
  if (!c.is_object()) return InvalidArgument(std::string(kWhere) + ": expected a map");
  static const std::set<std::string> kKeys = {
      "cell_dir", "config_dir",      "cell",           "agents",      "policy",
      "e_limit",  "recovery_rate",   "excess_cap",     "rest_energy", "seed",
      "budget",   "learn_durations", "carry_incumbent"};
  for (auto it = c.begin(); it != c.end(); ++it)
    if (!kKeys.count(it.key()))
      return BadConfig(it.key(),
                       "unknown key (known: config_dir, cell, agents, policy, e_limit, "
                       "recovery_rate, excess_cap, rest_energy, seed, budget, learn_durations, "
                       "carry_incumbent)");
  AllocSetup& s = *out;
  if (c.contains("policy")) {
    if (!c["policy"].is_string())
      return BadConfig("policy", "expected greedy, sequential or planned");
    auto p = ParsePolicy(c["policy"].get<std::string>());
    if (!p)
      return BadConfig("policy", "'" + c["policy"].get<std::string>() +
                                     "': expected greedy, sequential or planned");
    s.policy = *p;
  }
  WorkloadParams& w = *wout;
  {
    auto l = ConfigNum(c, "e_limit", 0.4, -1e300);
    auto r = ConfigNum(c, "recovery_rate", 0.5, 0);
    auto x = ConfigNum(c, "excess_cap", 2.0, 0);
    auto e = ConfigNum(c, "rest_energy", 0.0, 0);
    for (auto* v : {&l, &r, &x, &e})
      if (!v->ok()) return v->status();
    w = {*l, *r, *x, *e};
  }
  if (c.contains("seed")) {
    if (!IsInt(c["seed"]) || (c["seed"].is_number_integer() && c["seed"].get<int64_t>() < 0))
      return BadConfig("seed", "expected a non-negative integer");
    s.seed = c["seed"].get<uint64_t>();
  }
  if (c.contains("learn_durations")) {
    if (!c["learn_durations"].is_boolean())
      return BadConfig("learn_durations", "expected true or false");
    s.learn_durations = c["learn_durations"].get<bool>();
  }
  if (c.contains("carry_incumbent")) {
    if (!c["carry_incumbent"].is_boolean())
      return BadConfig("carry_incumbent", "expected true or false");
    s.carry_incumbent = c["carry_incumbent"].get<bool>();
  }
  if (c.contains("budget")) {
    const json& b = c["budget"];
    if (!b.is_object())
      return BadConfig("budget", "expected {iterations, kick_after, kick_size, placements}");
    for (auto it = b.begin(); it != b.end(); ++it)
      if (it.key() != "iterations" && it.key() != "kick_after" && it.key() != "kick_size" &&
          it.key() != "placements")
        return BadConfig("budget." + it.key(),
                         "unknown key (known: iterations, kick_after, kick_size, placements)");
    for (auto [key, field, lo, hi] : {std::tuple{"iterations", &s.budget.iterations, 0, 10'000'000},
                                      std::tuple{"kick_after", &s.budget.kick_after, 1, 10'000'000},
                                      std::tuple{"kick_size", &s.budget.kick_size, 0, 1000}}) {
      if (!b.contains(key)) continue;
      if (!b[key].is_number_integer() || b[key].get<int64_t>() < lo || b[key].get<int64_t>() > hi)
        return BadConfig(
            std::string("budget.") + key,
            "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      *field = static_cast<int>(b[key].get<int64_t>());
    }
    if (b.contains("placements")) {
      if (!b["placements"].is_number_integer() || b["placements"].get<int64_t>() < 0 ||
          b["placements"].get<int64_t>() > 1'000'000'000'000)
        return BadConfig("budget.placements",
                         "expected an integer in [0, 1000000000000] (0: no limit)");
      s.budget.placements = b["placements"].get<int64_t>();
    }
  }
  return Status::Ok();
}

}  // namespace

Result<AllocSetup> SetupFromInstance(Instance inst, const json& c) {
  AllocSetup s;
  HRC_RETURN_IF_ERROR(ApplyConfig(c, &s, &inst.workload));
  HRC_RETURN_IF_ERROR(Validate(inst));
  for (const auto& a : inst.agents) {
    if (a.kind == AgentKind::kHuman && s.human_id.empty()) s.human_id = a.id;
    if (a.kind == AgentKind::kRobot && s.robot_id.empty()) s.robot_id = a.id;
  }
  if (s.human_id.empty() || s.robot_id.empty())
    return BadConfig("agents", "the cell needs one human and one robot agent");
  s.instance = std::move(inst);
  s.workload_model = Calibrate(DefaultCalibration());
  return s;
}

Result<AllocSetup> SetupFromConfig(const json& c) {
  if (!c.is_object()) return InvalidArgument(std::string(kWhere) + ": expected a map");
  if (!c.contains("cell") || !c["cell"].is_string() || c["cell"].get<std::string>().empty())
    return BadConfig("cell",
                     "missing: the cell name, e.g. cell: crusher "
                     "(reads <config_dir>/cells/<cell>/tasks.yaml)");
  std::string cfg_dir = "..";
  if (c.contains("config_dir")) {
    if (!c["config_dir"].is_string()) return BadConfig("config_dir", "expected a path");
    cfg_dir = c["config_dir"].get<std::string>();
  }
  std::filesystem::path dir(cfg_dir);
  if (dir.is_relative() && c.contains("cell_dir") && c["cell_dir"].is_string())
    dir = std::filesystem::path(c["cell_dir"].get<std::string>()) / dir;
  dir = dir.lexically_normal();
  std::vector<std::string> agents = {"human", "panda"};
  if (c.contains("agents")) {
    if (!c["agents"].is_array() || c["agents"].empty())
      return BadConfig("agents", "expected a list of agent ids");
    agents.clear();
    for (const auto& a : c["agents"]) {
      if (!a.is_string()) return BadConfig("agents", "expected a list of agent ids");
      agents.push_back(a.get<std::string>());
    }
  }
  // Check the section's own fields before reading files, so a typo is named first.
  {
    AllocSetup probe;
    WorkloadParams wp;
    HRC_RETURN_IF_ERROR(ApplyConfig(c, &probe, &wp));
  }
  const std::string cell = c["cell"].get<std::string>();
  auto loaded = LoadCell(dir.string(), cell, agents);
  if (!loaded.ok())
    return loaded.status().Prefixed(std::string(kWhere) + ": field 'config_dir' = " + dir.string() +
                                    ", 'cell' = " + cell);
  WorkloadParams wp;
  auto inst = InstanceFromCell(*loaded, wp);
  if (!inst.ok()) return inst.status().Prefixed(std::string(kWhere) + ": cell " + cell);
  auto s = SetupFromInstance(std::move(*inst), c);
  if (s.ok()) s->workload_model = loaded->workload;
  return s;
}

bool IsFullRequest(const json& args) {
  return args.is_object() && (args.contains("version") || args.contains("tasks"));
}

Result<ShortArgs> ParseShortArgs(const AllocSetup& s, const json& j) {
  if (!j.is_object()) return BadArgs("expected a JSON object");
  ShortArgs a;
  if (!j.contains("agent") || !j["agent"].is_string() ||
      (j["agent"] != "human" && j["agent"] != "robot"))
    return BadArgs("agent: expected \"human\" or \"robot\"");
  a.agent = j["agent"].get<std::string>();
  if (!j.contains("now") || !IsInt(j["now"]) ||
      (j["now"].is_number_integer() && j["now"].get<int64_t>() < 0))
    return BadArgs("now: expected the virtual time in whole ms (the model's `now`, $now)");
  a.now_ms = j["now"].get<int64_t>();
  const std::vector<std::pair<const char*, const char*>> groups = {
      {"status", "status_"}, {"by", "by_"}, {"started", "started_"}, {"ended", "ended_"}};
  // The measured-energy groups (docs/allocation.md, "The short args form"): both or
  // neither; without them every task's energy is its posture profile's.
  const bool measured = j.contains("energy") || j.contains("samples");
  if (measured && !(j.contains("energy") && j.contains("samples")))
    return BadArgs(std::string(j.contains("energy") ? "samples" : "energy") +
                   ": missing; energy ($group:esum) and samples ($group:esamples) come "
                   "together");
  std::vector<std::pair<const char*, const char*>> all = groups;
  if (measured) {
    all.push_back({"energy", "esum_"});
    all.push_back({"samples", "esamples_"});
  }
  for (const auto& [g, prefix] : all) {
    if (!j.contains(g) || !j[g].is_object())
      return BadArgs(std::string(g) + ": expected the model's group object ($group:" +
                     (std::string(g) == "energy"    ? "esum"
                      : std::string(g) == "samples" ? "esamples"
                                                    : g) +
                     ")");
    for (auto it = j[g].begin(); it != j[g].end(); ++it) {
      const std::string& k = it.key();
      bool known = k.rfind(prefix, 0) == 0;
      if (known) {
        std::string id = k.substr(std::string(prefix).size());
        known = std::any_of(s.instance.tasks.begin(), s.instance.tasks.end(),
                            [&](const InstanceTask& t) { return t.id == id; });
      }
      if (!known)
        return BadArgs(std::string(g) + "." + k + ": no such task in the cell '" + s.instance.name +
                       "'");
    }
  }
  for (const auto& t : s.instance.tasks) {
    ShortTask st;
    const json& sv = j["status"].value("status_" + t.id, json());
    if (!sv.is_string() || (sv != "pending" && sv != "human" && sv != "robot" && sv != "done"))
      return BadArgs("status.status_" + t.id + ": expected pending, human, robot or done");
    st.status = sv.get<std::string>();
    const json& bv = j["by"].value("by_" + t.id, json());
    if (!bv.is_string() || (bv != "none" && bv != "human" && bv != "robot"))
      return BadArgs("by.by_" + t.id + ": expected none, human or robot");
    st.by = bv.get<std::string>();
    for (auto [g, field] :
         {std::pair{"started", &st.started_ms}, std::pair{"ended", &st.ended_ms}}) {
      const json& v = j[g].value(std::string(g) + "_" + t.id, json());
      if (!IsInt(v) || (v.is_number_integer() && v.get<int64_t>() < 0))
        return BadArgs(std::string(g) + "." + g + "_" + t.id + ": expected whole ms >= 0");
      *field = v.get<int64_t>();
    }
    const bool running = st.status == "human" || st.status == "robot";
    if (running && st.by != "none" && st.by != st.status)
      return BadArgs("by.by_" + t.id + " = " + st.by + " but status.status_" + t.id + " = " +
                     st.status);
    if (running && st.by == "none") st.by = st.status;
    if (measured) {
      for (auto [g, key, field] : {std::tuple{"energy", "esum_", &st.esum_uj},
                                   std::tuple{"samples", "esamples_", &st.esamples}}) {
        const std::string k = std::string(key) + t.id;
        const json& v = j[g].value(k, json());
        if (!IsInt(v) || (v.is_number_integer() && v.get<int64_t>() < 0))
          return BadArgs(std::string(g) + "." + k + ": expected an integer >= 0 (" +
                         (std::string(g) == "energy" ? "the sum of the task's allocation.energy "
                                                       "energy_uj"
                                                     : "how many samples were summed") +
                         ")");
        *field = v.get<int64_t>();
      }
      if (st.esamples == 0 && st.esum_uj != 0)
        return BadArgs("energy.esum_" + t.id + " = " + std::to_string(st.esum_uj) +
                       " but samples.esamples_" + t.id + " = 0");
    }
    if (st.status != "pending" && st.started_ms > a.now_ms)
      return BadArgs("started.started_" + t.id + " = " + std::to_string(st.started_ms) +
                     " is after now = " + std::to_string(a.now_ms));
    a.tasks.push_back(st);
  }
  return a;
}

namespace {

const std::string& CellAgent(const AllocSetup& s, const std::string& model_agent) {
  return model_agent == "human" ? s.human_id : s.robot_id;
}

}  // namespace

int64_t OriginMs(const ShortArgs& a) {
  int64_t o = a.now_ms;
  for (const auto& t : a.tasks)
    if (t.status != "pending") o = std::min(o, t.started_ms);
  return o;
}

double TaskEnergy(const AllocSetup& s, const ShortArgs& a, std::size_t i) {
  const ShortTask& t = a.tasks[i];
  if (t.esamples > 0) return static_cast<double>(t.esum_uj) / static_cast<double>(t.esamples) / 1e6;
  return s.instance.tasks[i].energy;
}

std::vector<TaskInterval> Intervals(const AllocSetup& s, const ShortArgs& a) {
  std::vector<std::pair<int64_t, std::size_t>> order;
  for (std::size_t i = 0; i < a.tasks.size(); ++i)
    if (a.tasks[i].status != "pending" && a.tasks[i].by != "none")
      order.push_back({a.tasks[i].started_ms, i});
  std::sort(order.begin(), order.end());
  std::vector<TaskInterval> out;
  for (const auto& [start, i] : order) {
    const ShortTask& t = a.tasks[i];
    TaskInterval iv;
    iv.task = s.instance.tasks[i].id;
    iv.agent = CellAgent(s, t.by);
    iv.done = t.status == "done";
    iv.start_s = static_cast<double>(start) / 1000.0;
    int64_t end = iv.done ? std::max(t.ended_ms, start) : std::max(a.now_ms, start);
    iv.end_s = static_cast<double>(end) / 1000.0;
    iv.energy = TaskEnergy(s, a, i);
    iv.samples = t.esamples;
    out.push_back(iv);
  }
  return out;
}

WorkloadState IntegrateWorkload(const std::vector<TaskInterval>& intervals,
                                const std::string& human_id, double origin_s, double until_s,
                                const WorkloadParams& p, std::vector<WorkloadPoint>* curve) {
  WorkloadState ws;
  double cur = origin_s;
  auto point = [&](double e) {
    if (curve) curve->push_back({cur - origin_s, e, Eq5(ws), ws.excess});
  };
  point(p.rest_energy);
  for (const auto& iv : intervals) {
    if (iv.agent != human_id) continue;
    double s0 = std::max(iv.start_s, cur), e1 = std::min(iv.end_s, until_s);
    if (s0 >= until_s) break;
    if (s0 > cur) {
      ws = Advance(ws, p.rest_energy, s0 - cur, p);
      cur = s0;
      point(iv.energy);
    } else if (curve && !curve->empty()) {
      curve->back().energy = iv.energy;
    }
    if (e1 > cur) {
      ws = Advance(ws, iv.energy, e1 - cur, p);
      cur = e1;
      point(p.rest_energy);
    }
  }
  if (until_s > cur) {
    ws = Advance(ws, p.rest_energy, until_s - cur, p);
    cur = until_s;
    point(p.rest_energy);
  }
  return ws;
}

Result<DurationModel> LearnDurations(const AllocSetup& s, const ShortArgs& a,
                                     std::vector<DurationUpdate>* updates) {
  const Instance& inst = s.instance;
  const int n = static_cast<int>(inst.tasks.size());
  const int m = static_cast<int>(inst.agents.size());
  DurationModel dm;
  for (const auto& t : inst.tasks)
    for (int k = 0; k < m; ++k)
      if (t.duration[k]) dm.base[{t.id, inst.agents[k].id}] = *t.duration[k];
  if (!s.learn_durations) return dm;
  std::vector<std::pair<int64_t, int>> done;
  for (int i = 0; i < n; ++i)
    if (a.tasks[i].status == "done" && a.tasks[i].by != "none")
      done.push_back({a.tasks[i].ended_ms, i});
  std::sort(done.begin(), done.end());
  for (const auto& [end, i] : done) {
    const ShortTask& t = a.tasks[i];
    if (end <= t.started_ms) continue;  // no measurable duration
    const std::string& id = inst.tasks[i].id;
    const std::string& who = CellAgent(s, t.by);
    const double observed = static_cast<double>(end - t.started_ms) / 1000.0;
    auto u = Update(dm, id, who, observed);
    if (!u.ok()) return BadArgs("by.by_" + id + " = " + t.by + ": " + u.status().message());
    if (updates) {
      DurationUpdate du;
      du.task = id;
      du.agent = who;
      du.ended_ms = end;
      du.observed_s = observed;
      du.expected_before_s = Expected(dm, id, who).value_or(0);
      du.expected_after_s = Expected(*u, id, who).value_or(0);
      du.base_s = dm.base.at({id, who});
      auto f = dm.factor.find(who);
      du.factor_before = f == dm.factor.end() ? 1.0 : f->second;
      du.factor_after = u->factor.at(who);
      auto o = dm.observed.find({id, who});
      if (o != dm.observed.end()) {
        du.observed_n = o->second.first;
        du.observed_mean_s = o->second.second;
      }
      du.factor_rate = dm.factor_rate;
      du.prior_weight = dm.prior_weight;
      updates->push_back(std::move(du));
    }
    dm = std::move(*u);
  }
  return dm;
}

json DurationUpdateJson(const DurationUpdate& u) {
  return {{"task", u.task},
          {"agent", u.agent},
          {"observed_s", u.observed_s},
          {"expected_before_s", u.expected_before_s},
          {"expected_after_s", u.expected_after_s},
          {"factor_after", u.factor_after},
          {"inputs",
           {{"base_s", u.base_s},
            {"factor", u.factor_before},
            {"observed_n", u.observed_n},
            {"observed_mean_s", u.observed_mean_s},
            {"factor_rate", u.factor_rate},
            {"prior_weight", u.prior_weight}}}};
}

json RerunDurationUpdate(const json& rec) {
  try {
    const json& in = rec.at("inputs");
    const std::string task = rec.at("task").get<std::string>();
    const std::string agent = rec.at("agent").get<std::string>();
    DurationModel m;
    m.base[{task, agent}] = in.at("base_s").get<double>();
    m.factor[agent] = in.at("factor").get<double>();
    const int n = in.at("observed_n").get<int>();
    if (n > 0) m.observed[{task, agent}] = {n, in.at("observed_mean_s").get<double>()};
    m.factor_rate = in.at("factor_rate").get<double>();
    m.prior_weight = in.at("prior_weight").get<double>();
    const double observed = rec.at("observed_s").get<double>();
    auto u = Update(m, task, agent, observed);
    if (!u.ok()) return {{"error", u.status().ToString()}};
    DurationUpdate du;
    du.task = task;
    du.agent = agent;
    du.observed_s = observed;
    du.expected_before_s = Expected(m, task, agent).value_or(0);
    du.expected_after_s = Expected(*u, task, agent).value_or(0);
    du.factor_after = u->factor.at(agent);
    du.base_s = m.base.at({task, agent});
    du.factor_before = m.factor.at(agent);
    du.observed_n = n;
    du.observed_mean_s = n > 0 ? m.observed.at({task, agent}).second : 0.0;
    du.factor_rate = m.factor_rate;
    du.prior_weight = m.prior_weight;
    return DurationUpdateJson(du);
  } catch (const json::exception& e) {
    return {{"error", std::string("duration_update: ") + e.what()}};
  }
}

namespace {

// The full request for parsed short args under the learned duration model.
Result<Request> RequestFrom(const AllocSetup& s, const ShortArgs& a, const DurationModel& dm) {
  const Instance& inst = s.instance;
  const int n = static_cast<int>(inst.tasks.size());
  const int m = static_cast<int>(inst.agents.size());
  Request r;
  r.policy = s.policy;
  r.now_s = static_cast<double>(a.now_ms) / 1000.0;
  r.seed = s.seed * 1000003ull + static_cast<uint64_t>(a.now_ms);
  r.workload = inst.workload;
  r.budget = s.budget;
  for (const auto& ag : inst.agents) {
    RequestAgent ra;
    ra.id = ag.id;
    ra.kind = ag.kind;
    ra.available = true;
    ra.free_at_s = r.now_s;
    r.agents.push_back(ra);
  }
  for (int i = 0; i < n; ++i) {
    const ShortTask& st = a.tasks[i];
    if (st.status == "done") continue;
    const InstanceTask& it = inst.tasks[i];
    RequestTask t;
    t.id = it.id;
    for (int q : it.preds)
      if (a.tasks[q].status != "done") t.after.push_back(inst.tasks[q].id);
    t.status = t.after.empty() ? TaskStatus::kReady : TaskStatus::kBlocked;
    for (int k = 0; k < m; ++k) t.duration.push_back(Expected(dm, it.id, inst.agents[k].id));
    t.energy = it.energy;  // the expectation for a task still to come
    if (st.status == "human" || st.status == "robot") {
      const std::string& who = CellAgent(s, st.by);
      int k = 0;
      while (k < m && inst.agents[k].id != who) ++k;
      if (!r.agents[k].available)
        return BadArgs("status.status_" + it.id + ": the " + st.status + " already runs " +
                       r.agents[k].running_task);
      if (!t.after.empty())
        return BadArgs("status.status_" + it.id + " = " + st.status + " but its predecessor " +
                       t.after.front() + " is not done");
      if (!t.duration[k])
        return BadArgs("status.status_" + it.id + " = " + st.status + ", who is not capable of it");
      t.status = TaskStatus::kRunning;
      t.agent = who;
      if (who == s.human_id) t.energy = TaskEnergy(s, a, static_cast<std::size_t>(i));
      r.agents[k].available = false;
      r.agents[k].running_task = it.id;
      r.agents[k].free_at_s = static_cast<double>(st.started_ms) / 1000.0 + *t.duration[k];
    }
    r.tasks.push_back(std::move(t));
  }
  const int64_t origin = OriginMs(a);
  r.workload_state =
      IntegrateWorkload(Intervals(s, a), s.human_id, static_cast<double>(origin) / 1000.0, r.now_s,
                        inst.workload, nullptr);
  return r;
}

}  // namespace

ShortArgs Truncate(const ShortArgs& a, int64_t tau) {
  ShortArgs t;
  t.agent = a.agent;
  t.now_ms = tau;
  for (const ShortTask& x : a.tasks) {
    ShortTask y;
    if (x.status == "done" && x.ended_ms <= tau) {
      y = x;
    } else if (x.status != "pending" && x.by != "none" && x.started_ms < tau) {
      y.status = x.by;  // running at tau on the agent that took it
      y.by = x.by;
      y.started_ms = x.started_ms;
    } else {
      y.status = "pending";
      y.by = "none";
    }
    t.tasks.push_back(y);
  }
  return t;
}

std::optional<Plan> RestrictPlan(const Plan& plan, const Request& r) {
  std::map<std::string, int> open;  // not running: ready or blocked
  std::map<std::string, int> agent;
  for (std::size_t a = 0; a < r.agents.size(); ++a) agent[r.agents[a].id] = static_cast<int>(a);
  for (std::size_t i = 0; i < r.tasks.size(); ++i)
    if (r.tasks[i].status != TaskStatus::kRunning) open[r.tasks[i].id] = static_cast<int>(i);
  Plan out;
  std::set<std::string> seen;
  for (std::size_t k = 0; k < plan.order.size() && k < plan.agent.size(); ++k) {
    auto t = open.find(plan.order[k]);
    if (t == open.end() || !seen.insert(plan.order[k]).second) continue;
    auto a = agent.find(plan.agent[k]);
    if (a == agent.end() || !r.tasks[t->second].duration[a->second]) return std::nullopt;
    out.order.push_back(plan.order[k]);
    out.agent.push_back(plan.agent[k]);
  }
  if (out.order.size() != open.size()) return std::nullopt;
  return out;
}

namespace {

// The state a chain plan was made in, as a key: the instant and every task's fields.
std::string Fingerprint(const ShortArgs& t) {
  std::string k = std::to_string(t.now_ms);
  for (const auto& x : t.tasks)
    k += ";" + x.status + "," + x.by + "," + std::to_string(x.started_ms) + "," +
         std::to_string(x.ended_ms) + "," + std::to_string(x.esum_uj) + "," +
         std::to_string(x.esamples);
  return k;
}

// The request for parsed args with the duration model they imply.
Result<Request> RequestAt(const AllocSetup& s, const ShortArgs& a) {
  auto dm = LearnDurations(s, a, nullptr);
  if (!dm.ok()) return dm.status();
  return RequestFrom(s, a, *dm);
}

// A decision's full plan: the tasks it starts now, then its plan of the rest.
Plan FullPlan(const Decision& d) {
  Plan p;
  for (const auto& st : d.starts) {
    p.order.push_back(st.task);
    p.agent.push_back(st.agent);
  }
  if (d.plan) {
    p.order.insert(p.order.end(), d.plan->order.begin(), d.plan->order.end());
    p.agent.insert(p.agent.end(), d.plan->agent.begin(), d.plan->agent.end());
  }
  return p;
}

constexpr std::size_t kMemoCap = 4096;  // chain plans kept; then the memo starts afresh

}  // namespace

std::optional<ChainStep> ChainPlan(const AllocSetup& s, const ShortArgs& a) {
  if (s.policy != Policy::kPlanned || !s.carry_incumbent) return std::nullopt;
  std::set<int64_t> at = {a.now_ms};
  bool taken = false;
  for (const auto& x : a.tasks) {
    taken = taken || x.status != "pending";
    if (x.status == "done" && x.by != "none" && x.ended_ms <= a.now_ms) at.insert(x.ended_ms);
  }
  const int64_t origin = OriginMs(a);
  if (taken) at.insert(origin);
  std::vector<ShortArgs> states;
  std::vector<std::string> keys;
  for (int64_t tau : at) {
    if (taken && tau < origin) continue;
    states.push_back(Truncate(a, tau));
    keys.push_back(Fingerprint(states.back()));
  }
  // The latest plan already made, then the instants after it in order.
  std::optional<ChainStep> prev;
  std::size_t from = 0;
  {
    std::lock_guard<std::mutex> lock(s.memo->mu);
    for (std::size_t j = keys.size(); j-- > 0;) {
      auto it = s.memo->plans.find(keys[j]);
      if (it != s.memo->plans.end()) {
        prev = it->second;
        from = j + 1;
        break;
      }
    }
  }
  for (std::size_t j = from; j < states.size(); ++j) {
    auto r = RequestAt(s, states[j]);
    if (!r.ok()) return std::nullopt;  // the args' history does not read at this instant
    if (prev) r->incumbent = RestrictPlan(prev->plan, *r);
    auto d = Decide(*r);
    if (!d.ok()) return std::nullopt;
    ChainStep step;
    step.plan = FullPlan(*d);
    step.search = {
        {"at_s", r->now_s},
        {"iterations", d->reason.value("iterations", 0)},
        {"placements", d->reason.value("placements", int64_t{0})},
        {"passes", d->reason.value("passes", 0)},
        {"plan_makespan_s", d->predicted_makespan_s},
        {"plan_violation", d->reason.value("plan_violation", 0.0)},
        {"budget", {{"iterations", r->budget.iterations}, {"placements", r->budget.placements}}}};
    prev = step;
    std::lock_guard<std::mutex> lock(s.memo->mu);
    if (s.memo->plans.size() >= kMemoCap) s.memo->plans.clear();
    s.memo->plans[keys[j]] = std::move(step);
    ++s.memo->computed;
  }
  return prev;
}

namespace {

// RequestAt for the short form: for the planned policy the chain's plan at now as the
// incumbent and no search of its own (the chain searched at this instant); `search` gets
// what that search used.
Result<Request> RequestWithIncumbent(const AllocSetup& s, const ShortArgs& a,
                                     const DurationModel& dm, json* search = nullptr) {
  auto r = RequestFrom(s, a, dm);
  if (!r.ok()) return r.status();
  if (auto step = ChainPlan(s, a)) {
    r->incumbent = RestrictPlan(step->plan, *r);
    if (r->incumbent) {
      r->budget.iterations = 0;
      r->budget.placements = 0;
      if (search) *search = step->search;
    }
  }
  return r;
}

}  // namespace

Result<Request> BuildRequest(const AllocSetup& s, const json& args) {
  auto parsed = ParseShortArgs(s, args);
  if (!parsed.ok()) return parsed.status();
  auto dm = LearnDurations(s, *parsed, nullptr);
  if (!dm.ok()) return dm.status();
  return RequestWithIncumbent(s, *parsed, *dm);
}

AgentDecision MapDecision(const json& request, const json& answer, const std::string& agent) {
  AgentDecision d;
  std::string id;
  if (request.contains("agents") && request["agents"].is_array())
    for (const auto& a : request["agents"]) {
      if (!a.is_object() || !a.contains("id") || !a["id"].is_string()) continue;
      if (a.value("kind", std::string()) == agent) {
        id = a["id"].get<std::string>();
        break;
      }
    }
  if (!id.empty() && answer.contains("starts") && answer["starts"].is_array())
    for (const auto& st : answer["starts"])
      if (st.is_object() && st.value("agent", std::string()) == id && st.contains("task") &&
          st["task"].is_string()) {
        d.decision = "start";
        d.task = st["task"].get<std::string>();
        return d;
      }
  bool left = false;
  if (request.contains("tasks") && request["tasks"].is_array())
    for (const auto& t : request["tasks"])
      if (t.is_object() && t.value("status", std::string()) != "running") left = true;
  d.decision = left ? "wait" : "none";
  return d;
}

namespace {

json ResultJson(const std::string& agent, const json& request, const json& answer) {
  AgentDecision d = MapDecision(request, answer, agent);
  json out = {{"decision", d.decision},
              {"agent", agent},
              {"policy", answer.value("policy", request.value("policy", std::string()))},
              {"request", request},
              {"answer", answer}};
  if (d.decision == "start") out["task"] = d.task;
  return out;
}

}  // namespace

Result<json> AllocateShort(const AllocSetup& s, const json& args) {
  auto parsed = ParseShortArgs(s, args);
  if (!parsed.ok()) return parsed.status();
  const ShortArgs& a = *parsed;
  std::vector<DurationUpdate> updates;
  auto dm = LearnDurations(s, a, &updates);
  if (!dm.ok()) return dm.status();
  json search;
  auto r = RequestWithIncumbent(s, a, *dm, &search);
  if (!r.ok()) return r.status();
  json req = ToJson(*r);
  auto ans = DecideJson(req);
  if (!ans.ok()) return ans.status();
  json out = ResultJson(a.agent, req, *ans);
  if (!search.is_null()) out["plan_search"] = search;  // the chain's search at this instant
  // The asking agent's own completion at this instant (docs/allocation.md, "Duration
  // updates"): the update it made, recorded once in this agent's next result.
  for (const auto& u : updates) {
    if (u.ended_ms != a.now_ms || u.agent != CellAgent(s, a.agent)) continue;
    out["duration_update"] = DurationUpdateJson(u);
  }
  return out;
}

Result<json> Allocate(const AllocSetup* setup, const json& args) {
  if (IsFullRequest(args)) return DecideJson(args);
  if (setup == nullptr)
    return FailedPrecondition(
        "allocation.allocate: the short args form {agent, now, status, by, started, ended} "
        "needs the plugin's config section (plugins: {hrc.allocation.hfsm: {config_dir, cell, "
        "policy, ...}} in the cell file); without one only the full request form works");
  return AllocateShort(*setup, args);
}

namespace {

Status BadEnergy(const std::string& m) { return InvalidArgument("allocation.energy args: " + m); }

}  // namespace

Result<json> EnergyOfPosture(const WorkloadModel& m, const json& args) {
  std::string joints;
  for (const auto& [joint, rest] : m.rest_deg) joints += (joints.empty() ? "" : ", ") + joint;
  if (!args.is_object())
    return BadEnergy("expected a JSON object of joint angles in degrees (" + joints + ")");
  for (auto it = args.begin(); it != args.end(); ++it)
    if (!m.rest_deg.count(it.key()))
      return BadEnergy("field '" + it.key() + "': not a joint of the workload model (" + joints +
                       ")");
  JointAngles angles;
  for (const auto& [joint, rest] : m.rest_deg) {
    if (!args.contains(joint))
      return BadEnergy("field '" + joint + "': missing (every joint is needed: " + joints + ")");
    const json& v = args[joint];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || std::fabs(v.get<double>()) > 360)
      return BadEnergy("field '" + joint + "': expected an angle in degrees in [-360, 360], got " +
                       v.dump());
    angles[joint] = v.get<double>();
  }
  auto e = Energy(m, angles);
  if (!e.ok()) return e.status();
  json used = json::object();
  for (const auto& [joint, rest] : m.rest_deg)
    used[joint] = {{"rest_deg", rest}, {"k", m.stiffness.at(joint)}};
  return json{{"energy_uj", static_cast<int64_t>(std::llround(*e * 1e6))},
              {"energy", *e},
              {"joints", used}};
}

json RerunEnergy(const json& args, const json& recorded) {
  if (!recorded.is_object() || !recorded.contains("joints") || !recorded["joints"].is_object())
    return {{"error", "the recorded allocation.energy result has no joints {rest_deg, k}"}};
  WorkloadModel m;
  for (const auto& [joint, p] : recorded["joints"].items()) {
    if (!p.is_object() || !p.contains("rest_deg") || !p["rest_deg"].is_number() ||
        !p.contains("k") || !p["k"].is_number())
      return {{"error", "the recorded joints." + joint + " is not {rest_deg, k}"}};
    m.rest_deg[joint] = p["rest_deg"].get<double>();
    m.stiffness[joint] = p["k"].get<double>();
  }
  auto r = EnergyOfPosture(m, args);
  if (!r.ok()) return {{"error", r.status().ToString()}};
  return *r;
}

json RerunAllocate(const json& args, const json& recorded) {
  if (recorded.is_object() && recorded.contains("request") && recorded.contains("answer")) {
    const json& req = recorded["request"];
    auto ans = DecideJson(req);
    if (!ans.ok()) return {{"error", ans.status().ToString()}};
    json out = ResultJson(recorded.value("agent", std::string()), req, *ans);
    if (recorded.contains("duration_update"))
      out["duration_update"] = RerunDurationUpdate(recorded["duration_update"]);
    // The chain's search record is not re-run here (that needs the setup): the decision
    // is, from the request that carries the chain's plan. Replay through the plugin
    // (docs/allocation.md, "Replay re-run") recomputes it from the args.
    if (recorded.contains("plan_search")) out["plan_search"] = recorded["plan_search"];
    return out;
  }
  auto ans = DecideJson(args);
  if (!ans.ok()) return {{"error", ans.status().ToString()}};
  return *ans;
}

}  // namespace hrc::alloc
