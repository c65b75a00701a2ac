// daemon/model/explore.cc — explicit, bounded breadth-first exploration of a model's
// reachable states (tests and `hrcctl model --explore`). Request and timer ids are
// renumbered so two states that differ only in ids are one abstract state; deadlines and
// timer times are zeroed (virtual time is not part of the abstraction). Every input is fed
// at vtime 0, so the atom `now` is 0 throughout and a descriptor set from it stays 0: the
// search stays finite (and is bounded by max_states in any case).
#include <algorithm>
#include <deque>
#include <set>
#include <string>
#include <unordered_map>

#include "daemon/model/compiled.h"

namespace hrc::model {
namespace {

void Normalise(State* s) {
  std::sort(s->pending.begin(), s->pending.end(),
            [](const Pending& a, const Pending& b) { return a.id < b.id; });
  for (size_t i = 0; i < s->pending.size(); ++i) {
    s->pending[i].id = RequestId{0, static_cast<uint32_t>(i)};
    s->pending[i].deadline_vtime_ns = 0;
  }
  std::sort(s->timers.begin(), s->timers.end(),
            [](const ArmedTimer& a, const ArmedTimer& b) { return a.id < b.id; });
  for (size_t i = 0; i < s->timers.size(); ++i) {
    s->timers[i].id = RequestId{0, static_cast<uint32_t>(1000 + i)};
    s->timers[i].fire_at_vtime_ns = 0;
  }
}

// Every combination of values of `defs`, as JSON objects (capped); an optional field is
// also left out.
std::vector<nlohmann::json> FieldCombos(const Model& m, const std::vector<FieldDef>& defs) {
  std::vector<nlohmann::json> out{nlohmann::json::object()};
  for (const FieldDef& f : defs) {
    std::vector<nlohmann::json> next;
    if (f.optional) next = out;
    for (int64_t v = f.type.min; v <= f.type.max; ++v) {
      for (const auto& base : out) {
        nlohmann::json j = base;
        j[f.name] = ValueJson(m, f.type, static_cast<int32_t>(v));
        next.push_back(std::move(j));
        if (next.size() > 4096) return next;
      }
    }
    out = std::move(next);
  }
  return out;
}

}  // namespace

ExploreReport Explore(const Model& m, size_t max_states) {
  ExploreReport rep;
  std::unordered_map<std::string, size_t> index;  // lookup only
  std::vector<State> states;
  std::vector<std::vector<size_t>> preds;
  std::set<std::vector<uint64_t>> configs;
  std::set<std::pair<std::vector<uint64_t>, std::vector<int32_t>>> configs_desc;

  State s0 = InitialState(m);
  Input start;
  start.kind = InputKind::kStart;
  start.seq = 1;
  StepResult r;
  StepInPlace(m, &s0, start, &r);
  Normalise(&s0);
  index[EncodeState(m, s0)] = 0;
  states.push_back(s0);
  preds.emplace_back();

  std::vector<std::pair<InputKind, const EventDef*>> externals;
  for (const auto& e : m.events) {
    if (e.kind == EventKind::kExternal) externals.emplace_back(e.input_kind, &e);
  }
  std::set<std::pair<size_t, size_t>> edges;
  rep.complete = true;
  for (size_t cur = 0; cur < states.size(); ++cur) {
    const State base = states[cur];
    configs.insert(base.active);
    configs_desc.insert({base.active, base.values});
    if (base.finished) {
      ++rep.finals;
      continue;
    }
    std::vector<Input> inputs;
    for (const Pending& p : base.pending) {
      const Invoke& iv = m.invokes[p.invoke];
      for (auto& f : FieldCombos(m, m.events[iv.event].fields)) {
        Input in;
        in.kind = InputKind::kActionResult;
        in.request_id = p.id;
        in.outcome = Outcome::kOk;
        in.fields = std::move(f);
        inputs.push_back(std::move(in));
      }
      for (Outcome o : {Outcome::kFailure, Outcome::kTimeout}) {
        Input in;
        in.kind = InputKind::kActionResult;
        in.request_id = p.id;
        in.outcome = o;
        inputs.push_back(std::move(in));
      }
    }
    for (const ArmedTimer& t : base.timers) {
      Input in;
      in.kind = InputKind::kTimer;
      in.request_id = t.id;
      inputs.push_back(std::move(in));
    }
    for (auto& [kind, ev] : externals) {
      for (auto& f : FieldCombos(m, ev->fields)) {
        Input in;
        in.kind = kind;
        in.name = ev->name;
        in.fields = std::move(f);
        inputs.push_back(std::move(in));
      }
    }
    for (Input& in : inputs) {
      in.seq = 1;
      in.vtime_ns = 0;  // now == 0 (see the top of this file)
      State s = base;
      StepInPlace(m, &s, in, &r);
      if (r.ignored) continue;
      Normalise(&s);
      std::string key = EncodeState(m, s);
      auto it = index.find(key);
      size_t to;
      if (it == index.end()) {
        if (states.size() >= max_states) {
          rep.complete = false;
          continue;
        }
        to = states.size();
        index.emplace(std::move(key), to);
        states.push_back(std::move(s));
        preds.emplace_back();
      } else {
        to = it->second;
      }
      if (edges.insert({cur, to}).second) preds[to].push_back(cur);
    }
  }
  rep.states = states.size();
  rep.edges = edges.size();
  rep.configurations = configs.size();
  rep.configurations_with_descriptors = configs_desc.size();
  // Backward reachability from the final states.
  std::vector<char> can(states.size(), 0);
  std::deque<size_t> work;
  for (size_t i = 0; i < states.size(); ++i) {
    if (states[i].finished) {
      can[i] = 1;
      work.push_back(i);
    }
  }
  while (!work.empty()) {
    size_t i = work.front();
    work.pop_front();
    for (size_t p : preds[i]) {
      if (!can[p]) {
        can[p] = 1;
        work.push_back(p);
      }
    }
  }
  for (size_t i = 0; i < states.size() && rep.dead_ends.size() < 10; ++i) {
    if (!can[i]) {
      std::string d;
      for (const auto& n : ActiveStates(m, states[i])) d += (d.empty() ? "" : ",") + n;
      rep.dead_ends.push_back(d + " " + StateToJson(m, states[i])["descriptors"].dump());
    }
  }
  return rep;
}

}  // namespace hrc::model
