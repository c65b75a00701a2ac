// cell/cell.h — the cell description (docs/cell.md): who works in the cell (agents), what
// lies in it (objects, target locations), what is to be done (tasks: the one parser of
// tasks.yaml), the robots (id and URDF, its bytes and SHA-256), the scene geometry (named
// primitives) and the cameras. Plain values, copyable, no I/O but the loaders below.
//
// hrcd loads it once from the cell file's `description:` section (LoadFromCellFile),
// records its canonical JSON in the run start (docs/events.md) and serves it to plugins
// through the host extension hrc.cell/1 (docs/plugins.md); a plugin or a world parses that
// JSON back with FromJson. So a run and its replay never read a cell file from disk after
// the start. Depends on api/ (hrc/status.hpp), yaml-cpp and nlohmann_json only.
//
// Units are in the field names: paper 001's agent and object tables in mm, kg, N; the
// geometry of robots, scene and cameras in metres and radians (as URDF).
// Errors are values naming file:line: field (YAML) or the JSON path (FromJson).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::cell {

// ---- Agents and objects (paper 001 Tables I and II; docs/allocation.md) -----------------

enum class AgentKind { kHuman, kRobot };
const char* AgentKindName(AgentKind k);  // "human" | "robot"

// Eq. 4 workload calibration of a human agent (`workload:` of its agent file): the rest
// angle and the edge of the worst REBA band per joint, in degrees.
struct WorkloadCalibration {
  double energy_at_edges = 0.5;
  std::map<std::string, double> rest_deg, edge_deg;
};

struct AgentInfo {
  std::string id;
  AgentKind kind = AgentKind::kHuman;
  std::array<double, 3> base_position_mm{};
  double payload_kg = 0;
  double precision_mm = 0;  // achievable placement precision: smaller is better
  double reach_mm = 0;
  double speed_mm_s = 0;
  double force_min_n = 0, force_max_n = 0;
  std::vector<std::string> gripper_types;
  double gripping_force_n = 0;
  std::vector<std::string> tools;
  std::optional<WorkloadCalibration> workload;  // humans only; absent: the default
};

struct ObjectInfo {
  std::string id;
  double weight_kg = 0;
  std::array<double, 3> position_mm{};
  std::array<double, 3> dimension_mm{};
  std::vector<std::string> grasp_types;  // grippers that can hold it as it lies
  int grasping_status = 0;               // 1 = grasped by some agent, 0 = free
};

struct Location {
  std::string id;
  std::array<double, 3> position_mm{};
};

// ---- Tasks (tasks.yaml, paper 001 Table IV; docs/allocation.md) --------------------------

// Requirements of one elementary task; an absent field is not checked.
struct Requirements {
  std::optional<double> payload_kg, precision_mm, reach_mm, force_n, gripping_force_n;
  std::optional<std::string> gripper, tool;
};

struct Elementary {
  std::string kind;    // move_to_object | grasp | move_to_target | release | screw | connect
  std::string object;  // object id
  std::string target;  // location id, may be empty
  Requirements requires_;
};

struct Subtask {
  std::string name;  // pick | place | screw | connect
  std::vector<Elementary> elementary;
};

// Joint name -> angle in degrees (trunk, neck, shoulder_*, elbow_*, wrist_*).
using JointAngles = std::map<std::string, double>;

struct TaskSpec {
  std::string id, name, branch;
  std::vector<std::string> after;
  bool human_only = false;
  std::string human_only_reason;
  std::vector<Subtask> subtasks;
  std::string instruction;
  std::optional<double> duration_human_s, duration_robot_s;  // nullopt: incapable
  std::string ergonomics_profile;  // profile name, empty when given inline
  JointAngles posture;             // resolved joint angles
  int line = 0;                    // where the task begins in its file (0: not from YAML)
};

// A parsed tasks file: tasks in file order. Object and location names are not checked
// against anything here (the whole description's Validate does).
struct TaskFile {
  std::string cell;  // its `cell:` field, "" when absent
  std::vector<TaskSpec> tasks;
};

// ---- Geometry (metres, radians; the cell frame unless a frame names a robot link) -------

// A pose: translation, then rotation roll-pitch-yaw about the fixed x, y, z axes (URDF's
// <origin xyz rpy>), relative to `frame`.
struct Pose {
  std::array<double, 3> xyz{};
  std::array<double, 3> rpy{};
};

// What a pose is relative to: the cell frame (robot empty), or a link of a robot.
struct FrameRef {
  std::string robot;  // a Robot id, "" = the cell frame
  std::string link;   // a link of that robot's URDF (not checked here)
};

struct Robot {
  std::string id;
  std::string agent;        // the agent id it acts for, "" when none
  std::string urdf;         // the path as the cell file writes it (relative to it)
  std::string urdf_text;    // the file's bytes, read once at load
  std::string urdf_sha256;  // hex SHA-256 of urdf_text
  Pose base;                // the robot's base link in the cell frame
};

enum class Shape { kBox, kCylinder, kCapsule, kPlane, kSphere };
const char* ShapeName(Shape s);  // box | cylinder | capsule | plane | sphere

