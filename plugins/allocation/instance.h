// plugins/allocation/instance.h — an allocation problem as the schedulers see it: agents,
// tasks with per-agent expected durations (or incapable), precedence arcs, the human's
// posture energy per task (Eq. 4) and the workload parameters.
//
// The benchmark's instance JSON (docs/allocation.md, "Instance JSON") is this struct.
// Built from a Cell (capability and energy evaluated once), read from JSON, or generated
// from a seed. Plain values; all functions pure.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hrc/status.hpp"
#include "plugins/allocation/cell.h"
#include "plugins/allocation/workload.h"

namespace hrc::alloc {

struct InstanceAgent {
  std::string id;
  AgentKind kind = AgentKind::kHuman;
};

struct InstanceTask {
  std::string id;
  std::vector<int> preds;                       // indices into Instance::tasks
  std::vector<std::optional<double>> duration;  // per agent index; nullopt = incapable
  double energy = 0;                            // E of the worker's posture (Eq. 4)
};

struct Instance {
  std::string name;
  std::vector<InstanceAgent> agents;
  std::vector<InstanceTask> tasks;  // any order; preds must form a DAG
  WorkloadParams workload;

  int HumanIndex() const;  // -1 when there is no human
};

// Validates ids, arcs (in range, acyclic), durations (> 0, finite), and that every task
// has a capable agent.
Status Validate(const Instance& inst);

nlohmann::json ToJson(const Instance& inst);
Result<Instance> InstanceFromJson(const nlohmann::json& j);

// The cell's tasks: durations from duration_s (robot: null = incapable, and 0 capability
// by Eqs. 2-3 also makes it incapable), energy from each task's posture.
Result<Instance> InstanceFromCell(const Cell& cell, const WorkloadParams& wp);

// The seeded generator of the benchmark (docs/allocation.md, "Generator").
struct GeneratorParams {
  int tasks = 20;
  double density = 0.2;         // probability of an arc i -> j for i < j, within a window
  double robot_slowdown = 1.5;  // robot duration = slowdown * human duration * noise
  double robot_incapable_share = 0.2;
  uint64_t seed = 1;
  WorkloadParams workload;
};
Instance Generate(const GeneratorParams& p);

// Lower bound on makespan: max of the critical path with the fastest capable durations,
// the work only one agent can do, and the best fractional split of the rest (LP).
double LowerBound(const Instance& inst);

// Topological order (Kahn, smallest index first); empty when cyclic.
std::vector<int> TopologicalOrder(const Instance& inst);

}  // namespace hrc::alloc
