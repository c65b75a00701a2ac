// cell/cell.cc — the cell description's YAML loaders (docs/cell.md). yaml-cpp throws on
// malformed input; every throw is caught at the public functions and turned into a
// kInvalidArgument naming file:line: field (line from yaml-cpp's mark, 1-based).
#include "cell/cell.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

namespace hrc::cell {
namespace fs = std::filesystem;

const char* AgentKindName(AgentKind k) { return k == AgentKind::kHuman ? "human" : "robot"; }

const char* ShapeName(Shape s) {
  switch (s) {
    case Shape::kBox:
      return "box";
    case Shape::kCylinder:
      return "cylinder";
    case Shape::kCapsule:
      return "capsule";
    case Shape::kPlane:
      return "plane";
    case Shape::kSphere:
      return "sphere";
  }
  return "box";
}

namespace {
template <typename T>
const T* FindById(const std::vector<T>& v, std::string_view id) {
  for (const auto& x : v)
    if (x.id == id) return &x;
  return nullptr;
}
}  // namespace

const AgentInfo* Description::FindAgent(std::string_view id) const { return FindById(agents, id); }
const TaskSpec* Description::FindTask(std::string_view id) const { return FindById(tasks, id); }
const Robot* Description::FindRobot(std::string_view id) const { return FindById(robots, id); }
const Primitive* Description::FindPrimitive(std::string_view id) const {
  return FindById(scene, id);
}
const Camera* Description::FindCamera(std::string_view id) const { return FindById(cameras, id); }

const WorkloadCalibration* Description::HumanWorkload() const {
  for (const auto& a : agents)
    if (a.kind == AgentKind::kHuman && a.workload) return &*a.workload;
  return nullptr;
}

bool Description::empty() const {
  return agents.empty() && objects.empty() && locations.empty() && tasks.empty() &&
         robots.empty() && scene.empty() && cameras.empty();
}

namespace {

// Thrown inside this file only, caught by the public functions.
struct ParseError {
  std::string message;
};

// One YAML text being read: its name for messages.
struct Src {
  std::string file;
  std::string dir;  // the directory paths inside it are relative to

  std::string At(const YAML::Node& n, const std::string& field) const {
    int line = 0;
    if (n.IsDefined()) line = n.Mark().line + 1;
    return file + ":" + std::to_string(line < 0 ? 0 : line) + ": " +
           (field.empty() ? std::string("(root)") : field);
  }
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& field,
                         const std::string& what) const {
    throw ParseError{At(n, field) + ": " + what};
  }

  void Keys(const YAML::Node& map, const std::string& field,
            const std::set<std::string>& allowed) const {
    if (!map.IsMap()) Fail(map, field, "expected a map");
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (allowed.count(k)) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(kv.first, Join(field, k), "unknown field (known: " + list + ")");
    }
  }
  static std::string Join(const std::string& field, const std::string& k) {
    return field.empty() ? k : field + "." + k;
  }

  YAML::Node Need(const YAML::Node& map, const char* key, const std::string& field) const {
    if (!map.IsMap()) Fail(map, field, "expected a map");
    YAML::Node v = map[key];
    if (!v) Fail(map, Join(field, key), "missing");
    return v;
  }

  double Num(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(n, field, "expected a number");
    try {
      double d = n.as<double>();
      if (!std::isfinite(d)) Fail(n, field, "expected a finite number");
      return d;
    } catch (const YAML::Exception&) {
      Fail(n, field, "expected a number, got '" + n.as<std::string>() + "'");
    }
  }
  double NonNeg(const YAML::Node& n, const std::string& field) const {
    double d = Num(n, field);
    if (d < 0) Fail(n, field, "must not be negative");
    return d;
  }
  double Positive(const YAML::Node& n, const std::string& field) const {
    double d = Num(n, field);
    if (!(d > 0)) Fail(n, field, "must be positive");
    return d;
  }
  std::string Str(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(n, field, "expected a string");
    return n.as<std::string>();
  }
  std::string Id(const YAML::Node& n, const std::string& field) const {
    std::string s = Str(n, field);
    if (s.empty()) Fail(n, field, "must not be empty");
    return s;
  }
  bool Bool(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(n, field, "expected true or false");
    const std::string s = n.as<std::string>();
    if (s == "true") return true;
    if (s == "false") return false;
    Fail(n, field, "expected true or false, got '" + s + "'");
  }
  template <size_t N>
  std::array<double, N> Vec(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != N) {
      Fail(n, field, N == 3 ? "expected [x, y, z]" : "expected a list of " + std::to_string(N));
    }
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = Num(n[i], field + "[" + std::to_string(i) + "]");
    return out;
  }
  std::vector<std::string> StrList(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) Fail(n, field, "expected a list");
    std::vector<std::string> out;
    for (size_t i = 0; i < n.size(); ++i)
      out.push_back(Str(n[i], field + "[" + std::to_string(i) + "]"));
    return out;
  }
  std::string Path(const std::string& p) const {
    fs::path path(p);
    if (path.is_absolute() || dir.empty()) return path.lexically_normal().string();
    return (fs::path(dir) / path).lexically_normal().string();
  }
};

