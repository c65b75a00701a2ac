// plugins/allocation/cell.cc — loading the cell's agent, object and task files
// (schema: docs/allocation.md). yaml-cpp throws on malformed input; every throw is caught
// here and turned into a kInvalidArgument naming the file and field.
#include "plugins/allocation/cell.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "plugins/allocation/workload.h"

namespace hrc::alloc {

const char* AgentKindName(AgentKind k) { return k == AgentKind::kHuman ? "human" : "robot"; }

const AgentInfo* Cell::FindAgent(const std::string& id) const {
  for (const auto& a : agents)
    if (a.id == id) return &a;
  return nullptr;
}

const TaskSpec* Cell::FindTask(const std::string& id) const {
  for (const auto& t : tasks)
    if (t.id == id) return &t;
  return nullptr;
}

namespace {

// Thrown inside this file only, caught by ParseCell.
struct ParseError {
  std::string message;
};

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw ParseError{where + ": " + what};
}

YAML::Node Need(const YAML::Node& n, const char* key, const std::string& where) {
  if (!n.IsMap()) Fail(where, "expected a map");
  YAML::Node v = n[key];
  if (!v) Fail(where, std::string("missing field '") + key + "'");
  return v;
}

double Num(const YAML::Node& n, const std::string& where) {
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(where, "expected a number");
  }
}

std::string Str(const YAML::Node& n, const std::string& where) {
  if (!n.IsScalar()) Fail(where, "expected a string");
  return n.as<std::string>();
}

std::array<double, 3> Vec3(const YAML::Node& n, const std::string& where) {
  if (!n.IsSequence() || n.size() != 3) Fail(where, "expected [x, y, z]");
  return {Num(n[0], where), Num(n[1], where), Num(n[2], where)};
}

std::vector<std::string> StrList(const YAML::Node& n, const std::string& where) {
  if (!n.IsSequence()) Fail(where, "expected a list");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(Str(n[i], where));
  return out;
}

AgentInfo ParseAgent(const YAML::Node& root, const std::string& src) {
  AgentInfo a;
  a.id = Str(Need(root, "id", src), src + ": id");
  std::string kind = Str(Need(root, "kind", src), src + ": kind");
  if (kind == "human") {
    a.kind = AgentKind::kHuman;
  } else if (kind == "robot") {
    a.kind = AgentKind::kRobot;
  } else {
    Fail(src + ": kind", "expected human or robot, got '" + kind + "'");
  }
  a.base_position_mm = Vec3(Need(root, "base_position_mm", src), src + ": base_position_mm");
  a.payload_kg = Num(Need(root, "payload_kg", src), src + ": payload_kg");
  a.precision_mm = Num(Need(root, "precision_mm", src), src + ": precision_mm");
  a.reach_mm = Num(Need(root, "reach_mm", src), src + ": reach_mm");
  a.speed_mm_s = Num(Need(root, "speed_mm_s", src), src + ": speed_mm_s");
  YAML::Node fr = Need(root, "force_range_n", src);
  if (!fr.IsSequence() || fr.size() != 2) Fail(src + ": force_range_n", "expected [min, max]");
  a.force_min_n = Num(fr[0], src + ": force_range_n");
  a.force_max_n = Num(fr[1], src + ": force_range_n");
  a.gripper_types = StrList(Need(root, "gripper_types", src), src + ": gripper_types");
  a.gripping_force_n = Num(Need(root, "gripping_force_n", src), src + ": gripping_force_n");
  a.tools = StrList(Need(root, "tools", src), src + ": tools");
  return a;
}

Requirements ParseRequires(const YAML::Node& n, const std::string& where) {
  Requirements r;
  if (!n) return r;
  if (!n.IsMap()) Fail(where, "expected a map");
  for (auto it = n.begin(); it != n.end(); ++it) {
    std::string k = it->first.as<std::string>();
    std::string w = where + "." + k;
    if (k == "payload_kg")
      r.payload_kg = Num(it->second, w);
    else if (k == "precision_mm")
      r.precision_mm = Num(it->second, w);
    else if (k == "reach_mm")
      r.reach_mm = Num(it->second, w);
    else if (k == "force_n")
      r.force_n = Num(it->second, w);
    else if (k == "gripping_force_n")
      r.gripping_force_n = Num(it->second, w);
    else if (k == "gripper")
      r.gripper = Str(it->second, w);
    else if (k == "tool")
      r.tool = Str(it->second, w);
    else
      Fail(w,
           "unknown requirement (payload_kg, precision_mm, reach_mm, force_n, "
           "gripping_force_n, gripper, tool)");
  }
  return r;
}

JointAngles ParseAngles(const YAML::Node& n, const std::string& where) {
  if (!n.IsMap()) Fail(where, "expected a map of joint -> degrees");
  JointAngles a;
  for (auto it = n.begin(); it != n.end(); ++it) {
    std::string k = it->first.as<std::string>();
    a[k] = Num(it->second, where + "." + k);
  }
  return a;
}

