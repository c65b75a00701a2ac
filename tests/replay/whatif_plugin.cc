// tests/replay/whatif_plugin.cc — hrc_test_whatif_allocation.so: "another build" of the
// allocation plugin for replay's what-if (tests/replay_e2e_test.cc): the same id
// (hrc.allocation.hfsm), kind and actions, declared re-runnable through hrc.replay/1, but
// it answers differently — allocation.allocate with {"agent": <args.agent>} only and
// allocation.energy with {"energy_uj": 0} — so `hrcctl replay --plugin
// hrc.allocation.hfsm=THIS` finds the first difference of each result at /result/answer
// and /result/energy (the recorded results' first keys after "agent" / before "energy_uj").
// With config {"fail": true} it fails every request instead (difference at /outcome).
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "hrc/plugin.hpp"

namespace {

class WhatIf final : public hrc::sdk::Plugin {
 public:
  explicit WhatIf(const hrc_host* h) : Plugin(h) {
    const auto c = nlohmann::json::parse(host().Config(), nullptr, false);
    fail_ = c.is_object() && c.value("fail", false);
  }

  const void* Extension(std::string_view id) override {
    static constexpr const char* kRerun[] = {"allocation.allocate", "allocation.energy", nullptr};
    static constexpr hrc_plugin_replay kReplay = {sizeof(hrc_plugin_replay), kRerun};
    return id == HRC_EXT_REPLAY ? &kReplay : nullptr;
  }

  void StartAction(const hrc::sdk::Request& r) override {
    if (fail_) {
      host().Fail(r.id, "what-if: fails every request", host().Now());
      return;
    }
    const auto args = nlohmann::json::parse(r.args, nullptr, false);
    nlohmann::json out = nlohmann::json::object();
    if (std::string_view(r.action) == "allocation.allocate") {
      out["agent"] = args.is_object() ? args.value("agent", std::string()) : std::string();
    } else {
      out["energy_uj"] = 0;
    }
    host().Complete(r.id, HRC_OUTCOME_OK, out.dump(), host().Now());
  }

 private:
  bool fail_ = false;
};

constexpr const char* kActions[] = {"allocation.allocate", "allocation.energy", nullptr};

}  // namespace

HRC_PLUGIN(WhatIf, "hrc.allocation.hfsm", "0.0.1-whatif", HRC_KIND_ALLOCATION, nullptr, kActions,
           "replay what-if: the allocation plugin's id and actions, other answers")
