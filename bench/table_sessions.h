// bench/table_sessions.h — seeded table-assembly sessions as recorded input sequences:
// the scripted person of daemon/model/table_driver.h with a random leg order, a random
// hold at which a leg lies far away, and random first-time recovery cases. Used by
// bench/model_bench (timed replay) and bench/model_switch_test (engine == switch).
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "daemon/model/model.h"
#include "daemon/model/table_driver.h"

namespace hrc::bench {

// Sessions back to back until at least `total_inputs` inputs; each starts with kStart.
inline std::vector<std::vector<model::Input>> MakeTableSessions(const model::Model& m,
                                                                uint64_t seed,
                                                                size_t total_inputs) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<model::Input>> sessions;
  size_t n = 0;
  while (n < total_inputs) {
    model::testing::TableScript sc;
    for (size_t i = 3; i > 0; --i) std::swap(sc.order[i], sc.order[rng() % (i + 1)]);
    sc.first_side = rng() % 2 ? "A" : "B";
    sc.far_leg_at_hold = static_cast<int>(rng() % 5) - 1;
    sc.no_grasp_first = rng() % 4 == 0;
    sc.grasp_fails_first = rng() % 6 == 0;
    sc.verify_fails_first = rng() % 5 == 0;
    model::testing::TableDriver d(m, sc);
    d.Run();
    std::vector<model::Input> in;
    for (const auto& l : d.log()) in.push_back(l.input);
    n += in.size();
    sessions.push_back(std::move(in));
  }
  return sessions;
}

}  // namespace hrc::bench
