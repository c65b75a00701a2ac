// plugins/allocation/capability.h — capability of an agent for a task, paper 001
// Eqs. 2-3: C_i = prod_j c_j, c_j = prod_k c_{j,k}, each c_{j,k} in {0,1} from the
// elementary task's requirements against the agent (Table I) and object (Table II).
//
// Pure functions over loaded config values; no I/O.
#pragma once

#include <string>
#include <vector>

#include "plugins/allocation/cell.h"

namespace hrc::alloc {

struct ElementaryCapability {
  std::string kind, object, target;
  int c = 0;           // c_{j,k}
  std::string failed;  // first failing check, e.g. "reach: 948 mm > 855 mm"; empty when c=1
};

struct SubtaskCapability {
  std::string name;
  int c = 0;  // c_j, Eq. 3
  std::vector<ElementaryCapability> elementary;
};

struct TaskCapability {
  std::string task, agent;
  int C = 0;  // C_i, Eq. 2
  std::vector<SubtaskCapability> subtasks;
};

// c_{j,k}. Checks, when they apply: reach (requires.reach_mm, else the distance from the
// agent base to the object or target), payload (requires.payload_kg, else object
// weight, for grasp), gripper (grasp: the object's grasp_types must share one of the
// agent's gripper types; requires.gripper must be among them), grasping status (grasp: the
// object must be free), precision, force, gripping force, tool.
ElementaryCapability EvaluateElementary(const Elementary& e, const AgentInfo& agent,
                                        const Cell& cell);

// Eqs. 2-3 for one task and agent.
TaskCapability EvaluateTask(const TaskSpec& task, const AgentInfo& agent, const Cell& cell);

// Table III text for a task: one row per sub-task and elementary task, one column per
// agent, the product row last.
std::string FormatCapabilityTable(const TaskSpec& task, const Cell& cell);

}  // namespace hrc::alloc
