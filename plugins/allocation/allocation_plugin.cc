// plugins/allocation/allocation_plugin.cc — hrc_allocation.so, kind "hrc.allocation/1".
//
// Action `allocation.allocate`: args = the request JSON of docs/allocation.md, result =
// the decision JSON. The answer is a pure function of the args (decide.h), computed on the
// calling thread and completed at once at the host's current virtual time, so the core's
// `replay --verify` can re-run any recorded request and diff the result. A request the
// library rejects completes as a failure {"error": "<status>"}; nothing throws across the
// line (the SDK also catches). No config section is read.
#include <nlohmann/json.hpp>
#include <string>

#include "hrc/plugin.hpp"
#include "plugins/allocation/decide.h"

namespace {

class Allocation final : public hrc::sdk::Plugin {
 public:
  using Plugin::Plugin;
  Allocation(const Allocation&) = delete;
  Allocation& operator=(const Allocation&) = delete;

  // [thread-safe]: no member state.
  void StartAction(const hrc::sdk::Request& r) override {
    if (r.action != "allocation.allocate") {
      host().Fail(r.id,
                  "unknown action " + std::string(r.action) + "; offered: allocation.allocate",
                  host().Now());
      return;
    }
    nlohmann::json req = nlohmann::json::parse(r.args, nullptr, false);
    if (req.is_discarded()) {
      host().Fail(r.id, "allocation.allocate: args are not JSON", host().Now());
      return;
    }
    auto d = hrc::alloc::DecideJson(req);
    if (!d.ok()) {
      host().Fail(r.id, d.status().ToString(), host().Now());
      return;
    }
    host().Complete(r.id, HRC_OUTCOME_OK, d->dump(), host().Now());
  }
};

constexpr const char* kActions[] = {"allocation.allocate", nullptr};

}  // namespace

HRC_PLUGIN(Allocation, "hrc.allocation.hfsm", "0.1.0", HRC_KIND_ALLOCATION, nullptr, kActions,
           "paper 001 task allocation: greedy, sequential and planned policies")