WorkloadModel ParseWorkload(const YAML::Node& root, const std::string& src) {
  YAML::Node w = root["workload"];
  if (!w) return Calibrate(DefaultCalibration());
  WorkloadCalibration cal;
  cal.energy_at_edges = Num(Need(w, "energy_at_edges", src), src + ": workload.energy_at_edges");
  YAML::Node joints = Need(w, "joints", src + ": workload");
  if (!joints.IsMap() || joints.size() == 0) Fail(src + ": workload.joints", "expected a map");
  for (auto it = joints.begin(); it != joints.end(); ++it) {
    std::string j = it->first.as<std::string>();
    std::string where = src + ": workload.joints." + j;
    cal.rest_deg[j] = Num(Need(it->second, "rest_deg", where), where + ".rest_deg");
    cal.edge_deg[j] = Num(Need(it->second, "edge_deg", where), where + ".edge_deg");
    if (cal.rest_deg[j] == cal.edge_deg[j]) Fail(where, "edge_deg must differ from rest_deg");
  }
  return Calibrate(cal);
}

std::optional<double> OptDuration(const YAML::Node& n, const std::string& where) {
  if (!n || n.IsNull()) return std::nullopt;
  double d = Num(n, where);
  if (!(d > 0) || d > 1e7) Fail(where, "expected a positive duration in seconds or null");
  return d;
}

void CheckAcyclic(const std::vector<TaskSpec>& tasks, const std::string& src) {
  std::map<std::string, int> idx;
  for (std::size_t i = 0; i < tasks.size(); ++i) idx[tasks[i].id] = static_cast<int>(i);
  std::vector<int> mark(tasks.size(), 0);
  std::function<void(int)> visit = [&](int i) {
    if (mark[i] == 2) return;
    if (mark[i] == 1) Fail(src, "precedence cycle through " + tasks[i].id);
    mark[i] = 1;
    for (const auto& p : tasks[i].after) visit(idx.at(p));
    mark[i] = 2;
  };
  for (std::size_t i = 0; i < tasks.size(); ++i) visit(static_cast<int>(i));
}

