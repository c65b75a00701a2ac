// plugins/allocation/duration.h — expected task durations per agent, learned from
// observed durations as the assembly goes (paper 001's future work).
//
// Estimate for (task, agent) = base duration from config x the agent's speed factor,
// unless the task itself has been observed, then the mean of its observations blended
// with the base. Each update is one event in the daemon, so Update is a pure function of
// (model, observation) and a replay recomputes the same estimates.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "hrc/status.hpp"

namespace hrc::alloc {

struct DurationModel {
  // (task, agent) -> base expected duration in s from config; absent = not capable.
  std::map<std::pair<std::string, std::string>, double> base;
  // agent -> multiplicative speed factor, starts at 1.
  std::map<std::string, double> factor;
  // (task, agent) -> (count, mean) of observed durations.
  std::map<std::pair<std::string, std::string>, std::pair<int, double>> observed;
  double factor_rate = 0.3;   // EMA rate of the agent factor. Default: 0.3
  double prior_weight = 1.0;  // weight of the base, in observations. Default: 1
};

// Expected duration; nullopt when (task, agent) has no base (not capable).
std::optional<double> Expected(const DurationModel& m, const std::string& task,
                               const std::string& agent);

// One observation: `agent` finished `task` in `observed_s` seconds. Pure.
// kInvalidArgument when the pair is unknown or observed_s is not a positive finite number.
Result<DurationModel> Update(const DurationModel& m, const std::string& task,
                             const std::string& agent, double observed_s);

nlohmann::json ToJson(const DurationModel& m);
Result<DurationModel> DurationModelFromJson(const nlohmann::json& j);

}  // namespace hrc::alloc
