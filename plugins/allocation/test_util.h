// plugins/allocation/test_util.h — helpers shared by the allocation tests: the config
// directory of the source tree, and small hand-made instances.
#pragma once

#include <cstdlib>
#include <string>

#include "plugins/allocation/instance.h"

namespace hrc::alloc::testing {

inline std::string ConfigDir() {
  const char* s = std::getenv("HRC_SOURCE_DIR");
  return std::string(s ? s : ".") + "/config";
}

// Two agents, human first. dur: {human, robot}; a negative robot duration = incapable.
inline InstanceTask T(const std::string& id, double h, double r, std::vector<int> preds = {},
                      double energy = 0.1) {
  InstanceTask t;
  t.id = id;
  t.preds = std::move(preds);
  t.duration = {h, r < 0 ? std::nullopt : std::optional<double>(r)};
  t.energy = energy;
  return t;
}

inline Instance TwoAgents(std::vector<InstanceTask> tasks, double limit = 0.4) {
  Instance i;
  i.name = "hand";
  i.agents = {{"human", AgentKind::kHuman}, {"robot", AgentKind::kRobot}};
  i.tasks = std::move(tasks);
  i.workload.limit = limit;
  return i;
}

}  // namespace hrc::alloc::testing

#include "plugins/allocation/decide.h"

namespace hrc::alloc::testing {

// The request at t = 0: every agent available, tasks without predecessors ready.
inline Request StartRequest(const Instance& inst, Policy p, uint64_t seed = 1) {
  Request r;
  r.policy = p;
  r.seed = seed;
  r.workload = inst.workload;
  for (const auto& a : inst.agents) r.agents.push_back({a.id, a.kind, true, "", 0});
  for (const auto& t : inst.tasks) {
    RequestTask rt;
    rt.id = t.id;
    for (int q : t.preds) rt.after.push_back(inst.tasks[q].id);
    rt.status = rt.after.empty() ? TaskStatus::kReady : TaskStatus::kBlocked;
    rt.duration = t.duration;
    rt.energy = t.energy;
    r.tasks.push_back(rt);
  }
  return r;
}

}  // namespace hrc::alloc::testing