// One named primitive of the scene (the work table, a tray, a part, a wall). Box: size_m
// is its full extent along x, y, z. Cylinder and capsule: radius_m and length_m along the
// local z axis (a capsule's length is between its sphere centres). Sphere: radius_m.
// Plane: the local x-y plane, normal +z; size_m[0..1] its extent, 0 = unbounded.
struct Primitive {
  std::string id;
  Shape shape = Shape::kBox;
  FrameRef frame;
  Pose pose;
  std::array<double, 3> size_m{};
  double radius_m = 0, length_m = 0;
  double mass_kg = 0;  // 0: static (fixed in its frame)
  std::array<double, 4> rgba{0.7, 0.7, 0.7, 1.0};
  std::string object;  // the ObjectInfo id it is the geometry of, "" when none
};

// A camera (hrc.frames/1 producers: a world renders it, a driver reads it). The optical
// frame is the usual one: z forward, x right, y down, posed by `pose` in `mount`.
struct Camera {
  std::string id;
  FrameRef mount;
  Pose pose;
  uint32_t width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;  // k1 k2 p1 p2 [k3]: Brown-Conrady; empty: none
  double rate_hz = 0;
  std::vector<std::string> encodings;       // rgb8 | depth16 (depth in mm)
  double depth_min_m = 0, depth_max_m = 0;  // 0, 0: no depth limits given
};

// ---- The whole description -----------------------------------------------------------

struct Description {
  std::string name;               // the cell's name
  std::vector<AgentInfo> agents;  // in the order the cell lists them
  std::map<std::string, ObjectInfo> objects;
  std::map<std::string, Location> locations;
  std::vector<TaskSpec> tasks;  // in file order
  std::vector<Robot> robots;
  std::vector<Primitive> scene;
  std::vector<Camera> cameras;

  const AgentInfo* FindAgent(std::string_view id) const;
  const TaskSpec* FindTask(std::string_view id) const;
  const Robot* FindRobot(std::string_view id) const;
  const Primitive* FindPrimitive(std::string_view id) const;
  const Camera* FindCamera(std::string_view id) const;
  // The first human agent's workload calibration, or nullptr.
  const WorkloadCalibration* HumanWorkload() const;
  bool empty() const;
};

// ---- Loading from YAML ---------------------------------------------------------------

// One agent file (config/agents/<id>.yaml). `file` names it in errors.
Result<AgentInfo> ParseAgent(const std::string& text, const std::string& file);
// An objects file: {objects: [...], locations: [...]} (config/objects/<cell>.yaml).
Status ParseObjects(const std::string& text, const std::string& file,
                    std::map<std::string, ObjectInfo>* objects,
                    std::map<std::string, Location>* locations);
// A tasks file (config/cells/<cell>/tasks.yaml): ids unique, every `after` names a task of
// the file, precedence acyclic, ergonomics profiles exist, durations positive or null.
// The task model's loader (daemon/model) and the allocation plugin both parse with this.
Result<TaskFile> ParseTasks(const std::string& text, const std::string& file);

// The `description:` section of a cell file (docs/cell.md). `cell_file_text` is the cell
// file's bytes and `cell_file` its path: every path in the section is relative to the
// cell file's directory; each section may be given inline or as a path to a YAML file
// holding it. `name` is the cell's name. A cell file without a `description:` section
// gives an empty description (Description::empty()).
Result<Description> LoadFromCellFile(const std::string& cell_file_text,
                                     const std::string& cell_file, const std::string& name);

// The crusher cell's file tree (before the cell file had a description): agents from
// <config_dir>/agents/<id>.yaml, objects and locations from <config_dir>/objects/<cell>.yaml,
// tasks from <config_dir>/cells/<cell>/tasks.yaml. For plugins running under a host that
// offers no hrc.cell/1, and for the offline tools.
Result<Description> LoadConfigTree(const std::string& config_dir, const std::string& cell,
                                   const std::vector<std::string>& agent_ids = {"human", "panda"});

// The same from texts (tests, fuzzing); each text is named in errors as given.
Result<Description> ParseTexts(const std::string& cell, const std::vector<std::string>& agent_yaml,
                               const std::string& objects_yaml, const std::string& tasks_yaml);

// Cross-references: agent ids unique, every task's objects and targets exist, robots'
// agents exist, frames name robots, ids unique per kind, sizes and intrinsics positive,
// encodings known. Run by every loader and by FromJson.
Status Validate(const Description& d);

// ---- The canonical JSON form (docs/cell.md, "JSON form") -------------------------------

// {version: 1, name, agents, objects, locations, tasks, robots, scene, cameras}: objects
// and locations as lists in id order, everything else in description order; no absolute
// paths. CanonicalJson is its key-sorted compact dump, the bytes the run start records.
nlohmann::json ToJson(const Description& d);
std::string CanonicalJson(const Description& d);
// Reads ToJson's form back (every field required, unknown keys refused) and validates.
// Errors name the JSON path: "cell description: tasks[3].duration_s.human: expected ...".
Result<Description> FromJson(const nlohmann::json& j);
Result<Description> FromJsonText(std::string_view text);

// Lower-case hex SHA-256 (FIPS 180-4) of `bytes`.
std::string Sha256Hex(std::string_view bytes);

}  // namespace hrc::cell
