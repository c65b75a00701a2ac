// sim/script/script_world.cc — the script world: an hrc.world/1 plugin that owns
// virtual time for tests and the table demo, and answers the cell's perception.*
// and motion.* requests from a script (sim/script/script.h, docs/scripts.md).
//
// World protocol (docs/architecture.md): StartAction schedules the scripted answer at
// (time the request was issued + after); Advance(t) completes / proposes what is
// due at t; NextTime reports the earliest scheduled time. The issue time of each
// request comes from the derived step record the core delivers before it
// dispatches the request. A request the script does not expect, or an
// expectation still open when the run finishes or goes idle, fails the run: the
// world logs it and proposes the observation `script.failed` {message}.
// Resume rebuilds the schedule from this world's own recorded events.
//
// Thread: every hook runs on the core thread (world starts are synchronous);
// a mutex still guards the members because StartAction is [thread-safe] by ABI.
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "hrc/plugin.hpp"
#include "sim/script/script.h"

namespace {

using hrc::script::Matcher;
using nlohmann::json;

std::string IdString(hrc_request_id id) {
  return std::to_string(id.seq) + "." + std::to_string(id.index);
}

class ScriptWorld final : public hrc::sdk::Plugin {
 public:
  explicit ScriptWorld(const hrc_host* h) : Plugin(h), matcher_(hrc::script::Script{}) {
    json cfg = json::parse(host().Config(), nullptr, false);
    // hrcd loads every plugin of its directories; a cell that does not configure this
    // world (no plugins.sim.script section: only the host's cell_dir) gets an idle one.
    if (cfg.is_object() && !cfg.contains("script") &&
        (cfg.empty() || (cfg.size() == 1 && cfg.contains("cell_dir")))) {
      idle_ = true;
      return;
    }
    if (!cfg.is_object() || !cfg.contains("script") || !cfg["script"].is_string()) {
      throw std::runtime_error("sim.script: config needs `script: FILE` (docs/scripts.md)");
    }
    std::filesystem::path p = cfg["script"].get<std::string>();
    if (p.is_relative() && cfg.contains("cell_dir") && cfg["cell_dir"].is_string()) {
      p = std::filesystem::path(cfg["cell_dir"].get<std::string>()) / p;
    }
    std::ifstream in(p);
    if (!in) throw std::runtime_error("sim.script: cannot read script " + p.string());
    std::stringstream ss;
    ss << in.rdbuf();
    auto sc = hrc::script::ParseScript(ss.str(), p.string());
    if (!sc.ok()) throw std::runtime_error("sim.script: " + sc.status().message());
    matcher_ = Matcher(std::move(*sc));
    ScheduleSpontaneous(0);
  }

  void StartAction(const hrc::sdk::Request& r) override {
    if (idle_) {
      host().Fail(r.id,
                  "sim.script is not configured in this cell (give plugins: sim.script: "
                  "{script: FILE} in the cell file)",
                  host().Now());
      return;
    }
    std::lock_guard<std::mutex> lock(mu_);
    const std::string id = IdString(r.id);
    json args = json::parse(r.args, nullptr, false);
    if (args.is_discarded()) args = json::object();
    auto m = matcher_.Match(id, std::string(r.action), args);
    const hrc_vtime now = host().Now();
    if (!m.ok()) {
      host().Fail(r.id, m.status().message(), now);
      FailRun(m.status().message(), now);
      return;
    }
    const auto& step = matcher_.script().steps[*m];
    auto it = issued_.find(id);
    hrc_vtime base = it == issued_.end() ? now : it->second;
    Item item;
    item.id = r.id;
    item.ok = step.ok;
    item.payload = step.result.dump();
    item.note = step.note;
    Schedule(base + step.after_ns, std::move(item));
  }

  void Deliver(std::string_view record) override {
    if (idle_) return;
    std::lock_guard<std::mutex> lock(mu_);
    json j = json::parse(record, nullptr, false);
    if (!j.is_object()) return;
    const std::string kind = j.value("kind", "");
    const hrc_vtime t = j.value("vtime", int64_t{0});
    if (kind == "step") {
      if (j.contains("requests") && j["requests"].is_array()) {
        for (const auto& q : j["requests"]) {
          if (q.is_object() && q.contains("id") && q["id"].is_string()) {
            issued_[q["id"].get<std::string>()] = t;
          }
        }
      }
      if (j.value("finished", false)) CheckComplete("the run finished", t);
    } else if (kind == "idle") {
      CheckComplete("the cell went idle", t);
    }
  }

