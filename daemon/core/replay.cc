// daemon/core/replay.cc — Fold() and Replay(): see replay.h.
#include "daemon/core/replay.h"

#include <algorithm>
#include <cstdint>

#include "store/scan.h"

namespace hrc::core {

model::Input ToModelInput(const InputEvent& e, uint64_t seq) {
  model::Input in;
  in.seq = seq;
  in.vtime_ns = e.vtime;
  in.name = e.name;
  switch (e.type) {
    case rt::kActionResult:
      in.kind = model::InputKind::kActionResult;
      in.request_id = {e.request.seq, e.request.index};
      in.outcome = e.outcome == "ok"        ? model::Outcome::kOk
                   : e.outcome == "timeout" ? model::Outcome::kTimeout
                                            : model::Outcome::kFailure;
      in.fields = e.result;
      break;
    case rt::kTimerFired:
      in.kind = model::InputKind::kTimer;
      in.request_id = {e.request.seq, e.request.index};
      in.fields = nlohmann::json::object();
      break;
    case rt::kHumanSignal:
      in.kind = model::InputKind::kHumanSignal;
      in.fields = e.args;
      break;
    case rt::kObservation:
      in.kind = model::InputKind::kObservation;
      in.fields = e.args;
      break;
    default:
      in.kind = model::InputKind::kOperator;
      in.fields = e.args;
      break;
  }
  return in;
}

model::Input StartInput(uint64_t seq, int64_t vtime) {
  model::Input in;
  in.kind = model::InputKind::kStart;
  in.seq = seq;
  in.vtime_ns = vtime;
  in.fields = nlohmann::json::object();
  return in;
}

StepRecord Fold(const model::Model& m, model::State* state, const model::Input& input,
                model::StepResult* scratch) {
  scratch->Clear();
  model::StepInPlace(m, state, input, scratch);
  StepRecord s;
  s.input_seq = input.seq;
  s.vtime = input.vtime_ns;
  s.body = model::StepResultToJson(m, *scratch);
  s.state_hash = model::StateHash(m, *state);
  s.active = model::ActiveStates(m, *state);
  return s;
}

nlohmann::json StateJson(const model::Model& m, const model::State& s, uint64_t seq) {
  return {{"seq", seq}, {"hash", model::StateHash(m, s)}, {"state", model::StateToJson(m, s)}};
}

namespace {

std::map<std::string, PureRerun>& Registry() {
  static std::map<std::string, PureRerun> r;  // function-local: safe from static initialisers
  return r;
}

// A request of a re-runnable action, as its step record issued it.
struct Issued {
  std::string action;
  nlohmann::json args;
  std::string plugin;  // the Rerunner's plugin for it ("" = a PureRerun hook's only)
  int64_t deadline = INT64_MAX;
  int64_t vtime = 0;
};

// RFC 6901: '~' -> "~0", '/' -> "~1".
std::string PointerToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::optional<JsonDifference> Walk(const nlohmann::json& a, const nlohmann::json& b,
                                   const std::string& path) {
  if (a.is_object() && b.is_object()) {
    auto ia = a.begin(), ib = b.begin();  // both in key order (std::map)
    while (ia != a.end() || ib != b.end()) {
      if (ib == b.end() || (ia != a.end() && ia.key() < ib.key())) {
        return JsonDifference{path + "/" + PointerToken(ia.key()), *ia, nullptr, true, false};
      }
      if (ia == a.end() || ib.key() < ia.key()) {
        return JsonDifference{path + "/" + PointerToken(ib.key()), nullptr, *ib, false, true};
      }
      if (auto d = Walk(*ia, *ib, path + "/" + PointerToken(ia.key()))) return d;
      ++ia;
      ++ib;
    }
    return std::nullopt;
  }
  if (a.is_array() && b.is_array()) {
    const size_t n = std::min(a.size(), b.size());
    for (size_t i = 0; i < n; ++i) {
      if (auto d = Walk(a[i], b[i], path + "/" + std::to_string(i))) return d;
    }
    if (a.size() > n)
      return JsonDifference{path + "/" + std::to_string(n), a[n], nullptr, true, false};
    if (b.size() > n)
      return JsonDifference{path + "/" + std::to_string(n), nullptr, b[n], false, true};
    return std::nullopt;
  }
  // Leaves, or a type change: equal only with the same type and canonical encoding.
  if (a.type() == b.type() && a.dump() == b.dump()) return std::nullopt;
  return JsonDifference{path, a, b, true, true};
}

std::string Shown(const nlohmann::json& v, bool present) {
  return present ? v.dump() : std::string("(absent)");
}

}  // namespace

std::optional<JsonDifference> FirstJsonDifference(const nlohmann::json& recorded,
                                                  const nlohmann::json& rerun) {
  return Walk(recorded, rerun, "");
}

void RegisterPureRerun(const std::string& action, PureRerun hook) {
  Registry()[action] = std::move(hook);
}

std::map<std::string, PureRerun> RegisteredPureReruns() { return Registry(); }

Result<ReplayReport> Replay(const NextRecord& next, const ReplayOptions& options) {
  ReplayReport rep;
  std::shared_ptr<const model::Model> what_if;
  if (!options.model_file.empty()) {
    auto m = model::LoadModelFile(options.model_file);
    if (!m.ok()) return m.status().Prefixed("--model " + options.model_file);
    what_if = *m;
  }
  std::shared_ptr<const model::Model> m;
  model::State state;
  model::StepResult scratch;
  std::optional<nlohmann::json> expected;  // the step record the last input must produce
  std::string expected_bytes;              // its canonical encoding
  uint64_t expected_for = 0;
  // The state before the last folded input, kept as a value: its JSON is built only
  // when a divergence is reported (building it per input cost most of replay's time).
  model::State state_before;
  uint64_t state_before_seq = 0;
  uint64_t state_seq = 0;
  auto before_json = [&] { return StateJson(*m, state_before, state_before_seq); };
  // Models already loaded, by recorded text: a log of many runs loads each model once.
  std::map<std::string, std::shared_ptr<const model::Model>> loaded;
  std::map<std::string, Issued> issued;  // request id "seq.index" -> action, args

  store::Record r;
  while (true) {
    auto more = next(&r);
    if (!more.ok()) return more.status();
    if (!*more) break;
    ++rep.records;
    rep.last_seq = r.seq;
    if (options.until && r.seq > *options.until) break;
    // Fast path: a step record byte-equal to the canonical encoding of the recomputed
    // one matches without being parsed (the core writes exactly Encode(ToJson(step))).
    // Anything else, a what-if model included, is compared field by field below.
    if (r.type == rt::kStep && expected && !what_if && r.payload == expected_bytes) {
      ++rep.steps_checked;
      expected.reset();
      state_seq = r.seq;
      if (options.until && r.seq == *options.until) break;
      continue;
    }
    auto payload = Decode(r.payload, r.type, r.seq);
    if (!payload.ok()) return payload.status();
    const RecordClass cls = ClassOf(r.type);

    if (expected && r.type != rt::kStep) {
      Divergence d;
      d.seq = r.seq;
      d.field = "(missing step)";
      d.recorded = CanonicalForDump(r.type, *payload);
      d.recomputed = *expected;
      d.state_before = before_json();
      d.message = "seq " + std::to_string(r.seq) + ": expected the step record of input " +
                  std::to_string(expected_for) + ", found a " + std::string(TypeName(r.type)) +
                  " record";
      rep.divergence = d;
      break;
    }

    if (r.type == rt::kRunStart || cls == RecordClass::kInput) {
      model::Input in;
      if (r.type == rt::kRunStart) {
        auto rs = RunStartFromJson(*payload, r.seq);
        if (!rs.ok()) return rs.status();
        ++rep.runs;
        if (what_if) {
          m = what_if;
        } else {
          const std::string key = rs->model_text + '\0' + rs->tasks_text;
          auto cached = loaded.find(key);
          if (cached != loaded.end()) {
            m = cached->second;
          } else {
            // Logs from before tasks_text was recorded resolve a tasks_file against
            // the current directory.
            auto lm = model::LoadModelText(
                rs->model_text, "run_start@" + std::to_string(r.seq), "",
                rs->tasks_text.empty() ? std::nullopt : std::optional<std::string>(rs->tasks_text));
            if (!lm.ok())
              return lm.status().Prefixed("seq " + std::to_string(r.seq) +
                                          ": the recorded model does not load");
            m = *lm;
            loaded.emplace(key, m);
          }
        }
        state = model::InitialState(*m);
        in = StartInput(r.seq, rs->vtime);
        issued.clear();  // a new run cancels every request of the last one
        if (options.rerunner) {
          Status st = options.rerunner->BeginRun(*rs, r.seq);
          if (!st.ok()) return st;
        }
      } else {
        if (m == nullptr) {
          return InvalidArgument("seq " + std::to_string(r.seq) + ": " +
                                 std::string(TypeName(r.type)) + " before any run_start");
        }
        auto e = InputFromJson(r.type, *payload, r.seq);
        if (!e.ok()) return e.status();
        if (r.type == rt::kActionResult) {
          auto is = issued.find(e->request.ToString());
          if (is != issued.end()) {
            const Issued req = std::move(is->second);
            issued.erase(is);
            // Through the plugin: a timeout is the core's, not an answer to compare, and an
            // answer the core made (a failed dispatch, source "core") is not the plugin's.
            if (!req.plugin.empty() && e->outcome != "timeout" && e->source == req.plugin) {
              RerunRequest q{e->request.ToString(), req.action, req.args, req.deadline, req.vtime};
              auto ans = options.rerunner->Rerun(req.plugin, q);
              RerunCheck c;
              c.seq = r.seq;
              c.request = q.id;
              c.action = req.action;
              c.plugin = req.plugin;
              const std::string where = "seq " + std::to_string(r.seq) + " (request " + q.id + " " +
                                        req.action + ", " + req.plugin + ")";
              if (!ans.ok()) {
                c.same = false;
                c.difference.recorded = {{"outcome", e->outcome}, {"result", e->result}};
                c.difference.rerun_present = false;
                c.message = where + ": no answer from the re-run: " + ans.status().message();
              } else {
                const nlohmann::json rec = {{"outcome", e->outcome}, {"result", e->result}};
                const nlohmann::json now = {{"outcome", ans->outcome}, {"result", ans->result}};
                if (auto d = FirstJsonDifference(rec, now)) {
                  c.same = false;
                  c.difference = *d;
                  c.message = where + ": differs at " + d->path + ": recorded " +
                              Shown(d->recorded, d->recorded_present) + ", re-run " +
                              Shown(d->rerun, d->rerun_present);
                }
              }
              ++rep.reruns_checked;
              if (!c.same) ++rep.rerun_differences;
              rep.reruns.push_back(std::move(c));
            }
            auto hook = options.pure_reruns.find(req.action);
            std::optional<nlohmann::json> again;
            if (e->outcome == "ok" && hook != options.pure_reruns.end() && hook->second)
              again = hook->second(req.action, req.args, e->result);
            if (again) {
              ++rep.reruns_checked;
              std::string diff = FirstDifference(e->result, *again);
              if (!diff.empty()) {
                Divergence d;
                d.seq = r.seq;
                bool whole = diff.front() == '(';
                d.field = whole ? "result" : "result." + diff;
                d.recorded = whole ? e->result : e->result.value(diff, nlohmann::json());
                d.recomputed = whole ? *again : again->value(diff, nlohmann::json());
                d.state_before = StateJson(*m, state, state_seq);
                d.message = "seq " + std::to_string(r.seq) + " (action_result of request " +
                            e->request.ToString() + ", " + req.action +
                            "): the recorded result differs from the plugin's re-run in '" +
                            (whole ? std::string("result") : diff) + "'";
                rep.divergence = d;
                break;
              }
            }
          }
        }
        in = ToModelInput(*e, r.seq);
      }
      state_before = state;
      state_before_seq = state_seq;
      StepRecord s = Fold(*m, &state, in, &scratch);
      state_seq = r.seq;
      ++rep.inputs;
      expected = ToJson(s);
      if (!what_if) expected_bytes = Encode(*expected);
      expected_for = r.seq;
      if ((!options.pure_reruns.empty() || options.rerunner) && expected->contains("requests")) {
        for (const auto& q : (*expected)["requests"]) {
          if (!q.is_object() || !q.contains("id") || !q["id"].is_string()) continue;
          std::string action = q.value("action", std::string());
          std::optional<std::string> plugin;
          if (options.rerunner) plugin = options.rerunner->PluginFor(action);
          if (!plugin && !options.pure_reruns.count(action)) continue;
          const nlohmann::json& dl =
              q.contains("deadline_vtime_ns") ? q["deadline_vtime_ns"] : nlohmann::json();
          issued[q["id"].get<std::string>()] = {
              action, q.value("args", nlohmann::json()), plugin.value_or(""),
              dl.is_number_integer() ? dl.get<int64_t>() : INT64_MAX, s.vtime};
        }
        for (const auto& c : expected->value("requests_cancelled", nlohmann::json::array()))
          if (c.is_string()) issued.erase(c.get<std::string>());
      }
      rep.state_hash = s.state_hash;
    } else if (r.type == rt::kStep) {
      if (!expected) {
        Divergence d;
        d.seq = r.seq;
        d.field = "(unexpected step)";
        d.recorded = *payload;
        d.state_before = m ? StateJson(*m, state, state_seq) : nlohmann::json();
        d.message = "seq " + std::to_string(r.seq) + ": a step record that follows no input";
        rep.divergence = d;
        break;
      }
      // Under a what-if model every state hash differs (the canonical state
      // encodes the model's hash), so compare behaviour: every field but it.
      std::string diff;
      if (what_if) {
        nlohmann::json a = *payload, b = *expected;
        a.erase("state_hash");
        b.erase("state_hash");
        diff = FirstDifference(a, b);
      } else {
        diff = FirstDifference(*payload, *expected);
      }
      ++rep.steps_checked;
      if (!diff.empty()) {
        Divergence d;
        d.seq = r.seq;
        d.field = diff;
        bool whole = diff.front() == '(';
        d.recorded = whole ? *payload : payload->value(diff, nlohmann::json());
        d.recomputed = whole ? *expected : expected->value(diff, nlohmann::json());
        d.state_before = before_json();
        d.message = "seq " + std::to_string(r.seq) + " (step of input " +
                    std::to_string(expected_for) + "): field '" + diff + "' differs";
        rep.divergence = d;
        expected.reset();
        break;
      }
      expected.reset();
      state_seq = r.seq;
    }
    if (options.until && r.seq == *options.until) break;
  }
  if (m) {
    rep.state = StateJson(*m, state, state_seq);
    rep.state_hash = model::StateHash(*m, state);
  }
  return rep;
}

Result<ReplayReport> ReplayDir(const std::string& dir, const ReplayOptions& options) {
  store::Options so;
  so.dir = dir;
  auto log = store::OpenReadOnly(so);
  if (!log.ok()) return log.status();
  return Replay([&](store::Record* r) { return log->Next(r); }, options);
}

}  // namespace hrc::core
