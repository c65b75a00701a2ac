// plugins/allocation/cell.h — the crusher-style cell as the allocator sees it: agent
// information (paper 001 Table I), object information (Table II), target locations, and
// the task file (Table IV: precedence, elementary tasks and their requirements, expected
// durations, the worker's posture per task).
//
// Loaded from config/agents/*.yaml, config/objects/<cell>.yaml and
// config/cells/<cell>/tasks.yaml (schema: docs/allocation.md). Plain values, copyable;
// loading is the only I/O and returns errors as values naming the file and field.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::alloc {

enum class AgentKind { kHuman, kRobot };
const char* AgentKindName(AgentKind k);  // "human" | "robot"

// Table I. Units in the names.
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
};

// Table II.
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
};

// Eq. 4 parameters: rest angles (REBA neutral posture) and stiffnesses per joint.
struct WorkloadModel {
  std::map<std::string, double> rest_deg;
  std::map<std::string, double> stiffness;  // energy units per deg^2
};

struct Cell {
  std::string name;
  std::vector<AgentInfo> agents;  // in file order: human first, then robot
  std::map<std::string, ObjectInfo> objects;
  std::map<std::string, Location> locations;
  std::vector<TaskSpec> tasks;  // in file order (T1..T28)
  WorkloadModel workload;

  const AgentInfo* FindAgent(const std::string& id) const;
  const TaskSpec* FindTask(const std::string& id) const;
};

// Loads config/agents/<agent>.yaml for each agent id, config/objects/<cell>.yaml and
// config/cells/<cell>/tasks.yaml under config_dir, plus the workload calibration in
// config/agents/human.yaml. Checks every reference (precedence ids exist and form a
// DAG, objects and locations exist, profiles exist).
Result<Cell> LoadCell(const std::string& config_dir, const std::string& cell,
                      const std::vector<std::string>& agent_ids = {"human", "panda"});

// Same, from YAML texts (tests, fuzzing). `source` names the texts in messages.
Result<Cell> ParseCell(const std::string& cell, const std::vector<std::string>& agent_yaml,
                       const std::string& objects_yaml, const std::string& tasks_yaml);

}  // namespace hrc::alloc
