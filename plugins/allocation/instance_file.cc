// plugins/allocation/instance_file.cc — the user's instance file (instance_file.h; the
// format is docs/allocation.md, "Your own instance file").
#include "plugins/allocation/instance_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "plugins/allocation/workload.h"

namespace hrc::alloc {
namespace {

// "file:line:col: field: message" (line and column 1-based, as editors show them).
struct Ctx {
  std::string file;
  Status Bad(const YAML::Node& at, const std::string& field, const std::string& m) const {
    std::string where = file;
    if (at.IsDefined() && at.Mark().line >= 0)
      where +=
          ":" + std::to_string(at.Mark().line + 1) + ":" + std::to_string(at.Mark().column + 1);
    return InvalidArgument(where + ": " + field + ": " + m);
  }
};

const std::set<std::string> kTopKeys = {"version", "name", "agents", "workload", "tasks"};
const std::set<std::string> kTaskKeys = {"id",      "name",     "after",  "duration", "duration_s",
                                         "capable", "subtasks", "energy", "posture"};
const char* kTaskKeysText =
    "id, name, after, duration (or duration_s), capable, subtasks, energy, posture";

Result<double> Number(const Ctx& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) return c.Bad(n, field, "expected a number");
  try {
    double v = n.as<double>();
    if (!std::isfinite(v)) return c.Bad(n, field, "must be finite");
    return v;
  } catch (const YAML::Exception&) {
    return c.Bad(n, field, "expected a number, got '" + n.Scalar() + "'");
  }
}

Result<std::string> Text(const Ctx& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar() || n.Scalar().empty()) return c.Bad(n, field, "expected a non-empty string");
  return n.Scalar();
}

Result<std::vector<std::string>> TextList(const Ctx& c, const YAML::Node& n,
                                          const std::string& field) {
  std::vector<std::string> out;
  if (n.IsNull()) return out;
  if (!n.IsSequence()) return c.Bad(n, field, "expected a list of ids, e.g. [a, b]");
  for (std::size_t i = 0; i < n.size(); ++i) {
    auto s = Text(c, n[i], field + "[" + std::to_string(i) + "]");
    if (!s.ok()) return s.status();
    out.push_back(*s);
  }
  return out;
}

#define HRC_IF_ASSIGN(lhs, expr)              \
  do {                                        \
    auto hrc_r_ = (expr);                     \
    if (!hrc_r_.ok()) return hrc_r_.status(); \
    lhs = std::move(*hrc_r_);                 \
  } while (0)

Status ParseAgents(const Ctx& c, const YAML::Node& n, Instance* inst) {
  auto add = [&](const YAML::Node& at, const std::string& field, const std::string& id,
                 const std::string& kind) -> Status {
    if (kind != "human" && kind != "robot")
      return c.Bad(at, field, "'" + kind + "': expected human or robot");
    for (const auto& a : inst->agents)
      if (a.id == id) return c.Bad(at, field, "duplicate agent id '" + id + "'");
    inst->agents.push_back({id, kind == "human" ? AgentKind::kHuman : AgentKind::kRobot});
    return Status::Ok();
  };
  if (n.IsMap()) {  // {alice: human, arm: robot}
    for (auto it = n.begin(); it != n.end(); ++it) {
      std::string id;
      HRC_IF_ASSIGN(id, Text(c, it->first, "agents"));
      std::string kind;
      HRC_IF_ASSIGN(kind, Text(c, it->second, "agents." + id));
      HRC_RETURN_IF_ERROR(add(it->second, "agents." + id, id, kind));
    }
  } else if (n.IsSequence()) {  // [{id: alice, kind: human}, ...]
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string f = "agents[" + std::to_string(i) + "]";
      if (!n[i].IsMap()) return c.Bad(n[i], f, "expected {id, kind}");
      std::string id, kind;
      HRC_IF_ASSIGN(id, Text(c, n[i]["id"], f + ".id"));
      HRC_IF_ASSIGN(kind, Text(c, n[i]["kind"], f + ".kind"));
      HRC_RETURN_IF_ERROR(add(n[i]["kind"], f + ".kind", id, kind));
    }
  } else {
    return c.Bad(n, "agents", "expected a map id: human|robot, e.g. {alice: human, arm: robot}");
  }
  if (inst->agents.empty()) return c.Bad(n, "agents", "at least one agent is needed");
  int humans = 0;
  for (const auto& a : inst->agents) humans += a.kind == AgentKind::kHuman;
  if (humans > 1) return c.Bad(n, "agents", "at most one human (the workload is the worker's)");
  return Status::Ok();
}

