// plugins/allocation/greedy_rule.h — paper 001's allocation rule (Fig. 3) for one
// decision instant, shared by the greedy policy and the planner's greedy candidate.
//
// Ready tasks are taken in task-file order; each goes to the available agents capable of
// it: none -> it waits; one -> that one ("only capable available agent", or "no capable
// alternative" when it is the worker over the limit and no other agent is capable);
// several -> when the worker is over the limit (W(t) > 0, Eq. 5) the fastest non-human
// agent ("workload gate"), otherwise the lowest expected duration ("lowest expected
// duration"; ties to the lower agent index). An agent given a task is no longer
// available in this instant. So whenever an agent is available and a ready task is
// capable for it, it gets a task.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hrc::alloc {

struct GreedyPick {
  int task = -1, agent = -1;
  const char* rule = "";
};

// dur[task][agent] < 0 = not capable. `ready` in task-file order. When `why` is not null,
// one reason entry per ready task is appended (tasks and agents by index; the caller
// names them).
std::vector<GreedyPick> GreedyRule(const std::vector<int>& ready, std::vector<bool> available,
                                   const std::vector<std::vector<double>>& dur, int human,
                                   bool human_over_limit, nlohmann::json* why);

}  // namespace hrc::alloc