YAML::Node LoadYaml(const std::string& text, const std::string& file) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError{file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg +
                     " (fix the YAML syntax)"};
  }
}

Result<std::string> ReadText(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return NotFound(path + ": no such file");
  if (fs::is_directory(path, ec)) return InvalidArgument(path + ": is a directory, not a file");
  std::ifstream f(path, std::ios::binary);
  if (!f) return InvalidArgument(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Reads a file a section names; a failure is reported at the naming node.
std::string ReadAt(const Src& s, const YAML::Node& at, const std::string& field,
                   const std::string& path) {
  auto t = ReadText(path);
  if (!t.ok()) s.Fail(at, field, t.status().message());
  return *t;
}

AgentInfo AgentFrom(const Src& s, const YAML::Node& root, const std::string& f) {
  s.Keys(root, f,
         {"version", "id", "kind", "base_position_mm", "payload_kg", "precision_mm", "reach_mm",
          "speed_mm_s", "force_range_n", "gripper_types", "gripping_force_n", "tools", "workload"});
  auto J = [&](const char* k) { return Src::Join(f, k); };
  if (YAML::Node v = root["version"]; v && s.Num(v, J("version")) != 1) {
    s.Fail(v, J("version"), "expected 1");
  }
  AgentInfo a;
  a.id = s.Id(s.Need(root, "id", f), J("id"));
  YAML::Node kn = s.Need(root, "kind", f);
  std::string kind = s.Str(kn, J("kind"));
  if (kind == "human") {
    a.kind = AgentKind::kHuman;
  } else if (kind == "robot") {
    a.kind = AgentKind::kRobot;
  } else {
    s.Fail(kn, J("kind"), "expected human or robot, got '" + kind + "'");
  }
  a.base_position_mm = s.Vec<3>(s.Need(root, "base_position_mm", f), J("base_position_mm"));
  a.payload_kg = s.NonNeg(s.Need(root, "payload_kg", f), J("payload_kg"));
  a.precision_mm = s.NonNeg(s.Need(root, "precision_mm", f), J("precision_mm"));
  a.reach_mm = s.NonNeg(s.Need(root, "reach_mm", f), J("reach_mm"));
  a.speed_mm_s = s.NonNeg(s.Need(root, "speed_mm_s", f), J("speed_mm_s"));
  YAML::Node fr = s.Need(root, "force_range_n", f);
  auto range = s.Vec<2>(fr, J("force_range_n"));
  if (range[0] > range[1]) s.Fail(fr, J("force_range_n"), "expected [min, max] with min <= max");
  a.force_min_n = range[0];
  a.force_max_n = range[1];
  a.gripper_types = s.StrList(s.Need(root, "gripper_types", f), J("gripper_types"));
  a.gripping_force_n = s.NonNeg(s.Need(root, "gripping_force_n", f), J("gripping_force_n"));
  a.tools = s.StrList(s.Need(root, "tools", f), J("tools"));
  if (YAML::Node w = root["workload"]) {
    if (a.kind != AgentKind::kHuman) s.Fail(w, J("workload"), "only a human agent has one");
    const std::string fw = J("workload");
    s.Keys(w, fw, {"energy_at_edges", "joints"});
    WorkloadCalibration cal;
    cal.energy_at_edges = s.Positive(s.Need(w, "energy_at_edges", fw), fw + ".energy_at_edges");
    YAML::Node joints = s.Need(w, "joints", fw);
    if (!joints.IsMap() || joints.size() == 0) s.Fail(joints, fw + ".joints", "expected a map");
    for (const auto& kv : joints) {
      const std::string j = kv.first.as<std::string>();
      const std::string fj = fw + ".joints." + j;
      s.Keys(kv.second, fj, {"rest_deg", "edge_deg"});
      cal.rest_deg[j] = s.Num(s.Need(kv.second, "rest_deg", fj), fj + ".rest_deg");
      YAML::Node e = s.Need(kv.second, "edge_deg", fj);
      cal.edge_deg[j] = s.Num(e, fj + ".edge_deg");
      if (cal.rest_deg[j] == cal.edge_deg[j])
        s.Fail(e, fj + ".edge_deg", "must differ from rest_deg");
    }
    a.workload = std::move(cal);
  }
  return a;
}

void ObjectsFrom(const Src& s, const YAML::Node& root, const std::string& f,
                 std::map<std::string, ObjectInfo>* objects,
                 std::map<std::string, Location>* locations) {
  s.Keys(root, f, {"version", "objects", "locations"});
  auto J = [&](const char* k) { return Src::Join(f, k); };
  if (YAML::Node v = root["version"]; v && s.Num(v, J("version")) != 1) {
    s.Fail(v, J("version"), "expected 1");
  }
  YAML::Node objs = s.Need(root, "objects", f);
  if (!objs.IsSequence()) s.Fail(objs, J("objects"), "expected a list");
  for (size_t i = 0; i < objs.size(); ++i) {
    const YAML::Node& n = objs[i];
    const std::string w = J("objects") + "[" + std::to_string(i) + "]";
    s.Keys(n, w,
           {"id", "weight_kg", "position_mm", "dimension_mm", "grasp_types", "grasping_status"});
    ObjectInfo o;
    YAML::Node idn = s.Need(n, "id", w);
    o.id = s.Id(idn, w + ".id");
    o.weight_kg = s.NonNeg(s.Need(n, "weight_kg", w), w + ".weight_kg");
    o.position_mm = s.Vec<3>(s.Need(n, "position_mm", w), w + ".position_mm");
    o.dimension_mm = s.Vec<3>(s.Need(n, "dimension_mm", w), w + ".dimension_mm");
    o.grasp_types = s.StrList(s.Need(n, "grasp_types", w), w + ".grasp_types");
    YAML::Node gs = s.Need(n, "grasping_status", w);
    double g = s.Num(gs, w + ".grasping_status");
    if (g != 0 && g != 1) s.Fail(gs, w + ".grasping_status", "expected 0 (free) or 1 (grasped)");
    o.grasping_status = static_cast<int>(g);
    if (objects->count(o.id)) s.Fail(idn, w + ".id", "duplicate object id '" + o.id + "'");
    (*objects)[o.id] = std::move(o);
  }
  if (YAML::Node locs = root["locations"]) {
    if (!locs.IsSequence()) s.Fail(locs, J("locations"), "expected a list");
    for (size_t i = 0; i < locs.size(); ++i) {
      const std::string w = J("locations") + "[" + std::to_string(i) + "]";
      s.Keys(locs[i], w, {"id", "position_mm"});
      Location l;
      YAML::Node idn = s.Need(locs[i], "id", w);
      l.id = s.Id(idn, w + ".id");
      l.position_mm = s.Vec<3>(s.Need(locs[i], "position_mm", w), w + ".position_mm");
      if (locations->count(l.id)) s.Fail(idn, w + ".id", "duplicate location id '" + l.id + "'");
      (*locations)[l.id] = std::move(l);
    }
  }
}

Requirements RequiresFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  Requirements r;
  if (!n) return r;
  if (!n.IsMap()) s.Fail(n, w, "expected a map");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    const std::string f = w + "." + k;
    if (k == "payload_kg")
      r.payload_kg = s.NonNeg(kv.second, f);
    else if (k == "precision_mm")
      r.precision_mm = s.NonNeg(kv.second, f);
    else if (k == "reach_mm")
      r.reach_mm = s.NonNeg(kv.second, f);
    else if (k == "force_n")
      r.force_n = s.NonNeg(kv.second, f);
    else if (k == "gripping_force_n")
      r.gripping_force_n = s.NonNeg(kv.second, f);
    else if (k == "gripper")
      r.gripper = s.Str(kv.second, f);
    else if (k == "tool")
      r.tool = s.Str(kv.second, f);
    else
      s.Fail(kv.first, f,
             "unknown requirement (payload_kg, precision_mm, reach_mm, force_n, "
             "gripping_force_n, gripper, tool)");
  }
  return r;
}

