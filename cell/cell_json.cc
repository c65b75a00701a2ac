// cell/cell_json.cc — the cell description's canonical JSON form (docs/cell.md, "JSON
// form"): what the run start records and hrc.cell/1 serves. FromJson reads exactly what
// ToJson writes; every error names the JSON path of the field.
#include <cmath>
#include <set>

#include "cell/cell.h"

namespace hrc::cell {
namespace {
using json = nlohmann::json;

json Opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json PoseJson(const Pose& p) { return {{"xyz", p.xyz}, {"rpy", p.rpy}}; }
json FrameJson(const FrameRef& f) {
  if (f.robot.empty()) return "cell";
  return {{"robot", f.robot}, {"link", f.link}};
}

json AgentJson(const AgentInfo& a) {
  json j = {{"id", a.id},
            {"kind", AgentKindName(a.kind)},
            {"base_position_mm", a.base_position_mm},
            {"payload_kg", a.payload_kg},
            {"precision_mm", a.precision_mm},
            {"reach_mm", a.reach_mm},
            {"speed_mm_s", a.speed_mm_s},
            {"force_range_n", {a.force_min_n, a.force_max_n}},
            {"gripper_types", a.gripper_types},
            {"gripping_force_n", a.gripping_force_n},
            {"tools", a.tools},
            {"workload", nullptr}};
  if (a.workload) {
    json joints = json::object();
    for (const auto& [k, rest] : a.workload->rest_deg) {
      auto e = a.workload->edge_deg.find(k);
      joints[k] = {{"rest_deg", rest},
                   {"edge_deg", e == a.workload->edge_deg.end() ? rest : e->second}};
    }
    j["workload"] = {{"energy_at_edges", a.workload->energy_at_edges}, {"joints", joints}};
  }
  return j;
}

json RequiresJson(const Requirements& r) {
  json j = json::object();
  if (r.payload_kg) j["payload_kg"] = *r.payload_kg;
  if (r.precision_mm) j["precision_mm"] = *r.precision_mm;
  if (r.reach_mm) j["reach_mm"] = *r.reach_mm;
  if (r.force_n) j["force_n"] = *r.force_n;
  if (r.gripping_force_n) j["gripping_force_n"] = *r.gripping_force_n;
  if (r.gripper) j["gripper"] = *r.gripper;
  if (r.tool) j["tool"] = *r.tool;
  return j;
}

json TaskJson(const TaskSpec& t) {
  json subs = json::array();
  for (const auto& s : t.subtasks) {
    json el = json::array();
    for (const auto& e : s.elementary) {
      el.push_back({{"kind", e.kind},
                    {"object", e.object},
                    {"target", e.target},
                    {"requires", RequiresJson(e.requires_)}});
    }
    subs.push_back({{"name", s.name}, {"elementary", el}});
  }
  return {{"id", t.id},
          {"name", t.name},
          {"branch", t.branch},
          {"after", t.after},
          {"human_only", t.human_only},
          {"human_only_reason", t.human_only_reason},
          {"subtasks", subs},
          {"instruction", t.instruction},
          {"duration_s", {{"human", Opt(t.duration_human_s)}, {"robot", Opt(t.duration_robot_s)}}},
          {"ergonomics_profile", t.ergonomics_profile},
          {"posture", t.posture}};
}

// ---- Reading ------------------------------------------------------------------------

struct Bad {
  std::string message;
};

class R {
 public:
  R(const json& j, std::string path) : j_(j), path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw Bad{"cell description: " + (path_.empty() ? std::string("(root)") : path_) + ": " + what};
  }
  R At(const char* key) const {
    if (!j_.is_object()) Fail("expected an object");
    auto it = j_.find(key);
    if (it == j_.end()) R(j_, Sub(key)).Fail("missing");
    return R(*it, Sub(key));
  }
  R At(size_t i) const { return R(j_.at(i), path_ + "[" + std::to_string(i) + "]"); }
  void Keys(const std::set<std::string>& allowed) const {
    if (!j_.is_object()) Fail("expected an object");
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!allowed.count(it.key())) R(*it, Sub(it.key().c_str())).Fail("unknown field");
    }
  }
  size_t Size() const {
    if (!j_.is_array()) Fail("expected an array");
    return j_.size();
  }
  bool Null() const { return j_.is_null(); }
  const json& raw() const { return j_; }
  double Num() const {
    if (!j_.is_number()) Fail("expected a number");
    double d = j_.get<double>();
    if (!std::isfinite(d)) Fail("expected a finite number");
    return d;
  }
  std::optional<double> OptNum() const {
    if (j_.is_null()) return std::nullopt;
    return Num();
  }
  std::string Str() const {
    if (!j_.is_string()) Fail("expected a string");
    return j_.get<std::string>();
  }
  bool Bool() const {
    if (!j_.is_boolean()) Fail("expected true or false");
    return j_.get<bool>();
  }
  template <size_t N>
  std::array<double, N> Vec() const {
    if (Size() != N) Fail("expected " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = At(i).Num();
    return out;
  }
  std::vector<std::string> Strs() const {
    std::vector<std::string> out;
    for (size_t i = 0, n = Size(); i < n; ++i) out.push_back(At(i).Str());
    return out;
  }
  std::map<std::string, double> NumMap() const {
    if (!j_.is_object()) Fail("expected an object");
    std::map<std::string, double> out;
    for (auto it = j_.begin(); it != j_.end(); ++it)
      out[it.key()] = R(*it, Sub(it.key().c_str())).Num();
    return out;
  }

 private:
  std::string Sub(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
  const json& j_;
  std::string path_;
};

Pose PoseFrom(const R& r) {
  r.Keys({"xyz", "rpy"});
  return {r.At("xyz").Vec<3>(), r.At("rpy").Vec<3>()};
}
FrameRef FrameFrom(const R& r) {
  if (r.raw().is_string()) {
    if (r.Str() != "cell") r.Fail("expected \"cell\" or {robot, link}");
    return {};
  }
  r.Keys({"robot", "link"});
  return {r.At("robot").Str(), r.At("link").Str()};
}

AgentInfo AgentFrom(const R& r) {
  r.Keys({"id", "kind", "base_position_mm", "payload_kg", "precision_mm", "reach_mm", "speed_mm_s",
          "force_range_n", "gripper_types", "gripping_force_n", "tools", "workload"});
  AgentInfo a;
  a.id = r.At("id").Str();
  const std::string kind = r.At("kind").Str();
  if (kind == "human")
    a.kind = AgentKind::kHuman;
  else if (kind == "robot")
    a.kind = AgentKind::kRobot;
  else
    r.At("kind").Fail("expected human or robot");
  a.base_position_mm = r.At("base_position_mm").Vec<3>();
  a.payload_kg = r.At("payload_kg").Num();
  a.precision_mm = r.At("precision_mm").Num();
  a.reach_mm = r.At("reach_mm").Num();
  a.speed_mm_s = r.At("speed_mm_s").Num();
  auto fr = r.At("force_range_n").Vec<2>();
  a.force_min_n = fr[0];
  a.force_max_n = fr[1];
  a.gripper_types = r.At("gripper_types").Strs();
  a.gripping_force_n = r.At("gripping_force_n").Num();
  a.tools = r.At("tools").Strs();
  R w = r.At("workload");
  if (!w.Null()) {
    w.Keys({"energy_at_edges", "joints"});
    WorkloadCalibration cal;
    cal.energy_at_edges = w.At("energy_at_edges").Num();
    R joints = w.At("joints");
    if (!joints.raw().is_object()) joints.Fail("expected an object");
    for (auto it = joints.raw().begin(); it != joints.raw().end(); ++it) {
      R jr = joints.At(it.key().c_str());
      jr.Keys({"rest_deg", "edge_deg"});
      cal.rest_deg[it.key()] = jr.At("rest_deg").Num();
      cal.edge_deg[it.key()] = jr.At("edge_deg").Num();
    }
    a.workload = std::move(cal);
  }
  return a;
}

TaskSpec TaskFrom(const R& r) {
  r.Keys({"id", "name", "branch", "after", "human_only", "human_only_reason", "subtasks",
          "instruction", "duration_s", "ergonomics_profile", "posture"});
  TaskSpec t;
  t.id = r.At("id").Str();
  t.name = r.At("name").Str();
  t.branch = r.At("branch").Str();
  t.after = r.At("after").Strs();
  t.human_only = r.At("human_only").Bool();
  t.human_only_reason = r.At("human_only_reason").Str();
  R subs = r.At("subtasks");
  for (size_t i = 0, n = subs.Size(); i < n; ++i) {
    R s = subs.At(i);
    s.Keys({"name", "elementary"});
    Subtask st;
    st.name = s.At("name").Str();
    R el = s.At("elementary");
    for (size_t k = 0, m = el.Size(); k < m; ++k) {
      R e = el.At(k);
      e.Keys({"kind", "object", "target", "requires"});
      Elementary x;
      x.kind = e.At("kind").Str();
      x.object = e.At("object").Str();
      x.target = e.At("target").Str();
      R q = e.At("requires");
      q.Keys({"payload_kg", "precision_mm", "reach_mm", "force_n", "gripping_force_n", "gripper",
              "tool"});
      const json& qj = q.raw();
      if (qj.contains("payload_kg")) x.requires_.payload_kg = q.At("payload_kg").Num();
      if (qj.contains("precision_mm")) x.requires_.precision_mm = q.At("precision_mm").Num();
      if (qj.contains("reach_mm")) x.requires_.reach_mm = q.At("reach_mm").Num();
      if (qj.contains("force_n")) x.requires_.force_n = q.At("force_n").Num();
      if (qj.contains("gripping_force_n"))
        x.requires_.gripping_force_n = q.At("gripping_force_n").Num();
      if (qj.contains("gripper")) x.requires_.gripper = q.At("gripper").Str();
      if (qj.contains("tool")) x.requires_.tool = q.At("tool").Str();
      st.elementary.push_back(std::move(x));
    }
    t.subtasks.push_back(std::move(st));
  }
  t.instruction = r.At("instruction").Str();
  R d = r.At("duration_s");
  d.Keys({"human", "robot"});
  t.duration_human_s = d.At("human").OptNum();
  t.duration_robot_s = d.At("robot").OptNum();
  t.ergonomics_profile = r.At("ergonomics_profile").Str();
  t.posture = r.At("posture").NumMap();
  return t;
}

Description DescriptionFrom(const R& r) {
  r.Keys(
      {"version", "name", "agents", "objects", "locations", "tasks", "robots", "scene", "cameras"});
  if (r.At("version").Num() != 1) r.At("version").Fail("expected 1 (this hrcd reads version 1)");
  Description d;
  d.name = r.At("name").Str();
  R agents = r.At("agents");
  for (size_t i = 0, n = agents.Size(); i < n; ++i) d.agents.push_back(AgentFrom(agents.At(i)));
  R objects = r.At("objects");
  for (size_t i = 0, n = objects.Size(); i < n; ++i) {
    R o = objects.At(i);
    o.Keys({"id", "weight_kg", "position_mm", "dimension_mm", "grasp_types", "grasping_status"});
    ObjectInfo x;
    x.id = o.At("id").Str();
    x.weight_kg = o.At("weight_kg").Num();
    x.position_mm = o.At("position_mm").Vec<3>();
    x.dimension_mm = o.At("dimension_mm").Vec<3>();
    x.grasp_types = o.At("grasp_types").Strs();
    x.grasping_status = static_cast<int>(o.At("grasping_status").Num());
    if (d.objects.count(x.id)) o.At("id").Fail("duplicate object id '" + x.id + "'");
    d.objects[x.id] = std::move(x);
  }
  R locations = r.At("locations");
  for (size_t i = 0, n = locations.Size(); i < n; ++i) {
    R l = locations.At(i);
    l.Keys({"id", "position_mm"});
    Location x{l.At("id").Str(), l.At("position_mm").Vec<3>()};
    if (d.locations.count(x.id)) l.At("id").Fail("duplicate location id '" + x.id + "'");
    d.locations[x.id] = std::move(x);
  }
  R tasks = r.At("tasks");
  for (size_t i = 0, n = tasks.Size(); i < n; ++i) d.tasks.push_back(TaskFrom(tasks.At(i)));
  R robots = r.At("robots");
  for (size_t i = 0, n = robots.Size(); i < n; ++i) {
    R b = robots.At(i);
    b.Keys({"id", "agent", "urdf", "urdf_text", "urdf_sha256", "base"});
    Robot x;
    x.id = b.At("id").Str();
    x.agent = b.At("agent").Str();
    x.urdf = b.At("urdf").Str();
    x.urdf_text = b.At("urdf_text").Str();
    x.urdf_sha256 = b.At("urdf_sha256").Str();
    x.base = PoseFrom(b.At("base"));
    d.robots.push_back(std::move(x));
  }
  R scene = r.At("scene");
  for (size_t i = 0, n = scene.Size(); i < n; ++i) {
    R p = scene.At(i);
    p.Keys({"id", "shape", "frame", "pose", "size_m", "radius_m", "length_m", "mass_kg", "rgba",
            "object"});
    Primitive x;
    x.id = p.At("id").Str();
    const std::string shape = p.At("shape").Str();
    if (shape == "box")
      x.shape = Shape::kBox;
    else if (shape == "cylinder")
      x.shape = Shape::kCylinder;
    else if (shape == "capsule")
      x.shape = Shape::kCapsule;
    else if (shape == "plane")
      x.shape = Shape::kPlane;
    else if (shape == "sphere")
      x.shape = Shape::kSphere;
    else
      p.At("shape").Fail("unknown shape '" + shape + "'");
    x.frame = FrameFrom(p.At("frame"));
    x.pose = PoseFrom(p.At("pose"));
    x.size_m = p.At("size_m").Vec<3>();
    x.radius_m = p.At("radius_m").Num();
    x.length_m = p.At("length_m").Num();
    x.mass_kg = p.At("mass_kg").Num();
    x.rgba = p.At("rgba").Vec<4>();
    x.object = p.At("object").Str();
    d.scene.push_back(std::move(x));
  }
  R cameras = r.At("cameras");
  for (size_t i = 0, n = cameras.Size(); i < n; ++i) {
    R c = cameras.At(i);
    c.Keys({"id", "mount", "pose", "width", "height", "fx", "fy", "cx", "cy", "distortion",
            "rate_hz", "encodings", "depth_range_m"});
    Camera x;
    x.id = c.At("id").Str();
    x.mount = FrameFrom(c.At("mount"));
    x.pose = PoseFrom(c.At("pose"));
    auto Dim = [&](const char* k) {
      double v = c.At(k).Num();
      if (v < 1 || v > 65535 || v != std::floor(v)) c.At(k).Fail("expected 1..65535 pixels");
      return static_cast<uint32_t>(v);
    };
    x.width = Dim("width");
    x.height = Dim("height");
    x.fx = c.At("fx").Num();
    x.fy = c.At("fy").Num();
    x.cx = c.At("cx").Num();
    x.cy = c.At("cy").Num();
    R dist = c.At("distortion");
    for (size_t k = 0, m = dist.Size(); k < m; ++k) x.distortion.push_back(dist.At(k).Num());
    x.rate_hz = c.At("rate_hz").Num();
    x.encodings = c.At("encodings").Strs();
    auto range = c.At("depth_range_m").Vec<2>();
    x.depth_min_m = range[0];
    x.depth_max_m = range[1];
    d.cameras.push_back(std::move(x));
  }
  return d;
}

}  // namespace

