// plugins/allocation/duration.cc — see duration.h.
#include "plugins/allocation/duration.h"

#include <cmath>

namespace hrc::alloc {

std::optional<double> Expected(const DurationModel& m, const std::string& task,
                               const std::string& agent) {
  auto b = m.base.find({task, agent});
  if (b == m.base.end()) return std::nullopt;
  auto f = m.factor.find(agent);
  const double prior = b->second * (f == m.factor.end() ? 1.0 : f->second);
  auto o = m.observed.find({task, agent});
  if (o == m.observed.end()) return prior;
  const double cnt = o->second.first;
  return (m.prior_weight * prior + cnt * o->second.second) / (m.prior_weight + cnt);
}

Result<DurationModel> Update(const DurationModel& m, const std::string& task,
                             const std::string& agent, double observed_s) {
  auto b = m.base.find({task, agent});
  if (b == m.base.end())
    return InvalidArgument("duration update: no expected duration for task " + task + " on " +
                           agent);
  if (!std::isfinite(observed_s) || observed_s <= 0)
    return InvalidArgument("duration update: observed duration must be positive and finite");
  DurationModel n = m;
  double& f = n.factor.emplace(agent, 1.0).first->second;
  f = (1 - m.factor_rate) * f + m.factor_rate * (observed_s / b->second);
  auto& obs = n.observed[{task, agent}];
  obs.second = (obs.second * obs.first + observed_s) / (obs.first + 1);
  obs.first += 1;
  return n;
}

nlohmann::json ToJson(const DurationModel& m) {
  nlohmann::json j;
  j["factor_rate"] = m.factor_rate;
  j["prior_weight"] = m.prior_weight;
  j["base"] = nlohmann::json::array();
  for (const auto& [k, v] : m.base)
    j["base"].push_back({{"task", k.first}, {"agent", k.second}, {"s", v}});
  j["factor"] = m.factor;
  j["observed"] = nlohmann::json::array();
  for (const auto& [k, v] : m.observed)
    j["observed"].push_back(
        {{"task", k.first}, {"agent", k.second}, {"n", v.first}, {"mean_s", v.second}});
  return j;
}

Result<DurationModel> DurationModelFromJson(const nlohmann::json& j) {
  try {
    DurationModel m;
    m.factor_rate = j.at("factor_rate").get<double>();
    m.prior_weight = j.at("prior_weight").get<double>();
    for (const auto& b : j.at("base"))
      m.base[{b.at("task"), b.at("agent")}] = b.at("s").get<double>();
    for (auto it = j.at("factor").begin(); it != j.at("factor").end(); ++it)
      m.factor[it.key()] = it.value().get<double>();
    for (const auto& o : j.at("observed"))
      m.observed[{o.at("task"), o.at("agent")}] = {o.at("n").get<int>(),
                                                   o.at("mean_s").get<double>()};
    return m;
  } catch (const nlohmann::json::exception& e) {
    return InvalidArgument(std::string("duration model JSON: ") + e.what());
  }
}

}  // namespace hrc::alloc
