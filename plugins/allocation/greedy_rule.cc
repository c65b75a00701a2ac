// plugins/allocation/greedy_rule.cc — see greedy_rule.h.
#include "plugins/allocation/greedy_rule.h"

namespace hrc::alloc {

std::vector<GreedyPick> GreedyRule(const std::vector<int>& ready, std::vector<bool> available,
                                   const std::vector<std::vector<double>>& dur, int human,
                                   bool human_over_limit, nlohmann::json* why) {
  std::vector<GreedyPick> picks;
  const int m = static_cast<int>(available.size());
  for (int t : ready) {
    std::vector<int> cands;
    int capable_anywhere = 0;
    for (int a = 0; a < m; ++a) {
      if (dur[t][a] < 0) continue;
      ++capable_anywhere;
      if (available[a]) cands.push_back(a);
    }
    GreedyPick pick{t, -1, ""};
    if (cands.empty()) {
      pick.rule = "capable agents busy: wait";
    } else if (cands.size() == 1) {
      pick.agent = cands[0];
      pick.rule = (pick.agent == human && human_over_limit)
                      ? (capable_anywhere == 1 ? "no capable alternative"
                                               : "over the limit, but the capable robot is busy")
                      : "only capable available agent";
    } else {
      int best = -1;
      bool gate = human_over_limit && human >= 0;
      for (int a : cands) {
        if (gate && a == human) continue;
        if (best < 0 || dur[t][a] < dur[t][best]) best = a;
      }
      pick.agent = best;
      pick.rule = gate ? "workload gate" : "lowest expected duration";
    }
    if (why) {
      nlohmann::json r;
      r["task"] = t;
      r["capable_available"] = cands;
      r["rule"] = pick.rule;
      r["agent"] = pick.agent;
      why->push_back(r);
    }
    if (pick.agent >= 0) {
      available[pick.agent] = false;
      picks.push_back(pick);
    }
  }
  return picks;
}

}  // namespace hrc::alloc