JointAngles AnglesFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  if (!n.IsMap()) s.Fail(n, w, "expected a map of joint -> degrees");
  JointAngles a;
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    a[k] = s.Num(kv.second, w + "." + k);
  }
  return a;
}

std::optional<double> OptDuration(const Src& s, const YAML::Node& n, const std::string& w) {
  if (!n || n.IsNull()) return std::nullopt;
  double d = s.Num(n, w);
  if (!(d > 0) || d > 1e7)
    s.Fail(n, w, "expected a positive duration in seconds (or null: incapable)");
  return d;
}

TaskFile TasksFrom(const Src& s, const YAML::Node& root, const std::string& f) {
  s.Keys(root, f, {"version", "cell", "ergonomic_profiles", "tasks"});
  auto J = [&](const char* k) { return Src::Join(f, k); };
  TaskFile out;
  YAML::Node vn = s.Need(root, "version", f);
  if (s.Num(vn, J("version")) != 1) s.Fail(vn, J("version"), "expected 1");
  if (YAML::Node c = root["cell"]) out.cell = s.Str(c, J("cell"));
  std::map<std::string, JointAngles> profiles;
  if (YAML::Node p = root["ergonomic_profiles"]) {
    if (!p.IsMap()) s.Fail(p, J("ergonomic_profiles"), "expected a map");
    for (const auto& kv : p) {
      const std::string k = kv.first.as<std::string>();
      profiles[k] = AnglesFrom(s, kv.second, J("ergonomic_profiles") + "." + k);
    }
  }
  YAML::Node tasks = s.Need(root, "tasks", f);
  if (!tasks.IsSequence()) s.Fail(tasks, J("tasks"), "expected a list");
  std::map<std::string, size_t> index;
  std::vector<YAML::Node> after_nodes;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const YAML::Node& t = tasks[i];
    std::string w = J("tasks") + "[" + std::to_string(i) + "]";
    s.Keys(t, w,
           {"id", "name", "branch", "after", "human_only", "human_only_reason", "subtasks",
            "instruction", "duration_s", "ergonomics"});
    TaskSpec ts;
    ts.line = t.Mark().line + 1;
    YAML::Node idn = s.Need(t, "id", w);
    ts.id = s.Id(idn, w + ".id");
    if (index.count(ts.id)) s.Fail(idn, w + ".id", "duplicate task id '" + ts.id + "'");
    w += " (" + ts.id + ")";
    ts.name = s.Str(s.Need(t, "name", w), w + ".name");
    ts.branch = s.Str(s.Need(t, "branch", w), w + ".branch");
    YAML::Node an = s.Need(t, "after", w);
    ts.after = s.StrList(an, w + ".after");
    after_nodes.push_back(an);
    ts.human_only = s.Bool(s.Need(t, "human_only", w), w + ".human_only");
    if (YAML::Node r = t["human_only_reason"])
      ts.human_only_reason = s.Str(r, w + ".human_only_reason");
    YAML::Node subs = s.Need(t, "subtasks", w);
    if (!subs.IsSequence() || subs.size() == 0)
      s.Fail(subs, w + ".subtasks", "expected a non-empty list");
    for (size_t j = 0; j < subs.size(); ++j) {
      const std::string ws = w + ".subtasks[" + std::to_string(j) + "]";
      s.Keys(subs[j], ws, {"name", "elementary"});
      Subtask st;
      st.name = s.Str(s.Need(subs[j], "name", ws), ws + ".name");
      YAML::Node el = s.Need(subs[j], "elementary", ws);
      if (!el.IsSequence() || el.size() == 0)
        s.Fail(el, ws + ".elementary", "expected a non-empty list");
      for (size_t k = 0; k < el.size(); ++k) {
        const std::string we = ws + ".elementary[" + std::to_string(k) + "]";
        s.Keys(el[k], we, {"kind", "object", "target", "requires"});
        Elementary e;
        YAML::Node kn = s.Need(el[k], "kind", we);
        e.kind = s.Str(kn, we + ".kind");
        static const std::set<std::string> kKinds = {"move_to_object", "grasp", "move_to_target",
                                                     "release",        "screw", "connect"};
        if (!kKinds.count(e.kind)) {
          s.Fail(kn, we + ".kind",
                 "unknown kind '" + e.kind +
                     "' (move_to_object, grasp, move_to_target, release, screw, connect)");
        }
        e.object = s.Id(s.Need(el[k], "object", we), we + ".object");
        if (YAML::Node tg = el[k]["target"]) e.target = s.Str(tg, we + ".target");
        e.requires_ = RequiresFrom(s, el[k]["requires"], we + ".requires");
        st.elementary.push_back(std::move(e));
      }
      ts.subtasks.push_back(std::move(st));
    }
    ts.instruction = s.Str(s.Need(t, "instruction", w), w + ".instruction");
    YAML::Node d = s.Need(t, "duration_s", w);
    s.Keys(d, w + ".duration_s", {"human", "robot"});
    ts.duration_human_s = OptDuration(s, d["human"], w + ".duration_s.human");
    ts.duration_robot_s = OptDuration(s, d["robot"], w + ".duration_s.robot");
    if (!ts.duration_human_s && !ts.duration_robot_s) {
      s.Fail(d, w + ".duration_s", "no agent can do it: give human or robot a duration");
    }
    YAML::Node erg = s.Need(t, "ergonomics", w);
    if (erg.IsScalar()) {
      ts.ergonomics_profile = erg.as<std::string>();
      auto it = profiles.find(ts.ergonomics_profile);
      if (it == profiles.end()) {
        s.Fail(erg, w + ".ergonomics",
               "unknown profile '" + ts.ergonomics_profile + "' (define it in ergonomic_profiles)");
      }
      ts.posture = it->second;
    } else {
      ts.posture = AnglesFrom(s, erg, w + ".ergonomics");
    }
    index[ts.id] = out.tasks.size();
    out.tasks.push_back(std::move(ts));
  }
  for (size_t i = 0; i < out.tasks.size(); ++i) {
    for (size_t k = 0; k < out.tasks[i].after.size(); ++k) {
      const std::string& p = out.tasks[i].after[k];
      if (!index.count(p)) {
        s.Fail(after_nodes[i][k],
               J("tasks") + "[" + std::to_string(i) + "] (" + out.tasks[i].id + ").after",
               "unknown task '" + p + "'");
      }
    }
  }
  // Precedence must be a DAG.
  std::vector<int> mark(out.tasks.size(), 0);
  std::function<void(size_t)> visit = [&](size_t i) {
    if (mark[i] == 2) return;
    if (mark[i] == 1) {
      s.Fail(tasks[i], J("tasks") + "[" + std::to_string(i) + "] (" + out.tasks[i].id + ").after",
             "precedence cycle through " + out.tasks[i].id);
    }
    mark[i] = 1;
    for (const auto& p : out.tasks[i].after) visit(index.at(p));
    mark[i] = 2;
  };
  for (size_t i = 0; i < out.tasks.size(); ++i) visit(i);
  return out;
}

