// sim/crusher/crusher_world.cc — `sim.crusher`, the hrc.world/1 plugin of the crusher
// cell (paper 001): owns virtual time, answers the Panda's motion.* requests after seeded
// durations, plays the worker (task_done after the worker's seeded duration of the task
// they were instructed to do, and their joint angles on it as human.posture samples every
// posture_period) and the operator (start_signal at the run's start).
// The logic is sim/crusher/crusher.h (pure); this file is the ABI adapter.
//
// World protocol (docs/architecture.md), as sim/script: Deliver learns each request's issue
// time and the worker's region from the derived step record the core delivers before it
// dispatches the step's requests; StartAction schedules; NextTime reports the earliest
// scheduled time; Advance(t) completes / proposes what is due at t, at t. Resume
// rebuilds the schedule from this world's own recorded events.
//
// Each event is printed as one line "[t=12.345s] world: ..." on the configured output
// (stdout: hrcd's log, beside the speech plugin's "[t=...] robot says: ..." lines);
// errors also go to host().Log. Printing and logging never throw out of a hook (a host
// log service that threw, as hrcd's did before 431ff22, would drop the rest of an Advance).
//
// Thread: every hook runs on the core thread; the mutex guards the Sim because
// StartAction and Cancel are [thread-safe] by ABI. Host calls are made without the lock.
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/plugin.hpp"
#include "cell/cell.h"
#include "sim/crusher/crusher.h"

namespace {

using hrc::crusher::Act;
using hrc::crusher::Sim;
using nlohmann::json;

// The cell: the host's description (hrc.cell/1: read once by hrcd and recorded in the run
// start), or — only from an older host that offers no hrc.cell/1 — the crusher file tree
// under the section's config_dir (sim/crusher/README.md).
hrc::Result<hrc::cell::Description> LoadDescription(const hrc::sdk::Host& host,
                                                    const hrc::crusher::SimConfig& c) {
  std::string_view desc;
  if (!host.CellDescription(&desc)) {
    auto d = hrc::cell::LoadConfigTree(c.config_dir, c.cell);
    if (!d.ok()) {
      return d.status().Prefixed("sim.crusher: loading cell '" + c.cell + "' from config_dir " +
                                 c.config_dir + " (a host without hrc.cell/1)");
    }
    return d;
  }
  auto d = hrc::cell::FromJsonText(desc);
  if (!d.ok()) return d.status().Prefixed("sim.crusher: the host's cell description (hrc.cell/1)");
  if (d->tasks.empty()) {
    return hrc::FailedPrecondition(
        "sim.crusher: the cell description has no tasks: give the cell file a description: "
        "section with agents, objects and tasks (docs/cell.md)");
  }
  return d;
}

// nullopt for an empty section: the cell has no `plugins: sim.crusher:` (hrcd loads every
// plugin of its plugin directories, so this world is also loaded in other cells).
std::optional<Sim> MakeSim(const hrc::sdk::Host& host) {
  json cfg = json::parse(host.Config(), nullptr, false);
  if (cfg.is_discarded()) cfg = json::object();
  if (cfg.is_object() && cfg.empty()) return std::nullopt;
  auto c = hrc::crusher::ParseSimConfig(cfg);
  std::string error;
  if (!c.ok()) {
    error = c.status().message() + " (sim/crusher/README.md)";
  } else if (auto cell = LoadDescription(host, *c); !cell.ok()) {
    error = cell.status().message();
  } else {
    return Sim(std::move(*cell), *c);
  }
  throw std::runtime_error(error);  // the SDK logs "plugin constructor failed: <error>"
}

class CrusherWorld final : public hrc::sdk::Plugin {
 public:
  explicit CrusherWorld(const hrc_host* h) : Plugin(h), sim_(MakeSim(host())) {
    if (!sim_) return;  // not configured in this cell: idle, fails any request
    const std::string& o = sim_->config().output;
    out_ = o == "stdout" ? stdout : o == "stderr" ? stderr : nullptr;
    Print(0, "cell " + sim_->config().cell + " (" + std::to_string(sim_->cell().tasks.size()) +
                 " tasks), seed " + std::to_string(sim_->config().seed) + ", spread " +
                 json(sim_->config().spread).dump());
  }
  CrusherWorld(const CrusherWorld&) = delete;
  CrusherWorld& operator=(const CrusherWorld&) = delete;