Status ParseWorkload(const Ctx& c, const YAML::Node& n, WorkloadParams* w) {
  if (!n.IsMap())
    return c.Bad(n, "workload", "expected {limit, recovery_rate, excess_cap, rest_energy}");
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string k = it->first.Scalar();
    double* field = k == "limit"           ? &w->limit
                    : k == "recovery_rate" ? &w->recovery_rate
                    : k == "excess_cap"    ? &w->excess_cap
                    : k == "rest_energy"   ? &w->rest_energy
                                           : nullptr;
    if (!field)
      return c.Bad(it->first, "workload." + k,
                   "unknown key (known: limit, recovery_rate, excess_cap, rest_energy)");
    HRC_IF_ASSIGN(*field, Number(c, it->second, "workload." + k));
    if (k != "limit" && *field < 0) return c.Bad(it->second, "workload." + k, "must be >= 0");
  }
  return Status::Ok();
}

}  // namespace

Result<Instance> ParseInstanceText(const std::string& text, const std::string& file) {
  Ctx c{file};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                           std::to_string(e.mark.column + 1) + ": not YAML/JSON: " + e.msg);
  }
  if (!root.IsMap()) return InvalidArgument(file + ": expected a map with agents and tasks");
  for (auto it = root.begin(); it != root.end(); ++it)
    if (!kTopKeys.count(it->first.Scalar()))
      return c.Bad(it->first, it->first.Scalar(),
                   "unknown key (known: name, agents, workload, tasks; version 1 optional)");
  if (root["version"] && !(root["version"].IsScalar() && root["version"].Scalar() == "1"))
    return c.Bad(root["version"], "version", "only version 1 exists (or leave it out)");
  Instance inst;
  inst.name = file;
  if (root["name"]) HRC_IF_ASSIGN(inst.name, Text(c, root["name"], "name"));
  if (!root["agents"])
    return InvalidArgument(file + ": agents: missing, e.g. agents: {alice: human, arm: robot}");
  HRC_RETURN_IF_ERROR(ParseAgents(c, root["agents"], &inst));
  if (root["workload"]) HRC_RETURN_IF_ERROR(ParseWorkload(c, root["workload"], &inst.workload));
  const YAML::Node tasks = root["tasks"];
  if (!tasks) return InvalidArgument(file + ": tasks: missing (a list of tasks)");
  if (!tasks.IsSequence() || tasks.size() == 0)
    return c.Bad(tasks, "tasks", "expected a non-empty list of tasks, each {id, duration, ...}");
  std::map<std::string, int> index;
  std::vector<std::vector<std::pair<std::string, YAML::Node>>> after(tasks.size());
  const WorkloadModel posture_model = Calibrate(DefaultCalibration());
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const YAML::Node t = tasks[i];
    std::string f = "tasks[" + std::to_string(i) + "]";
    if (!t.IsMap()) return c.Bad(t, f, "expected a map {id, duration, after, ...}");
    InstanceTask task;
    if (!t["id"]) return c.Bad(t, f + ".id", "missing: every task needs an id");
    HRC_IF_ASSIGN(task.id, Text(c, t["id"], f + ".id"));
    f += " (" + task.id + ")";
    for (auto it = t.begin(); it != t.end(); ++it)
      if (!kTaskKeys.count(it->first.Scalar()))
        return c.Bad(it->first, f + "." + it->first.Scalar(),
                     std::string("unknown key (known: ") + kTaskKeysText + ")");
    if (!index.emplace(task.id, static_cast<int>(i)).second)
      return c.Bad(t["id"], f + ".id", "duplicate task id");
    // Durations: one number for every agent, or a map agent -> seconds (null: incapable).
    const YAML::Node d = t["duration"] ? t["duration"] : t["duration_s"];
    const std::string df = f + (t["duration"] ? ".duration" : ".duration_s");
    if (!d) return c.Bad(t, f + ".duration", "missing: seconds, or a map agent: seconds");
    task.duration.assign(inst.agents.size(), std::nullopt);
    if (d.IsScalar()) {
      double v = 0;
      HRC_IF_ASSIGN(v, Number(c, d, df));
      if (!(v > 0)) return c.Bad(d, df, "expected a positive number of seconds");
      for (auto& x : task.duration) x = v;
    } else if (d.IsMap()) {
      for (auto it = d.begin(); it != d.end(); ++it) {
        const std::string aid = it->first.Scalar();
        auto ag = std::find_if(inst.agents.begin(), inst.agents.end(),
                               [&](const InstanceAgent& a) { return a.id == aid; });
        if (ag == inst.agents.end())
          return c.Bad(it->first, df + "." + aid, "not an agent of `agents`");
        if (it->second.IsNull()) continue;
        double v = 0;
        HRC_IF_ASSIGN(v, Number(c, it->second, df + "." + aid));
        if (!(v > 0))
          return c.Bad(it->second, df + "." + aid,
                       "expected a positive number of seconds or null (not capable)");
        task.duration[ag - inst.agents.begin()] = v;
      }
    } else {
      return c.Bad(d, df, "expected seconds, or a map agent: seconds");
    }
    // Capability (Eq. 2: the product over subtasks): an agent is capable of the task when
    // it has a duration, is in `capable` (if given) and in every subtask's `capable`.
    auto restrict = [&](const YAML::Node& n, const std::string& field) -> Status {
      std::vector<std::string> ids;
      HRC_IF_ASSIGN(ids, TextList(c, n, field));
      for (const auto& id : ids)
        if (std::none_of(inst.agents.begin(), inst.agents.end(),
                         [&](const InstanceAgent& a) { return a.id == id; }))
          return c.Bad(n, field, "'" + id + "' is not an agent of `agents`");
      for (std::size_t a = 0; a < inst.agents.size(); ++a)
        if (std::find(ids.begin(), ids.end(), inst.agents[a].id) == ids.end())
          task.duration[a] = std::nullopt;
      return Status::Ok();
    };
    if (t["capable"]) HRC_RETURN_IF_ERROR(restrict(t["capable"], f + ".capable"));
    if (t["subtasks"]) {  // absent: one default subtask that every timed agent can do
      const YAML::Node s = t["subtasks"];
      if (!s.IsSequence()) return c.Bad(s, f + ".subtasks", "expected a list of {name, capable}");
      for (std::size_t k = 0; k < s.size(); ++k) {
        const std::string sf = f + ".subtasks[" + std::to_string(k) + "]";
        if (!s[k].IsMap()) return c.Bad(s[k], sf, "expected {name, capable: [agent ids]}");
        for (auto it = s[k].begin(); it != s[k].end(); ++it)
          if (it->first.Scalar() != "name" && it->first.Scalar() != "capable")
            return c.Bad(it->first, sf + "." + it->first.Scalar(),
                         "unknown key (known: name, capable)");
        if (!s[k]["capable"]) return c.Bad(s[k], sf + ".capable", "missing: [agent ids]");
        HRC_RETURN_IF_ERROR(restrict(s[k]["capable"], sf + ".capable"));
      }
    }
    if (std::none_of(task.duration.begin(), task.duration.end(),
                     [](const auto& x) { return x.has_value(); }))
      return c.Bad(t, f,
                   "no capable agent (give a duration for at least one agent that its "
                   "capable/subtasks lists allow)");
    if (t["energy"] && t["posture"])
      return c.Bad(t["posture"], f + ".posture", "give energy or posture, not both");
    if (t["energy"]) {
      HRC_IF_ASSIGN(task.energy, Number(c, t["energy"], f + ".energy"));
      if (task.energy < 0) return c.Bad(t["energy"], f + ".energy", "must be >= 0");
    } else if (t["posture"]) {
      const YAML::Node p = t["posture"];
      if (!p.IsMap()) return c.Bad(p, f + ".posture", "expected a map joint: degrees");
      JointAngles angles;
      for (auto it = p.begin(); it != p.end(); ++it) {
        const std::string j = it->first.Scalar();
        if (!posture_model.rest_deg.count(j)) {
          std::string known;
          for (const auto& [name, rest] : posture_model.rest_deg)
            known += (known.empty() ? "" : ", ") + name;
          return c.Bad(it->first, f + ".posture." + j, "not a joint (known: " + known + ")");
        }
        HRC_IF_ASSIGN(angles[j], Number(c, it->second, f + ".posture." + j));
      }
      for (const auto& [name, rest] : posture_model.rest_deg)
        if (!angles.count(name)) angles[name] = rest;  // a joint left out stays at rest
      auto e = Energy(posture_model, angles);
      if (!e.ok()) return c.Bad(p, f + ".posture", e.status().message());
      task.energy = *e;
    }
    if (t["after"]) {
      const YAML::Node a = t["after"];
      if (a.IsScalar()) {
        after[i].push_back({a.Scalar(), a});
      } else if (a.IsSequence()) {
        for (std::size_t k = 0; k < a.size(); ++k) {
          std::string id;
          HRC_IF_ASSIGN(id, Text(c, a[k], f + ".after[" + std::to_string(k) + "]"));
          after[i].push_back({id, a[k]});
        }
      } else if (!a.IsNull()) {
        return c.Bad(a, f + ".after", "expected a list of task ids");
      }
    }
    inst.tasks.push_back(std::move(task));
  }
  for (std::size_t i = 0; i < inst.tasks.size(); ++i)
    for (const auto& [id, at] : after[i]) {
      const std::string f = "tasks[" + std::to_string(i) + "] (" + inst.tasks[i].id + ").after";
      auto it = index.find(id);
      if (it == index.end()) return c.Bad(at, f, "'" + id + "' is not a task id of this file");
      if (it->second == static_cast<int>(i)) return c.Bad(at, f, "a task cannot follow itself");
      inst.tasks[i].preds.push_back(it->second);
    }
  if (TopologicalOrder(inst).size() != inst.tasks.size())
    return InvalidArgument(file + ": tasks: the `after` lists form a cycle");
  HRC_RETURN_IF_ERROR(Validate(inst));
  return inst;
}

Result<Instance> LoadInstanceFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) return NotFound(path + ": cannot open the instance file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ParseInstanceText(ss.str(), path);
}

}  // namespace hrc::alloc