  std::optional<hrc_vtime> NextTime() override {
    std::lock_guard<std::mutex> lock(mu_);
    if (schedule_.empty()) return std::nullopt;
    return std::get<0>(schedule_.begin()->first);
  }

  void Advance(hrc_vtime t) override {
    std::unique_lock<std::mutex> lock(mu_);
    while (!schedule_.empty() && std::get<0>(schedule_.begin()->first) <= t) {
      Item item = std::move(schedule_.begin()->second);
      schedule_.erase(schedule_.begin());
      lock.unlock();  // the host may call back (now_vtime) while we complete
      if (item.is_event) {
        json p = {{"name", item.name}, {"args", json::parse(item.payload)}};
        host().Propose(item.event_type.c_str(), p.dump(), t);
      } else {
        host().Complete(item.id, item.ok ? HRC_OUTCOME_OK : HRC_OUTCOME_FAILURE, item.payload, t);
      }
      if (!item.note.empty()) host().Log(HRC_LOG_INFO, "script: " + item.note);
      lock.lock();
    }
  }

  void Resume(hrc_vtime last_vtime, std::string_view own_events) override {
    std::lock_guard<std::mutex> lock(mu_);
    schedule_.clear();
    matcher_ = Matcher(matcher_.script());
    json events = json::parse(own_events, nullptr, false);
    if (events.is_array()) {
      for (const auto& e : events) {
        if (!e.is_object()) continue;
        const std::string type = e.value("type", "");
        if (type == "action_result") {
          json args = e.contains("args") ? e["args"] : json::object();
          (void)matcher_.Match(e.value("request", ""), e.value("action", ""), args);
        } else if (type == "human_signal" || type == "observation") {
          (void)matcher_.ConsumeEvent(e.value("name", ""));
        }
      }
    }
    ScheduleSpontaneous(last_vtime);
  }

 private:
  struct Item {
    bool is_event = false;
    hrc_request_id id{};
    bool ok = true;
    std::string event_type;
    std::string name;
    std::string payload;  // result or args JSON
    std::string note;
  };

  void Schedule(hrc_vtime t, Item item) {
    schedule_.emplace(std::make_tuple(t, counter_++), std::move(item));
  }

  // REQUIRES: mu_ held.
  void ScheduleSpontaneous(hrc_vtime not_before) {
    const auto& steps = matcher_.script().steps;
    for (size_t i = 0; i < steps.size(); ++i) {
      const auto& s = steps[i];
      if (!s.expect.empty() || matcher_.consumed(i)) continue;
      Item item;
      item.is_event = true;
      item.event_type = s.event_type;
      item.name = s.name;
      item.payload = s.args.dump();
      item.note = s.note;
      Schedule(std::max<hrc_vtime>(s.at_ns, not_before), std::move(item));
    }
  }

  // REQUIRES: mu_ held.
  void CheckComplete(const std::string& when, hrc_vtime t) {
    auto missing = matcher_.Missing();
    if (missing.empty()) {
      if (!reported_complete_) host().Log(HRC_LOG_INFO, "script '" + matcher_.script().name +
                                                             "': every expectation met");
      reported_complete_ = true;
      return;
    }
    std::string m = "script '" + matcher_.script().name + "': " + when + " but " +
                    missing.front() + " never came";
    if (missing.size() > 1) m += " (and " + std::to_string(missing.size() - 1) + " more)";
    FailRun(m, t);
  }

  // REQUIRES: mu_ held.
  void FailRun(const std::string& message, hrc_vtime t) {
    if (!failures_.insert(message).second) return;
    host().Log(HRC_LOG_ERROR, message);
    json p = {{"name", "script.failed"}, {"args", {{"message", message}}}};
    host().Propose("observation", p.dump(), t);
  }

  bool idle_ = false;  // no script configured: answers nothing, schedules nothing
  std::mutex mu_;
  Matcher matcher_;                                  // guarded by mu_
  std::map<std::tuple<hrc_vtime, uint64_t>, Item> schedule_;  // guarded by mu_
  std::map<std::string, hrc_vtime> issued_;          // request id -> issue vtime; mu_
  std::set<std::string> failures_;                   // reported once each; mu_
  uint64_t counter_ = 0;                             // mu_
  bool reported_complete_ = false;                   // mu_
};

#include "sim/script/actions.inc"  // kScriptActions: the table model's perception/motion actions

inline constexpr const char* kScriptEvents[] = {"human_signal", "observation", nullptr};

}  // namespace

HRC_PLUGIN(ScriptWorld, "sim.script", "0.1.0", HRC_KIND_WORLD, kScriptEvents, kScriptActions,
           "scripted world: answers perception/motion requests from a script, owns virtual time")
