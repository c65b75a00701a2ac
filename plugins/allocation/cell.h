// plugins/allocation/cell.h — the cell as the allocator sees it: the cell description's
// agents (paper 001 Table I), objects (Table II), target locations and tasks (Table IV),
// which live in the cell part (cell/cell.h, docs/cell.md), plus the allocator's own Eq. 4
// workload model calibrated from the human agent. The value types are the cell part's,
// under their old names here.
//
// Under hrcd the plugin takes the description from the host (hrc.cell/1) and builds this
// with CellFromDescription; LoadCell reads the crusher file tree itself (an older host
// without hrc.cell/1, the offline tools and tests). Errors are values naming the file,
// line and field.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cell/cell.h"
#include "hrc/status.hpp"

namespace hrc::alloc {

using AgentKind = cell::AgentKind;
using cell::AgentKindName;
using AgentInfo = cell::AgentInfo;
using ObjectInfo = cell::ObjectInfo;
using Location = cell::Location;
using Requirements = cell::Requirements;
using Elementary = cell::Elementary;
using Subtask = cell::Subtask;
using JointAngles = cell::JointAngles;
using TaskSpec = cell::TaskSpec;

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
  WorkloadModel workload;       // calibrated from the human agent's workload: (or the default)

  const AgentInfo* FindAgent(const std::string& id) const;
  const TaskSpec* FindTask(const std::string& id) const;
};

// The allocator's view of a cell description: its agents, objects, locations and tasks,
// and the workload model Calibrate()s from the first human agent's calibration
// (DefaultCalibration() when it gives none).
Cell CellFromDescription(const cell::Description& d);

// Loads config/agents/<agent>.yaml for each agent id, config/objects/<cell>.yaml and
// config/cells/<cell>/tasks.yaml under config_dir (cell::LoadConfigTree).
Result<Cell> LoadCell(const std::string& config_dir, const std::string& cell,
                      const std::vector<std::string>& agent_ids = {"human", "panda"});

// Same, from YAML texts (tests, fuzzing): cell::ParseTexts.
Result<Cell> ParseCell(const std::string& cell, const std::vector<std::string>& agent_yaml,
                       const std::string& objects_yaml, const std::string& tasks_yaml);

}  // namespace hrc::alloc