Cell ParseAll(const std::string& cell_name, const std::vector<std::string>& agent_yaml,
              const std::string& objects_yaml, const std::string& tasks_yaml) {
  Cell cell;
  cell.name = cell_name;
  cell.workload = Calibrate(DefaultCalibration());
  for (std::size_t i = 0; i < agent_yaml.size(); ++i) {
    std::string src = "agent file " + std::to_string(i);
    YAML::Node root = YAML::Load(agent_yaml[i]);
    AgentInfo a = ParseAgent(root, src);
    if (cell.FindAgent(a.id)) Fail(src, "duplicate agent id '" + a.id + "'");
    if (a.kind == AgentKind::kHuman) cell.workload = ParseWorkload(root, src + " (" + a.id + ")");
    cell.agents.push_back(std::move(a));
  }
  {
    const std::string src = "objects file";
    YAML::Node root = YAML::Load(objects_yaml);
    YAML::Node objs = Need(root, "objects", src);
    if (!objs.IsSequence()) Fail(src + ": objects", "expected a list");
    for (std::size_t i = 0; i < objs.size(); ++i) {
      std::string w = src + ": objects[" + std::to_string(i) + "]";
      ObjectInfo o;
      o.id = Str(Need(objs[i], "id", w), w + ".id");
      o.weight_kg = Num(Need(objs[i], "weight_kg", w), w + ".weight_kg");
      o.position_mm = Vec3(Need(objs[i], "position_mm", w), w + ".position_mm");
      o.dimension_mm = Vec3(Need(objs[i], "dimension_mm", w), w + ".dimension_mm");
      o.grasp_types = StrList(Need(objs[i], "grasp_types", w), w + ".grasp_types");
      o.grasping_status = static_cast<int>(Num(Need(objs[i], "grasping_status", w), w));
      if (cell.objects.count(o.id)) Fail(w, "duplicate object id '" + o.id + "'");
      cell.objects[o.id] = o;
    }
    YAML::Node locs = root["locations"];
    if (locs) {
      if (!locs.IsSequence()) Fail(src + ": locations", "expected a list");
      for (std::size_t i = 0; i < locs.size(); ++i) {
        std::string w = src + ": locations[" + std::to_string(i) + "]";
        Location l;
        l.id = Str(Need(locs[i], "id", w), w + ".id");
        l.position_mm = Vec3(Need(locs[i], "position_mm", w), w + ".position_mm");
        cell.locations[l.id] = l;
      }
    }
  }
  const std::string src = "tasks file";
  YAML::Node root = YAML::Load(tasks_yaml);
  int version = static_cast<int>(Num(Need(root, "version", src), src + ": version"));
  if (version != 1) Fail(src + ": version", "expected 1, got " + std::to_string(version));
  std::map<std::string, JointAngles> profiles;
  if (YAML::Node p = root["ergonomic_profiles"]) {
    if (!p.IsMap()) Fail(src + ": ergonomic_profiles", "expected a map");
    for (auto it = p.begin(); it != p.end(); ++it) {
      std::string k = it->first.as<std::string>();
      profiles[k] = ParseAngles(it->second, src + ": ergonomic_profiles." + k);
    }
  }
  YAML::Node tasks = Need(root, "tasks", src);
  if (!tasks.IsSequence()) Fail(src + ": tasks", "expected a list");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const YAML::Node& t = tasks[i];
    std::string w = src + ": tasks[" + std::to_string(i) + "]";
    TaskSpec s;
    s.id = Str(Need(t, "id", w), w + ".id");
    w += " (" + s.id + ")";
    if (!ids.insert(s.id).second) Fail(w, "duplicate task id");
    s.name = Str(Need(t, "name", w), w + ".name");
    s.branch = Str(Need(t, "branch", w), w + ".branch");
    s.after = StrList(Need(t, "after", w), w + ".after");
    s.human_only = Need(t, "human_only", w).as<bool>();
    if (YAML::Node r = t["human_only_reason"]) s.human_only_reason = Str(r, w);
    YAML::Node subs = Need(t, "subtasks", w);
    if (!subs.IsSequence() || subs.size() == 0) Fail(w + ".subtasks", "expected a non-empty list");
    for (std::size_t j = 0; j < subs.size(); ++j) {
      std::string ws = w + ".subtasks[" + std::to_string(j) + "]";
      Subtask st;
      st.name = Str(Need(subs[j], "name", ws), ws + ".name");
      YAML::Node el = Need(subs[j], "elementary", ws);
      if (!el.IsSequence() || el.size() == 0) Fail(ws + ".elementary", "expected a non-empty list");
      for (std::size_t k = 0; k < el.size(); ++k) {
        std::string we = ws + ".elementary[" + std::to_string(k) + "]";
        Elementary e;
        e.kind = Str(Need(el[k], "kind", we), we + ".kind");
        static const std::set<std::string> kKinds = {"move_to_object", "grasp", "move_to_target",
                                                     "release",        "screw", "connect"};
        if (!kKinds.count(e.kind)) Fail(we + ".kind", "unknown kind '" + e.kind + "'");
        e.object = Str(Need(el[k], "object", we), we + ".object");
        if (!cell.objects.count(e.object))
          Fail(we + ".object", "unknown object '" + e.object + "'");
        if (YAML::Node tg = el[k]["target"]) {
          e.target = Str(tg, we + ".target");
          if (!cell.locations.count(e.target))
            Fail(we + ".target", "unknown location '" + e.target + "'");
        }
        e.requires_ = ParseRequires(el[k]["requires"], we + ".requires");
        st.elementary.push_back(std::move(e));
      }
      s.subtasks.push_back(std::move(st));
    }
    s.instruction = Str(Need(t, "instruction", w), w + ".instruction");
    YAML::Node d = Need(t, "duration_s", w);
    s.duration_human_s = OptDuration(d["human"], w + ".duration_s.human");
    s.duration_robot_s = OptDuration(d["robot"], w + ".duration_s.robot");
    if (!s.duration_human_s && !s.duration_robot_s) Fail(w + ".duration_s", "no agent can do it");
    YAML::Node erg = Need(t, "ergonomics", w);
    if (erg.IsScalar()) {
      s.ergonomics_profile = erg.as<std::string>();
      auto it = profiles.find(s.ergonomics_profile);
      if (it == profiles.end())
        Fail(w + ".ergonomics", "unknown profile '" + s.ergonomics_profile + "'");
      s.posture = it->second;
    } else {
      s.posture = ParseAngles(erg, w + ".ergonomics");
    }
    cell.tasks.push_back(std::move(s));
  }
  for (const auto& t : cell.tasks)
    for (const auto& p : t.after)
      if (!ids.count(p)) Fail(src + ": " + t.id + ".after", "unknown task '" + p + "'");
  CheckAcyclic(cell.tasks, src);
  return cell;
}

Result<std::string> ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return NotFound(path + ": cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

Result<Cell> ParseCell(const std::string& cell, const std::vector<std::string>& agent_yaml,
                       const std::string& objects_yaml, const std::string& tasks_yaml) {
  try {
    return ParseAll(cell, agent_yaml, objects_yaml, tasks_yaml);
  } catch (const ParseError& e) {
    return InvalidArgument(e.message);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(std::string("YAML: ") + e.what());
  }
}

Result<Cell> LoadCell(const std::string& config_dir, const std::string& cell,
                      const std::vector<std::string>& agent_ids) {
  std::vector<std::string> agents;
  for (const auto& id : agent_ids) {
    auto t = ReadFile(config_dir + "/agents/" + id + ".yaml");
    if (!t.ok()) return t.status();
    agents.push_back(*t);
  }
  auto objs = ReadFile(config_dir + "/objects/" + cell + ".yaml");
  if (!objs.ok()) return objs.status();
  std::string tasks_path = config_dir + "/cells/" + cell + "/tasks.yaml";
  auto tasks = ReadFile(tasks_path);
  if (!tasks.ok()) return tasks.status();
  auto r = ParseCell(cell, agents, *objs, *tasks);
  if (!r.ok()) return r.status().Prefixed(config_dir + " (" + cell + ")");
  return r;
}

}  // namespace hrc::alloc