Pose PoseFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  Pose p;
  if (!n) return p;
  s.Keys(n, w, {"xyz", "rpy"});
  if (YAML::Node x = n["xyz"]) p.xyz = s.Vec<3>(x, w + ".xyz");
  if (YAML::Node r = n["rpy"]) p.rpy = s.Vec<3>(r, w + ".rpy");
  return p;
}

// `frame: cell` (or absent), or `frame: {robot: R, link: L}`.
FrameRef FrameFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  FrameRef f;
  if (!n) return f;
  if (n.IsScalar()) {
    if (n.as<std::string>() != "cell") s.Fail(n, w, "expected cell or {robot, link}");
    return f;
  }
  s.Keys(n, w, {"robot", "link"});
  f.robot = s.Id(s.Need(n, "robot", w), w + ".robot");
  f.link = s.Id(s.Need(n, "link", w), w + ".link");
  return f;
}

// A list section given inline or as a path to a YAML file with the list at its root or
// under `key`. Calls `each(src, node, field)` for every item.
void ListSection(
    const Src& s, const YAML::Node& n, const std::string& field, const char* key,
    const std::function<void(const Src&, const YAML::Node&, const std::string&)>& each) {
  if (n.IsScalar()) {
    const std::string path = s.Path(n.as<std::string>());
    Src sub{path, fs::path(path).parent_path().string()};
    YAML::Node root = LoadYaml(ReadAt(s, n, field, path), path);
    if (root.IsMap()) {
      sub.Keys(root, "", {"version", key});
      root = sub.Need(root, key, "");
      ListSection(sub, root, key, key, each);
      return;
    }
    ListSection(sub, root, key, key, each);
    return;
  }
  if (!n.IsSequence()) s.Fail(n, field, "expected a list, or the path of a YAML file holding it");
  for (size_t i = 0; i < n.size(); ++i) each(s, n[i], field + "[" + std::to_string(i) + "]");
}

