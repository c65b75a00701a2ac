// sim/crusher/crusher.cc — see crusher.h.
#include "sim/crusher/crusher.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sim/draw/draw.h"

namespace hrc::crusher {
namespace {

using nlohmann::json;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kFailAfterNs = 1'000'000'000;  // a refused request's answer, 1 s later

// Ranks in the schedule's key: same-time items in this order.
constexpr int kRankStart = 0;
constexpr int kRankRequest = 1;
constexpr int kRankHuman = 2;
constexpr int kRankPosture = 3;

// Seconds × factor as whole milliseconds, in ns; at least 1 ms.
int64_t ScaledNs(double seconds, double factor) {
  int64_t ms = std::llround(seconds * 1000.0 * factor);
  return std::max<int64_t>(ms, 1) * kMs;
}

std::string IdString(uint64_t seq, uint32_t index) {
  return std::to_string(seq) + "." + std::to_string(index);
}

// A request key that sorts by (seq, index) as text.
std::string RequestKey(uint64_t seq, uint32_t index) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%020llu.%010u", static_cast<unsigned long long>(seq), index);
  return buf;
}

std::string Str(const json& j, const char* key) {
  auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The task of an active state "...instructing_Tk", else "".
std::string InstructedTask(const std::string& active) {
  size_t dot = active.rfind('.');
  std::string leaf = dot == std::string::npos ? active : active.substr(dot + 1);
  static const std::string kPrefix = "instructing_";
  if (leaf.compare(0, kPrefix.size(), kPrefix) != 0) return "";
  return leaf.substr(kPrefix.size());
}

}  // namespace

std::string Seconds(int64_t vtime_ns) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%lld.%03lld", static_cast<long long>(vtime_ns / 1'000'000'000),
                static_cast<long long>((vtime_ns % 1'000'000'000) / kMs));
  return buf;
}

Result<SimConfig> ParseSimConfig(const json& section) {
  SimConfig c;
  if (!section.is_object()) return InvalidArgument("sim.crusher: the config section must be a map");
  std::string cell_dir = Str(section, "cell_dir");
  std::string dir = "..";
  if (section.contains("config_dir")) {
    if (!section["config_dir"].is_string()) {
      return InvalidArgument("sim.crusher: config_dir must be a path (the config root, e.g. ..)");
    }
    dir = section["config_dir"].get<std::string>();
  }
  std::filesystem::path p = dir;
  if (p.is_relative() && !cell_dir.empty()) p = std::filesystem::path(cell_dir) / p;
  c.config_dir = p.lexically_normal().string();
  if (c.config_dir.size() > 1 && c.config_dir.back() == '/') c.config_dir.pop_back();
  if (section.contains("cell")) {
    if (!section["cell"].is_string() || section["cell"].get<std::string>().empty()) {
      return InvalidArgument("sim.crusher: cell must be a cell name, e.g. crusher");
    }
    c.cell = section["cell"].get<std::string>();
  }
  if (section.contains("seed")) {
    if (!section["seed"].is_number_unsigned() && !section["seed"].is_number_integer()) {
      return InvalidArgument("sim.crusher: seed must be a non-negative integer");
    }
    if (section["seed"].is_number_integer() && section["seed"].get<int64_t>() < 0) {
      return InvalidArgument("sim.crusher: seed must be a non-negative integer");
    }
    c.seed = section["seed"].get<uint64_t>();
  }
  if (section.contains("spread")) {
    if (!section["spread"].is_number()) {
      return InvalidArgument("sim.crusher: spread must be a number in [0, 0.9], e.g. 0.15");
    }
    c.spread = section["spread"].get<double>();
    if (!(c.spread >= 0.0 && c.spread <= 0.9)) {
      return InvalidArgument("sim.crusher: spread " + section["spread"].dump() +
                             " is outside [0, 0.9]");
    }
  }
  if (section.contains("posture_period")) {
    const json& v = section["posture_period"];
    const double sec = v.is_number() ? v.get<double>() : -1;
    if (!(sec >= 0 && sec <= 3600)) {
      return InvalidArgument(
          "sim.crusher: posture_period must be seconds in [0, 3600] (0 "
          "disables the human.posture samples), e.g. 1, got " +
          v.dump());
    }
    c.posture_period_ns = std::llround(sec * 1000.0) * kMs;
    if (sec > 0 && c.posture_period_ns == 0) {
      return InvalidArgument("sim.crusher: posture_period " + v.dump() +
                             " is below 1 ms (the world's resolution); use 0 to disable");
    }
  }
  if (section.contains("posture_noise_deg")) {
    const json& v = section["posture_noise_deg"];
    c.posture_noise_deg = v.is_number() ? v.get<double>() : -1;
    if (!(c.posture_noise_deg >= 0 && c.posture_noise_deg <= 45)) {
      return InvalidArgument(
          "sim.crusher: posture_noise_deg must be degrees in [0, 45], e.g. 3, "
          "got " +
          v.dump());
    }
  }
  if (section.contains("output")) {
    c.output = section["output"].is_string() ? section["output"].get<std::string>() : "";
    if (c.output != "stdout" && c.output != "stderr" && c.output != "none") {
      return InvalidArgument("sim.crusher: output must be stdout, stderr or none, got " +
                             section["output"].dump());
    }
  }
  for (const auto& [k, v] : section.items()) {
    (void)v;
    if (k != "config_dir" && k != "cell" && k != "seed" && k != "spread" && k != "output" &&
        k != "posture_period" && k != "posture_noise_deg" && k != "cell_dir") {
      return InvalidArgument("sim.crusher: unknown config field '" + k +
                             "' (known: config_dir, cell, seed, spread, output, posture_period, "
                             "posture_noise_deg)");
    }
  }
  return c;
}

double Factor(uint64_t seed, std::string_view task, std::string_view step, double spread) {
  std::string k(task);
  k += '#';
  k += step;
  const double u = hrc::sim::Uniform01(seed, k);  // [0, 1)
  return 1.0 + spread * (2.0 * u - 1.0);
}

int PostureAngle(uint64_t seed, std::string_view task, int64_t sample, std::string_view joint,
                 double profile_deg, double noise_deg) {
  std::string k(task);
  k += "#posture#" + std::to_string(sample) + "#";
  k += joint;
  const double u = hrc::sim::Uniform01(seed, k);  // [0, 1)
  const long long deg = std::llround(profile_deg + noise_deg * (2.0 * u - 1.0));
  const bool wrist = joint.substr(0, 6) == "wrist_";
  return static_cast<int>(std::clamp<long long>(deg, wrist ? 0 : -180, 180));
}

Sim::Sim(cell::Description cell, SimConfig config) : cell_(std::move(cell)), config_(std::move(config)) {
  ScheduleStart(0);
}

Result<int64_t> Sim::RobotStepNs(const std::string& task, size_t step) const {
  const cell::TaskSpec* t = cell_.FindTask(task);
  if (t == nullptr) return NotFound("no task '" + task + "' in cell " + cell_.name);
  if (!t->duration_robot_s) {
    return FailedPrecondition("task " + task + " has no robot duration (the robot cannot do it)");
  }
  size_t n = 0;
  for (const auto& s : t->subtasks) n += s.elementary.size();
  if (step >= n) {
    return NotFound("task " + task + " has " + std::to_string(n) + " elementary steps, not " +
                    std::to_string(step + 1));
  }
  const double f = Factor(config_.seed, task, std::to_string(step), config_.spread);
  return ScaledNs(*t->duration_robot_s / static_cast<double>(n), f);
}

Result<int64_t> Sim::HumanNs(const std::string& task) const {
  const cell::TaskSpec* t = cell_.FindTask(task);
  if (t == nullptr) return NotFound("no task '" + task + "' in cell " + cell_.name);
  if (!t->duration_human_s) return FailedPrecondition("task " + task + " has no human duration");
  return ScaledNs(*t->duration_human_s, Factor(config_.seed, task, "human", config_.spread));
}

Result<json> Sim::PostureArgs(const std::string& task, int64_t sample) const {
  const cell::TaskSpec* t = cell_.FindTask(task);
  if (t == nullptr) return NotFound("no task '" + task + "' in cell " + cell_.name);
  json args = {{"task", task}, {"sample", sample}};
  for (const char* joint : kJoints) {
    double profile = 0;
    if (auto a = t->posture.find(joint); a != t->posture.end()) {
      profile = a->second;
    } else if (const cell::WorkloadCalibration* w = cell_.HumanWorkload()) {
      if (auto r = w->rest_deg.find(joint); r != w->rest_deg.end()) profile = r->second;
    }
    args[joint] =
        PostureAngle(config_.seed, task, sample, joint, profile, config_.posture_noise_deg);
  }
  return args;
}

Result<size_t> Sim::FindStep(const std::string& task, const std::string& kind,
                             const std::string& object, const std::string& target) const {
  const cell::TaskSpec* t = cell_.FindTask(task);
  if (t == nullptr) return NotFound("no task '" + task + "' in cell " + cell_.name);
  size_t k = 0;
  std::string steps;
  for (const auto& s : t->subtasks) {
    for (const auto& e : s.elementary) {
      if (e.kind == kind && e.object == object && e.target == target) return k;
      steps += (steps.empty() ? "" : ", ") + e.kind + " " + e.object +
               (e.target.empty() ? "" : " -> " + e.target);
      ++k;
    }
  }
  return NotFound("task " + task + " has no elementary step " + kind + " " + object +
                  (target.empty() ? "" : " -> " + target) + " (its steps: " + steps + ")");
}

void Sim::ScheduleStart(int64_t t) {
  Act a;
  a.kind = Act::Kind::kPropose;
  a.event_type = "operator_command";
  a.payload = {{"name", kStartSignal}, {"args", json::object()}};
  a.note = "operator: start_signal";
  schedule_[Key{t, kRankStart, ""}] = std::move(a);
  awaiting_start_ = true;
}

void Sim::ScheduleHuman(const std::string& task, int64_t entered) {
  auto d = HumanNs(task);
  if (!d.ok()) return;
  Act a;
  a.kind = Act::Kind::kPropose;
  a.event_type = "human_signal";
  a.payload = {{"name", kTaskDone}, {"args", {{"task", task}}}};
  a.note = "worker: " + task + " done (took " + Seconds(*d) + " s)";
  schedule_[Key{entered + *d, kRankHuman, task}] = std::move(a);
}

void Sim::SchedulePostures(const std::string& task, int64_t entered, int64_t due,
                           const std::set<int64_t>& recorded) {
  const int64_t period = config_.posture_period_ns;
  if (period <= 0) return;
  for (int64_t k = 0; entered + k * period < due; ++k) {
    if (recorded.count(k)) continue;
    auto args = PostureArgs(task, k);
    if (!args.ok()) return;
    Act a;
    a.kind = Act::Kind::kPropose;
    a.event_type = "observation";
    a.payload = {{"name", kPostureName}, {"args", std::move(*args)}};
    char key[64];
    std::snprintf(key, sizeof key, "#%012lld", static_cast<long long>(k));
    schedule_[Key{entered + k * period, kRankPosture, task + key}] = std::move(a);
  }
}

std::vector<Act> Sim::Deliver(const json& record) {
  std::vector<Act> out;
  if (!record.is_object()) return out;
  const std::string kind = Str(record, "kind");
  const int64_t t = record.value("vtime", int64_t{0});
  if (kind == "idle") {
    if (finished_ || last_active_.empty()) return out;  // done, or nothing live seen yet
    // The worker is in instructing_Tk but its beginning was lost in a restart and no
    // allocation request told it since: begin it now rather than hang.
    bool began = false;
    for (const auto& a : last_active_) {
      std::string task = InstructedTask(a);
      if (task.empty() || instructed_.count(task)) continue;
      Act l;
      l.note = "the worker's " + task + " began before a restart that lost it; it counts from now";
      out.push_back(std::move(l));
      Begin(task, t, &out);
      began = true;
    }
    if (!began) {
      std::string act;
      for (const auto& a : last_active_) act += (act.empty() ? "" : ", ") + a;
      Act l;
      l.note = "the cell went idle at t=" + Seconds(t) +
               " s before the assembly finished (active: " + act + ")";
      l.error = true;
      out.push_back(std::move(l));
    }
    return out;
  }
  if (kind != "step") return out;
  std::vector<std::string> active;  // empty in a re-issue record (after a restart)
  if (auto act = record.find("active"); act != record.end() && act->is_array()) {
    for (const auto& a : *act) {
      if (a.is_string()) active.push_back(a.get<std::string>());
    }
  }
  if (!active.empty()) {
    last_active_ = active;
    DropEnded(active, t, &out);
  }
  if (active.size() == 1 && active[0] == "idle") {
    if (!awaiting_start_) {  // a new run (run.new): the old run's tasks are gone
      instructed_.clear();
      for (auto it = schedule_.begin(); it != schedule_.end();) {
        const int rank = std::get<1>(it->first);
        it = rank == kRankHuman || rank == kRankPosture ? schedule_.erase(it) : std::next(it);
      }
      finished_ = false;
      ScheduleStart(t);
    }
  } else if (!active.empty()) {
    awaiting_start_ = false;
  }
  // The worker begins Tk in the step whose taken transitions enter instructing_Tk.
  if (auto tk = record.find("taken"); tk != record.end() && tk->is_array()) {
    for (const auto& e : *tk) {
      std::string task = e.is_object() ? InstructedTask(Str(e, "to")) : "";
      if (!task.empty()) Begin(task, t, &out);
    }
  }
  if (auto q = record.find("requests"); q != record.end() && q->is_array()) {
    for (const auto& r : *q) {
      if (!r.is_object()) continue;
      issued_[Str(r, "id")] = t;
      if (Str(r, "action") == "allocation.allocate") {
        FromAllocationArgs(r.value("args", json()), t, &out);
      }
    }
  }
  if (record.value("finished", false) && !finished_) {
    finished_ = true;
    Act l;
    l.note = "the assembly finished at t=" + Seconds(t) + " s";
    out.push_back(std::move(l));
  }
  return out;
}

void Sim::DropEnded(const std::vector<std::string>& active, int64_t t, std::vector<Act>* out) {
  std::set<std::string> on;  // the tasks the model still has the worker on
  for (const auto& a : active) {
    std::string task = InstructedTask(a);
    if (!task.empty()) on.insert(task);
  }
  for (auto it = schedule_.begin(); it != schedule_.end();) {
    const int rank = std::get<1>(it->first);
    const std::string& key = std::get<2>(it->first);
    const std::string task = rank == kRankPosture ? key.substr(0, key.find('#'))
                             : rank == kRankHuman ? key
                                                  : "";
    if (task.empty() || on.count(task)) {
      ++it;
      continue;
    }
    if (rank == kRankHuman) {
      Act l;
      l.note =
          "worker: " + task + " was ended at t=" + Seconds(t) +
          " s by another signal; the simulated press due at t=" + Seconds(std::get<0>(it->first)) +
          " s is dropped";
      out->push_back(std::move(l));
    }
    it = schedule_.erase(it);
  }
}

void Sim::Begin(const std::string& task, int64_t t, std::vector<Act>* out) {
  if (!instructed_.insert(task).second) return;
  auto d = HumanNs(task);
  if (!d.ok()) {
    Act l;
    l.note = "the worker was given " + task + " at t=" + Seconds(t) +
             " s: " + d.status().message() + "; no task_done will come";
    l.error = true;
    out->push_back(std::move(l));
    return;
  }
  ScheduleHuman(task, t);
  SchedulePostures(task, t, t + *d, {});
  Act p;
  p.kind = Act::Kind::kPropose;
  p.event_type = "observation";
  p.payload = {{"name", kInstructedName},
               {"args", {{"task", task}, {"at_ns", t}, {"due_ns", t + *d}}}};
  const cell::TaskSpec* spec = cell_.FindTask(task);
  p.note = "worker starts " + task + " (" + (spec ? spec->name : "") +
           "), done at t=" + Seconds(t + *d) + " s";
  out->push_back(std::move(p));
}

void Sim::FromAllocationArgs(const json& args, int64_t t, std::vector<Act>* out) {
  if (!args.is_object() || !args.contains("status") || !args["status"].is_object() ||
      !args.contains("started") || !args["started"].is_object()) {
    return;
  }
  const json& started = args["started"];
  for (const auto& [key, v] : args["status"].items()) {
    static const std::string kStatus = "status_";
    if (v != "human" || key.compare(0, kStatus.size(), kStatus) != 0) continue;
    const std::string task = key.substr(kStatus.size());
    if (instructed_.count(task)) continue;
    auto at = started.find("started_" + task);
    if (at == started.end() || !at->is_number_integer()) continue;
    const int64_t ms = at->get<int64_t>();
    const int64_t begun = t / kMs == ms ? t : ms * kMs;  // started is the ms floor of the entry
    if (begun != t) {
      Act l;
      l.note = "the worker's " + task + " began at t=" + Seconds(begun) +
               " s, before a restart that lost its crusher.instructed (from an allocation "
               "request)";
      out->push_back(std::move(l));
    }
    Begin(task, begun, out);
  }
}

void Sim::Start(uint64_t seq, uint32_t index, std::string_view action, const json& args,
                int64_t now) {
  const std::string id = IdString(seq, index);
  int64_t base = now;
  if (auto it = issued_.find(id); it != issued_.end()) {
    base = it->second;
    issued_.erase(it);
  }
  Act a;
  a.seq = seq;
  a.index = index;
  const std::string task = Str(args, "task");
  static const std::string kMotion = "motion.";
  std::string why;
  int64_t d = 0;
  std::string step_name;
  if (action.substr(0, kMotion.size()) != kMotion) {
    why = "sim.crusher answers motion.* only, not " + std::string(action);
  } else {
    const std::string kind(action.substr(kMotion.size()));
    auto k = FindStep(task, kind, Str(args, "object"), Str(args, "target"));
    if (!k.ok()) {
      why = k.status().message();
    } else {
      auto ns = RobotStepNs(task, *k);
      if (!ns.ok()) {
        why = ns.status().message();
      } else {
        d = *ns;
        step_name = "s" + std::to_string(*k) + "_" + kind;
      }
    }
  }
  if (!why.empty()) {
    why = "sim.crusher: request " + id + " " + std::string(action) + " " + args.dump() + ": " + why;
    a.kind = Act::Kind::kFail;
    a.payload = {{"error", why}};
    a.note = why;
    a.error = true;
    schedule_[Key{base + kFailAfterNs, kRankRequest, RequestKey(seq, index)}] = std::move(a);
    return;
  }
  a.kind = Act::Kind::kComplete;
  a.payload = {{"task", task}, {"step", step_name}, {"duration_ms", d / kMs}};
  a.note = "panda: " + task + " " + step_name + " " + Str(args, "object") + " done (" + Seconds(d) +
           " s)";
  schedule_[Key{base + d, kRankRequest, RequestKey(seq, index)}] = std::move(a);
}

void Sim::Cancel(uint64_t seq, uint32_t index) {
  const std::string key = RequestKey(seq, index);
  for (auto it = schedule_.begin(); it != schedule_.end(); ++it) {
    if (std::get<1>(it->first) == kRankRequest && std::get<2>(it->first) == key) {
      schedule_.erase(it);
      return;
    }
  }
}

std::optional<int64_t> Sim::NextTime() const {
  if (schedule_.empty()) return std::nullopt;
  return std::get<0>(schedule_.begin()->first);
}

std::vector<Act> Sim::TakeDue(int64_t t) {
  std::vector<Act> out;
  while (!schedule_.empty() && std::get<0>(schedule_.begin()->first) <= t) {
    out.push_back(std::move(schedule_.begin()->second));
    schedule_.erase(schedule_.begin());
  }
  return out;
}

void Sim::Resume(int64_t last_vtime, const json& own_events) {
  schedule_.clear();
  issued_.clear();
  instructed_.clear();
  last_active_.clear();
  finished_ = false;
  awaiting_start_ = false;
  bool started = false;
  std::map<std::string, int64_t> begun;  // task -> vtime the worker began it
  std::set<std::string> done;
  std::map<std::string, std::set<int64_t>> sampled;  // task -> recorded posture samples
  if (own_events.is_array()) {
    for (const auto& e : own_events) {
      if (!e.is_object()) continue;
      const std::string type = Str(e, "type");
      const std::string name = Str(e, "name");
      const json args = e.contains("args") && e["args"].is_object() ? e["args"] : json::object();
      if (type == "operator_command" && name == kStartSignal) {
        started = true;
      } else if (type == "observation" && name == kInstructedName) {
        const std::string task = Str(args, "task");
        if (!task.empty()) begun[task] = args.value("at_ns", e.value("vtime", int64_t{0}));
      } else if (type == "human_signal" && name == kTaskDone) {
        done.insert(Str(args, "task"));
      } else if (type == "observation" && name == kPostureName) {
        if (args.contains("sample") && args["sample"].is_number_integer()) {
          sampled[Str(args, "task")].insert(args["sample"].get<int64_t>());
        }
      }
    }
  }
  if (!started) ScheduleStart(std::max<int64_t>(0, last_vtime));
  for (const auto& [task, at] : begun) {
    instructed_.insert(task);
    if (done.count(task)) continue;
    ScheduleHuman(task, at);
    if (auto d = HumanNs(task); d.ok()) SchedulePostures(task, at, at + *d, sampled[task]);
  }
}

}  // namespace hrc::crusher
