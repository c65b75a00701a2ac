// plugins/allocation/allocation_plugin.cc — hrc_allocation.so, kind "hrc.allocation/1".
//
// Action `allocation.energy` (docs/allocation.md, "The energy action"): Eq. 4 of one
// joint-angle sample {trunk, neck, shoulder_*, elbow_*, wrist_*} under the cell's calibrated
// stiffnesses and rest angles (config/agents/<human>.yaml, read with the cell); result
// {energy_uj, energy, joints}. Pure, completed at once like allocate; needs the section.
//
// Action `allocation.allocate`, two forms of args (docs/allocation.md):
//   - the full request JSON ("version"/"tasks" present): result = the decision JSON;
//   - the model's short args {agent, now, status, by, started, ended}: the request is built
//     from them and the cell (adapter.h), result = {decision, task?, agent, policy,
//     request, answer}.
// The answer is a pure function of the recorded request (decide.h), computed on the
// calling thread and completed at once at the host's current virtual time, so
// `hrcctl replay --verify` re-runs every recorded request and diffs the result. A request
// the library rejects completes as a failure {"error": "<status>"}; nothing throws across
// the line (the SDK also catches).
//
// Config section (read once, in the constructor; adapter.h lists the fields): without
// `cell` (e.g. "{}" when the cell file has no section for this plugin) only the full form
// works. With it, the agents, objects and tasks come from the host's cell description
// (hrc.cell/1, docs/cell.md); only a host that offers no hrc.cell/1 (older than this
// one) makes the plugin read them from the section's config_dir (docs/allocation.md). A
// section that does not load (bad field, a description without tasks) fails the plugin's
// creation: the constructor throws, the SDK logs "plugin constructor failed: <message>"
// and the host refuses to start ("create() returned NULL").
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

#include "cell/cell.h"
#include "hrc/plugin.hpp"
#include "plugins/allocation/adapter.h"
#include "plugins/allocation/decide.h"

namespace {

class Allocation final : public hrc::sdk::Plugin {
 public:
  explicit Allocation(const hrc_host* h) : Plugin(h) {
    nlohmann::json c = nlohmann::json::parse(host().Config(), nullptr, false);
    if (c.is_discarded() || !c.is_object())
      Refuse("hrc.allocation.hfsm: the config section is not a JSON object");
    if (!c.contains("cell") && !c.contains("config_dir")) return;  // full form only
    auto s = Setup(c);
    if (!s.ok())
      Refuse("hrc.allocation.hfsm: plugins.hrc.allocation.hfsm in the cell file" +
             (c.contains("cell_dir") && c["cell_dir"].is_string()
                  ? " (in " + c["cell_dir"].get<std::string>() + ")"
                  : std::string()) +
             ": " + s.status().ToString());
    setup_ = std::make_unique<const hrc::alloc::AllocSetup>(std::move(*s));
  }
  Allocation(const Allocation&) = delete;
  Allocation& operator=(const Allocation&) = delete;

  // The cell from the host's description (hrc.cell/1: hrcd read the files once and
  // recorded them; replay serves the record), or — only from an older host without
  // hrc.cell/1 — from the section's config_dir file tree (docs/allocation.md).
  hrc::Result<hrc::alloc::AllocSetup> Setup(const nlohmann::json& c) const {
    std::string_view desc;
    if (!host().CellDescription(&desc)) return hrc::alloc::SetupFromConfig(c);
    auto d = hrc::cell::FromJsonText(desc);
    if (!d.ok()) return d.status().Prefixed("the host's cell description (hrc.cell/1)");
    if (d->tasks.empty()) {
      return hrc::FailedPrecondition(
          "the cell description has no tasks: give the cell file a description: section "
          "with agents, objects and tasks (docs/cell.md); under a host with hrc.cell/1 this "
          "plugin reads no cell files (config_dir is for older hosts)");
    }
    const hrc::alloc::Cell cell = hrc::alloc::CellFromDescription(*d);
    auto inst = hrc::alloc::InstanceFromCell(cell, hrc::alloc::WorkloadParams{});
    if (!inst.ok()) return inst.status().Prefixed("cell " + cell.name);
    auto s = hrc::alloc::SetupFromInstance(std::move(*inst), c);
    if (s.ok()) s->workload_model = cell.workload;
    return s;
  }

  // Fails creation: the SDK logs "plugin constructor failed: <message>" through the host
  // (hrcd: "error [hrc.allocation.hfsm] plugin constructor failed: ...") and returns NULL.
  [[noreturn]] static void Refuse(const std::string& message) { throw std::runtime_error(message); }

  // hrc.replay/1 (docs/plugins.md, "Re-runnable actions"): both actions are functions of
  // the config section, the cell description and the request's args alone, so `hrcctl
  // replay --verify` re-runs them through this .so and diffs the results.
  const void* Extension(std::string_view id) override {
    static constexpr const char* kRerun[] = {"allocation.allocate", "allocation.energy", nullptr};
    static constexpr hrc_plugin_replay kReplay = {sizeof(hrc_plugin_replay), kRerun};
    return id == HRC_EXT_REPLAY ? &kReplay : nullptr;
  }

  // [thread-safe]: setup_ is immutable after construction.
  void StartAction(const hrc::sdk::Request& r) override {
    const std::string action(r.action);
    if (action != "allocation.allocate" && action != "allocation.energy") {
      host().Fail(r.id,
                  "unknown action " + action + "; offered: allocation.allocate, allocation.energy",
                  host().Now());
      return;
    }
    nlohmann::json req = nlohmann::json::parse(r.args, nullptr, false);
    if (req.is_discarded()) {
      host().Fail(r.id, action + ": args are not JSON", host().Now());
      return;
    }
    if (action == "allocation.energy") {
      if (!setup_) {
        host().Fail(r.id,
                    "allocation.energy needs the plugin's config section (plugins: "
                    "{hrc.allocation.hfsm: {config_dir, cell, ...}} in the cell file): the "
                    "stiffnesses and rest angles come from the cell's human agent",
                    host().Now());
        return;
      }
      auto e = hrc::alloc::EnergyOfPosture(setup_->workload_model, req);
      if (!e.ok()) {
        host().Fail(r.id, e.status().ToString(), host().Now());
        return;
      }
      host().Complete(r.id, HRC_OUTCOME_OK, e->dump(), host().Now());
      return;
    }
    auto d = hrc::alloc::Allocate(setup_.get(), req);
    if (!d.ok()) {
      host().Fail(r.id, d.status().ToString(), host().Now());
      return;
    }
    host().Complete(r.id, HRC_OUTCOME_OK, d->dump(), host().Now());
  }

 private:
  std::unique_ptr<const hrc::alloc::AllocSetup> setup_;  // null: no config section
};

constexpr const char* kActions[] = {"allocation.allocate", "allocation.energy", nullptr};

}  // namespace

HRC_PLUGIN(Allocation, "hrc.allocation.hfsm", "0.1.0", HRC_KIND_ALLOCATION, nullptr, kActions,
           "paper 001 task allocation: greedy, sequential and planned policies")