Robot RobotFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  s.Keys(n, w, {"id", "agent", "urdf", "base"});
  Robot r;
  r.id = s.Id(s.Need(n, "id", w), w + ".id");
  if (YAML::Node a = n["agent"]) r.agent = s.Id(a, w + ".agent");
  YAML::Node u = s.Need(n, "urdf", w);
  r.urdf = s.Id(u, w + ".urdf");
  r.urdf_text = ReadAt(s, u, w + ".urdf", s.Path(r.urdf));
  if (r.urdf_text.find("<robot") == std::string::npos) {
    s.Fail(u, w + ".urdf", s.Path(r.urdf) + " has no <robot> element: not a URDF file");
  }
  r.urdf_sha256 = Sha256Hex(r.urdf_text);
  r.base = PoseFrom(s, n["base"], w + ".base");
  return r;
}

Primitive PrimitiveFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  s.Keys(n, w,
         {"id", "shape", "frame", "pose", "size_m", "radius_m", "length_m", "mass_kg", "rgba",
          "object"});
  Primitive p;
  p.id = s.Id(s.Need(n, "id", w), w + ".id");
  YAML::Node sh = s.Need(n, "shape", w);
  const std::string shape = s.Str(sh, w + ".shape");
  if (shape == "box")
    p.shape = Shape::kBox;
  else if (shape == "cylinder")
    p.shape = Shape::kCylinder;
  else if (shape == "capsule")
    p.shape = Shape::kCapsule;
  else if (shape == "plane")
    p.shape = Shape::kPlane;
  else if (shape == "sphere")
    p.shape = Shape::kSphere;
  else
    s.Fail(sh, w + ".shape",
           "unknown shape '" + shape + "' (box, cylinder, capsule, sphere, plane)");
  p.frame = FrameFrom(s, n["frame"], w + ".frame");
  p.pose = PoseFrom(s, n["pose"], w + ".pose");
  switch (p.shape) {
    case Shape::kBox: {
      YAML::Node z = s.Need(n, "size_m", w);
      p.size_m = s.Vec<3>(z, w + ".size_m");
      for (double v : p.size_m)
        if (!(v > 0)) s.Fail(z, w + ".size_m", "every extent of a box must be positive");
      break;
    }
    case Shape::kCylinder:
    case Shape::kCapsule:
      p.radius_m = s.Positive(s.Need(n, "radius_m", w), w + ".radius_m");
      p.length_m = s.Positive(s.Need(n, "length_m", w), w + ".length_m");
      break;
    case Shape::kSphere:
      p.radius_m = s.Positive(s.Need(n, "radius_m", w), w + ".radius_m");
      break;
    case Shape::kPlane:
      if (YAML::Node z = n["size_m"]) {
        auto e = s.Vec<2>(z, w + ".size_m");
        if (e[0] < 0 || e[1] < 0)
          s.Fail(z, w + ".size_m", "extents must not be negative (0 = unbounded)");
        p.size_m = {e[0], e[1], 0};
      }
      break;
  }
  const char* unused[] = {
      p.shape == Shape::kBox || p.shape == Shape::kPlane ? "radius_m" : "size_m",
      p.shape == Shape::kBox || p.shape == Shape::kPlane || p.shape == Shape::kSphere ? "length_m"
                                                                                      : nullptr};
  for (const char* k : unused) {
    if (k != nullptr && n[k]) s.Fail(n[k], w + "." + k, "not a field of a " + shape);
  }
  if (YAML::Node m = n["mass_kg"]) {
    p.mass_kg = s.NonNeg(m, w + ".mass_kg");
    if (p.shape == Shape::kPlane && p.mass_kg > 0)
      s.Fail(m, w + ".mass_kg", "a plane is static (0)");
  }
  if (YAML::Node c = n["rgba"]) {
    p.rgba = s.Vec<4>(c, w + ".rgba");
    for (double v : p.rgba)
      if (v < 0 || v > 1) s.Fail(c, w + ".rgba", "each of r, g, b, a must be in [0, 1]");
  }
  if (YAML::Node o = n["object"]) p.object = s.Id(o, w + ".object");
  return p;
}