  void StartAction(const hrc::sdk::Request& r) override {
    json args = json::parse(r.args, nullptr, false);
    if (!args.is_object()) args = json::object();
    const hrc_vtime now = host().Now();
    if (!sim_) {
      host().Fail(r.id,
                  "sim.crusher is not configured in this cell (no plugins: sim.crusher: "
                  "section in the cell file)",
                  now);
      return;
    }
    std::lock_guard<std::mutex> lock(mu_);
    sim_->Start(r.id.seq, r.id.index, r.action, args, now);
  }

  void Cancel(hrc_request_id id) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (sim_) sim_->Cancel(id.seq, id.index);
  }

  void Deliver(std::string_view record) override {
    if (!sim_) return;
    json j = json::parse(record, nullptr, false);
    const hrc_vtime t = j.is_object() ? j.value("vtime", hrc_vtime{0}) : 0;
    std::vector<Act> acts;
    {
      std::lock_guard<std::mutex> lock(mu_);
      acts = sim_->Deliver(j);
    }
    Do(acts, t);
  }

  std::optional<hrc_vtime> NextTime() override {
    std::lock_guard<std::mutex> lock(mu_);
    if (!sim_) return std::nullopt;
    return sim_->NextTime();
  }

  void Advance(hrc_vtime t) override {
    if (!sim_) return;
    std::vector<Act> acts;
    {
      std::lock_guard<std::mutex> lock(mu_);
      acts = sim_->TakeDue(t);
    }
    Do(acts, t);
  }

  void Resume(hrc_vtime last_vtime, std::string_view own_events) override {
    if (!sim_) return;
    json events = json::parse(own_events, nullptr, false);
    if (!events.is_array()) events = json::array();
    {
      std::lock_guard<std::mutex> lock(mu_);
      sim_->Resume(last_vtime, events);
    }
    Print(last_vtime, "resumed from " + std::to_string(events.size()) + " own events");
  }

 private:
  // Host calls, in order, at virtual time t; no lock held (the host may call back).
  void Do(const std::vector<Act>& acts, hrc_vtime t) {
    for (const Act& a : acts) {
      const hrc_request_id id{a.seq, a.index, 0};
      switch (a.kind) {
        case Act::Kind::kComplete:
          host().Complete(id, HRC_OUTCOME_OK, a.payload.dump(), t);
          break;
        case Act::Kind::kFail:
          host().Complete(id, HRC_OUTCOME_FAILURE, a.payload.dump(), t);
          break;
        case Act::Kind::kPropose:
          host().Propose(a.event_type.c_str(), a.payload.dump(), t);
          break;
        case Act::Kind::kLog:
          break;
      }
      if (!a.note.empty()) Print(t, a.note, a.error);
    }
  }

  // One event line; an error also goes to the host's log. Never throws.
  void Print(hrc_vtime t, const std::string& note, bool error = false) noexcept {
    try {
      const std::string line =
          "[t=" + hrc::crusher::Seconds(t) + "s] world: " + (error ? "ERROR " : "") + note;
      if (out_ != nullptr) {
        std::lock_guard<std::mutex> lock(out_mu_);
        std::fprintf(out_, "%s\n", line.c_str());
        std::fflush(out_);
      }
      if (error) host().Log(HRC_LOG_ERROR, line);
    } catch (...) {
    }
  }

  std::mutex mu_;
  std::optional<Sim> sim_;  // nullopt: not configured in this cell. Contents guarded by mu_
  std::mutex out_mu_;
  std::FILE* out_ = nullptr;  // not owned; stdout, stderr or none; writes under out_mu_
};

inline constexpr const char* kCrusherActions[] = {
    "motion.move_to_object",
    "motion.grasp",
    "motion.move_to_target",
    "motion.release",
    "motion.screw",
    "motion.connect",
    nullptr,
};
inline constexpr const char* kCrusherEvents[] = {"human_signal", "observation", "operator_command",
                                                 nullptr};

}  // namespace

HRC_PLUGIN(CrusherWorld, "sim.crusher", "0.1.0", HRC_KIND_WORLD, kCrusherEvents, kCrusherActions,
           "crusher cell world: seeded Panda motions, the worker's task_done, the start_signal")