json ToJson(const Description& d) {
  json agents = json::array();
  for (const auto& a : d.agents) agents.push_back(AgentJson(a));
  json objects = json::array();
  for (const auto& [id, o] : d.objects) {
    objects.push_back({{"id", o.id},
                       {"weight_kg", o.weight_kg},
                       {"position_mm", o.position_mm},
                       {"dimension_mm", o.dimension_mm},
                       {"grasp_types", o.grasp_types},
                       {"grasping_status", o.grasping_status}});
  }
  json locations = json::array();
  for (const auto& [id, l] : d.locations)
    locations.push_back({{"id", l.id}, {"position_mm", l.position_mm}});
  json tasks = json::array();
  for (const auto& t : d.tasks) tasks.push_back(TaskJson(t));
  json robots = json::array();
  for (const auto& r : d.robots) {
    robots.push_back({{"id", r.id},
                      {"agent", r.agent},
                      {"urdf", r.urdf},
                      {"urdf_text", r.urdf_text},
                      {"urdf_sha256", r.urdf_sha256},
                      {"base", PoseJson(r.base)}});
  }
  json scene = json::array();
  for (const auto& p : d.scene) {
    scene.push_back({{"id", p.id},
                     {"shape", ShapeName(p.shape)},
                     {"frame", FrameJson(p.frame)},
                     {"pose", PoseJson(p.pose)},
                     {"size_m", p.size_m},
                     {"radius_m", p.radius_m},
                     {"length_m", p.length_m},
                     {"mass_kg", p.mass_kg},
                     {"rgba", p.rgba},
                     {"object", p.object}});
  }
  json cameras = json::array();
  for (const auto& c : d.cameras) {
    cameras.push_back({{"id", c.id},
                       {"mount", FrameJson(c.mount)},
                       {"pose", PoseJson(c.pose)},
                       {"width", c.width},
                       {"height", c.height},
                       {"fx", c.fx},
                       {"fy", c.fy},
                       {"cx", c.cx},
                       {"cy", c.cy},
                       {"distortion", c.distortion},
                       {"rate_hz", c.rate_hz},
                       {"encodings", c.encodings},
                       {"depth_range_m", {c.depth_min_m, c.depth_max_m}}});
  }
  return {{"version", 1},       {"name", d.name},         {"agents", agents},
          {"objects", objects}, {"locations", locations}, {"tasks", tasks},
          {"robots", robots},   {"scene", scene},         {"cameras", cameras}};
}

std::string CanonicalJson(const Description& d) { return ToJson(d).dump(); }

Result<Description> FromJson(const json& j) {
  Description d;
  try {
    d = DescriptionFrom(R(j, ""));
  } catch (const Bad& b) {
    return InvalidArgument(b.message);
  } catch (const json::exception& e) {
    return InvalidArgument(std::string("cell description: ") + e.what());
  }
  if (Status v = Validate(d); !v.ok()) return v.Prefixed("cell description");
  return d;
}

Result<Description> FromJsonText(std::string_view text) {
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) {
    return InvalidArgument("cell description: not valid JSON (" + std::to_string(text.size()) +
                           " bytes)");
  }
  return FromJson(j);
}

}  // namespace hrc::cell