Camera CameraFrom(const Src& s, const YAML::Node& n, const std::string& w) {
  s.Keys(n, w,
         {"id", "mount", "pose", "width", "height", "fx", "fy", "cx", "cy", "distortion", "rate_hz",
          "encodings", "depth_range_m"});
  Camera c;
  c.id = s.Id(s.Need(n, "id", w), w + ".id");
  c.mount = FrameFrom(s, n["mount"], w + ".mount");
  c.pose = PoseFrom(s, n["pose"], w + ".pose");
  auto Dim = [&](const char* k) {
    YAML::Node v = s.Need(n, k, w);
    double d = s.Num(v, w + "." + k);
    if (d < 1 || d > 65535 || d != std::floor(d))
      s.Fail(v, w + "." + k, "expected a whole number of pixels in 1..65535");
    return static_cast<uint32_t>(d);
  };
  c.width = Dim("width");
  c.height = Dim("height");
  c.fx = s.Positive(s.Need(n, "fx", w), w + ".fx");
  c.fy = s.Positive(s.Need(n, "fy", w), w + ".fy");
  c.cx = s.Num(s.Need(n, "cx", w), w + ".cx");
  c.cy = s.Num(s.Need(n, "cy", w), w + ".cy");
  if (YAML::Node d = n["distortion"]) {
    if (!d.IsSequence() || (d.size() != 4 && d.size() != 5)) {
      s.Fail(d, w + ".distortion", "expected [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]");
    }
    for (size_t i = 0; i < d.size(); ++i)
      c.distortion.push_back(s.Num(d[i], w + ".distortion[" + std::to_string(i) + "]"));
  }
  c.rate_hz = s.Positive(s.Need(n, "rate_hz", w), w + ".rate_hz");
  YAML::Node en = s.Need(n, "encodings", w);
  c.encodings = s.StrList(en, w + ".encodings");
  if (c.encodings.empty()) s.Fail(en, w + ".encodings", "expected at least one of rgb8, depth16");
  for (size_t i = 0; i < c.encodings.size(); ++i) {
    if (c.encodings[i] != "rgb8" && c.encodings[i] != "depth16") {
      s.Fail(en[i], w + ".encodings[" + std::to_string(i) + "]",
             "unknown encoding '" + c.encodings[i] + "' (rgb8, depth16)");
    }
  }
  if (YAML::Node r = n["depth_range_m"]) {
    auto v = s.Vec<2>(r, w + ".depth_range_m");
    if (!(v[0] >= 0 && v[1] > v[0]))
      s.Fail(r, w + ".depth_range_m", "expected [min, max] with 0 <= min < max");
    c.depth_min_m = v[0];
    c.depth_max_m = v[1];
  }
  return c;
}

// A map section given inline or as a path: calls `parse(src, root, field)` on the map.
void MapSection(
    const Src& s, const YAML::Node& n, const std::string& field,
    const std::function<void(const Src&, const YAML::Node&, const std::string&)>& parse) {
  if (n.IsScalar()) {
    const std::string path = s.Path(n.as<std::string>());
    Src sub{path, fs::path(path).parent_path().string()};
    parse(sub, LoadYaml(ReadAt(s, n, field, path), path), "");
    return;
  }
  parse(s, n, field);
}

