// plugins/allocation/cell.cc — the allocator's view of the cell description (cell/cell.h):
// the description's values plus the Eq. 4 workload model calibrated once.
#include "plugins/allocation/cell.h"

#include "plugins/allocation/workload.h"

namespace hrc::alloc {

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

Cell CellFromDescription(const cell::Description& d) {
  Cell c;
  c.name = d.name;
  c.agents = d.agents;
  c.objects = d.objects;
  c.locations = d.locations;
  c.tasks = d.tasks;
  WorkloadCalibration cal = DefaultCalibration();
  if (const cell::WorkloadCalibration* w = d.HumanWorkload()) {
    cal.rest_deg = w->rest_deg;
    cal.edge_deg = w->edge_deg;
    cal.energy_at_edges = w->energy_at_edges;
  }
  c.workload = Calibrate(cal);
  return c;
}

Result<Cell> LoadCell(const std::string& config_dir, const std::string& cell,
                      const std::vector<std::string>& agent_ids) {
  auto d = cell::LoadConfigTree(config_dir, cell, agent_ids);
  if (!d.ok()) return d.status().Prefixed(config_dir + " (" + cell + ")");
  return CellFromDescription(*d);
}

Result<Cell> ParseCell(const std::string& cell, const std::vector<std::string>& agent_yaml,
                       const std::string& objects_yaml, const std::string& tasks_yaml) {
  auto d = cell::ParseTexts(cell, agent_yaml, objects_yaml, tasks_yaml);
  if (!d.ok()) return d.status();
  return CellFromDescription(*d);
}

}  // namespace hrc::alloc