Description DescriptionFrom(const Src& s, const YAML::Node& d, const std::string& name) {
  Description out;
  out.name = name;
  const std::string f = "description";
  s.Keys(d, f, {"agents", "objects", "tasks", "robots", "scene", "cameras"});
  if (YAML::Node a = d["agents"]) {
    if (!a.IsSequence())
      s.Fail(a, f + ".agents", "expected a list of agent files (or inline agents)");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string w = f + ".agents[" + std::to_string(i) + "]";
      AgentInfo ag;
      MapSection(s, a[i], w, [&](const Src& ss, const YAML::Node& root, const std::string& fw) {
        ag = AgentFrom(ss, root, fw);
      });
      if (out.FindAgent(ag.id)) s.Fail(a[i], w, "duplicate agent id '" + ag.id + "'");
      out.agents.push_back(std::move(ag));
    }
  }
  if (YAML::Node o = d["objects"]) {
    MapSection(s, o, f + ".objects",
               [&](const Src& ss, const YAML::Node& root, const std::string& fw) {
                 ObjectsFrom(ss, root, fw, &out.objects, &out.locations);
               });
  }
  if (YAML::Node t = d["tasks"]) {
    MapSection(s, t, f + ".tasks",
               [&](const Src& ss, const YAML::Node& root, const std::string& fw) {
                 out.tasks = TasksFrom(ss, root, fw).tasks;
               });
  }
  if (YAML::Node r = d["robots"]) {
    ListSection(s, r, f + ".robots", "robots",
                [&](const Src& ss, const YAML::Node& n, const std::string& w) {
                  Robot rb = RobotFrom(ss, n, w);
                  if (out.FindRobot(rb.id))
                    ss.Fail(n, w + ".id", "duplicate robot id '" + rb.id + "'");
                  out.robots.push_back(std::move(rb));
                });
  }
  if (YAML::Node g = d["scene"]) {
    ListSection(s, g, f + ".scene", "scene",
                [&](const Src& ss, const YAML::Node& n, const std::string& w) {
                  Primitive p = PrimitiveFrom(ss, n, w);
                  if (out.FindPrimitive(p.id))
                    ss.Fail(n, w + ".id", "duplicate scene id '" + p.id + "'");
                  out.scene.push_back(std::move(p));
                });
  }
  if (YAML::Node c = d["cameras"]) {
    ListSection(s, c, f + ".cameras", "cameras",
                [&](const Src& ss, const YAML::Node& n, const std::string& w) {
                  Camera cam = CameraFrom(ss, n, w);
                  if (out.FindCamera(cam.id))
                    ss.Fail(n, w + ".id", "duplicate camera id '" + cam.id + "'");
                  out.cameras.push_back(std::move(cam));
                });
  }
  return out;
}

template <typename F>
auto Catch(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ParseError& e) {
    return InvalidArgument(e.message);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace

Result<AgentInfo> ParseAgent(const std::string& text, const std::string& file) {
  return Catch([&]() -> Result<AgentInfo> {
    return AgentFrom(Src{file, fs::path(file).parent_path().string()}, LoadYaml(text, file), "");
  });
}

Status ParseObjects(const std::string& text, const std::string& file,
                    std::map<std::string, ObjectInfo>* objects,
                    std::map<std::string, Location>* locations) {
  return Catch([&]() -> Status {
    ObjectsFrom(Src{file, ""}, LoadYaml(text, file), "", objects, locations);
    return Status::Ok();
  });
}

Result<TaskFile> ParseTasks(const std::string& text, const std::string& file) {
  return Catch([&]() -> Result<TaskFile> {
    return TasksFrom(Src{file, ""}, LoadYaml(text, file), "");
  });
}

Result<Description> LoadFromCellFile(const std::string& cell_file_text,
                                     const std::string& cell_file, const std::string& name) {
  auto d = Catch([&]() -> Result<Description> {
    YAML::Node root = LoadYaml(cell_file_text, cell_file);
    Description out;
    out.name = name;
    if (!root.IsMap() || !root["description"]) return out;
    Src s{cell_file, fs::path(cell_file).parent_path().string()};
    return DescriptionFrom(s, root["description"], name);
  });
  if (!d.ok()) return d;
  if (Status v = Validate(*d); !v.ok()) return v.Prefixed(cell_file + ": description");
  return d;
}

Result<Description> ParseTexts(const std::string& cell, const std::vector<std::string>& agent_yaml,
                               const std::string& objects_yaml, const std::string& tasks_yaml) {
  auto d = Catch([&]() -> Result<Description> {
    Description out;
    out.name = cell;
    for (size_t i = 0; i < agent_yaml.size(); ++i) {
      const std::string file = "agent file " + std::to_string(i);
      AgentInfo a = AgentFrom(Src{file, ""}, LoadYaml(agent_yaml[i], file), "");
      if (out.FindAgent(a.id)) throw ParseError{file + ": duplicate agent id '" + a.id + "'"};
      out.agents.push_back(std::move(a));
    }
    ObjectsFrom(Src{"objects file", ""}, LoadYaml(objects_yaml, "objects file"), "", &out.objects,
                &out.locations);
    out.tasks = TasksFrom(Src{"tasks file", ""}, LoadYaml(tasks_yaml, "tasks file"), "").tasks;
    return out;
  });
  if (!d.ok()) return d;
  HRC_RETURN_IF_ERROR(Validate(*d));
  return d;
}

Result<Description> LoadConfigTree(const std::string& config_dir, const std::string& cell,
                                   const std::vector<std::string>& agent_ids) {
  auto d = Catch([&]() -> Result<Description> {
    Description out;
    out.name = cell;
    for (const auto& id : agent_ids) {
      const std::string path = config_dir + "/agents/" + id + ".yaml";
      auto t = ReadText(path);
      if (!t.ok()) return t.status();
      AgentInfo a = AgentFrom(Src{path, ""}, LoadYaml(*t, path), "");
      if (out.FindAgent(a.id)) throw ParseError{path + ": duplicate agent id '" + a.id + "'"};
      out.agents.push_back(std::move(a));
    }
    const std::string objects = config_dir + "/objects/" + cell + ".yaml";
    auto o = ReadText(objects);
    if (!o.ok()) return o.status();
    ObjectsFrom(Src{objects, ""}, LoadYaml(*o, objects), "", &out.objects, &out.locations);
    const std::string tasks = config_dir + "/cells/" + cell + "/tasks.yaml";
    auto t = ReadText(tasks);
    if (!t.ok()) return t.status();
    out.tasks = TasksFrom(Src{tasks, ""}, LoadYaml(*t, tasks), "").tasks;
    return out;
  });
  if (!d.ok()) return d;
  HRC_RETURN_IF_ERROR(Validate(*d));
  return d;
}

namespace {

Status CheckFrame(const Description& d, const FrameRef& f, const std::string& w) {
  if (f.robot.empty()) return Status::Ok();
  if (!d.FindRobot(f.robot)) {
    return InvalidArgument(w + ".robot: unknown robot '" + f.robot + "' (list it under robots)");
  }
  return Status::Ok();
}

}  // namespace

Status Validate(const Description& d) {
  std::set<std::string> ids;
  for (size_t i = 0; i < d.agents.size(); ++i) {
    if (!ids.insert(d.agents[i].id).second) {
      return InvalidArgument("agents[" + std::to_string(i) + "]: duplicate agent id '" +
                             d.agents[i].id + "'");
    }
  }
  std::set<std::string> task_ids;
  for (const auto& t : d.tasks) task_ids.insert(t.id);
  if (task_ids.size() != d.tasks.size()) return InvalidArgument("tasks: duplicate task id");
  for (size_t i = 0; i < d.tasks.size(); ++i) {
    const TaskSpec& t = d.tasks[i];
    const std::string w = "tasks[" + std::to_string(i) + "] (" + t.id + ")";
    for (const auto& p : t.after)
      if (!task_ids.count(p)) return InvalidArgument(w + ".after: unknown task '" + p + "'");
    for (size_t j = 0; j < t.subtasks.size(); ++j) {
      for (size_t k = 0; k < t.subtasks[j].elementary.size(); ++k) {
        const Elementary& e = t.subtasks[j].elementary[k];
        const std::string we =
            w + ".subtasks[" + std::to_string(j) + "].elementary[" + std::to_string(k) + "]";
        if (!d.objects.count(e.object)) {
          return InvalidArgument(we + ".object: unknown object '" + e.object +
                                 "' (define it in the objects file)");
        }
        if (!e.target.empty() && !d.locations.count(e.target)) {
          return InvalidArgument(we + ".target: unknown location '" + e.target +
                                 "' (define it under locations in the objects file)");
        }
      }
    }
  }
  for (size_t i = 0; i < d.robots.size(); ++i) {
    const Robot& r = d.robots[i];
    if (!r.agent.empty() && !d.FindAgent(r.agent)) {
      return InvalidArgument("robots[" + std::to_string(i) + "] (" + r.id +
                             ").agent: unknown agent '" + r.agent + "'");
    }
    if (Sha256Hex(r.urdf_text) != r.urdf_sha256) {
      return InvalidArgument("robots[" + std::to_string(i) + "] (" + r.id +
                             ").urdf_sha256: does not match the URDF text");
    }
  }
  for (size_t i = 0; i < d.scene.size(); ++i) {
    const Primitive& p = d.scene[i];
    const std::string w = "scene[" + std::to_string(i) + "] (" + p.id + ")";
    HRC_RETURN_IF_ERROR(CheckFrame(d, p.frame, w + ".frame"));
    if (!p.object.empty() && !d.objects.count(p.object)) {
      return InvalidArgument(w + ".object: unknown object '" + p.object + "'");
    }
  }
  for (size_t i = 0; i < d.cameras.size(); ++i) {
    HRC_RETURN_IF_ERROR(
        CheckFrame(d, d.cameras[i].mount,
                   "cameras[" + std::to_string(i) + "] (" + d.cameras[i].id + ").mount"));
  }
  return Status::Ok();
}

}  // namespace hrc::cell
