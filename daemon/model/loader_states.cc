// daemon/model/loader_states.cc — the loader's state tree (pre-order indices, initial states,
// name resolution, transition domains) and the transitions of each state (events, guards,
// targets). Errors: docs/task-models.md.
#include <set>
#include <string>
#include <vector>

#include "daemon/model/loader_internal.h"

namespace hrc::model {

void Loader::BuildStates(const YNode& list, int32_t parent, const std::string prefix, int depth) {
  if (depth > 16) {
    Error(list, "states nested deeper than 16 levels");
    return;
  }
  if (!list.is_seq()) {
    Error(list, "states: is a list of {id: ...}");
    return;
  }
  std::set<std::string> seen;
  for (const YNode& sn : list.seq) {
    if (!sn.is_map()) {
      Error(sn, "a state is a mapping {id: NAME, ...}");
      continue;
    }
    CheckKeys(sn,
              {"id", "kind", "final", "parallel", "initial", "states", "regions", "entry", "exit",
               "transitions", "during", "doc"},
              "state");
    std::string id = Str(sn.Find("id"));
    if (!IsIdent(id)) {
      Error(sn, "a state needs id: NAME (letters, digits, _); got '" + id + "'");
      continue;
    }
    if (!seen.insert(id).second) {
      Error(*sn.Find("id"), "duplicate state id '" + id + "' in " +
                                (prefix.empty() ? std::string("the top level") : prefix) +
                                "; rename one of them");
      continue;
    }
    StateDef s;
    s.local = id;
    s.id = prefix.empty() ? id : prefix + "." + id;
    s.parent = parent;
    s.line = sn.line;
    s.col = sn.col;
    s.doc = Str(sn.Find("doc"));
    const YNode* kids = sn.Find("states");
    const YNode* regions = sn.Find("regions");
    bool is_final = Str(sn.Find("final")) == "true";
    bool is_parallel = Str(sn.Find("parallel")) == "true" || regions;
    if (is_final && (kids || regions)) {
      Error(sn, "final state '" + id + "' cannot have states: or regions:");
    }
    if (kids && regions) Error(sn, "state '" + id + "' has both states: and regions:; pick one");
    s.kind = is_final      ? SKind::kFinal
             : is_parallel ? SKind::kParallel
             : kids        ? SKind::kCompound
                           : SKind::kAtomic;
    if (const YNode* k = sn.Find("kind")) {
      if (k->scalar == "static")
        s.klass = SClass::kStatic;
      else if (k->scalar == "dynamic")
        s.klass = SClass::kDynamic;
      else
        Error(*k, "kind must be static or dynamic (paper 000 §II-B)");
    }
    if (sn.Find("parallel") && !regions) {
      Error(sn, "parallel state '" + id + "' needs regions: [{id, initial, states}]");
    }
    int32_t idx = static_cast<int32_t>(m_->states.size());
    if (m_->state_by_id.count(s.id)) {
      Error(sn, "duplicate state path '" + s.id + "'");
    }
    m_->state_by_id[s.id] = idx;
    m_->states.push_back(s);
    state_nodes_.push_back(&sn);
    m_->states[parent].children.push_back(idx);
    if (kids) BuildStates(*kids, idx, m_->states[idx].id, depth + 1);
    if (regions) {
      if (!regions->is_seq() || regions->seq.size() < 1) {
        Error(*regions, "regions: is a list of compound states {id, initial, states}");
      } else {
        // Regions are compound children flagged as regions.
        std::set<std::string> rseen;
        for (const YNode& rn : regions->seq) {
          std::string rid = Str(rn.Find("id"));
          if (!IsIdent(rid) || !rn.Find("states")) {
            Error(rn, "a region needs id: NAME and states: [...]");
            continue;
          }
          if (!rseen.insert(rid).second) {
            Error(rn, "duplicate region id '" + rid + "'");
            continue;
          }
          CheckKeys(rn, {"id", "initial", "states", "transitions", "entry", "exit", "doc"},
                    "region");
          StateDef r;
          r.local = rid;
          r.id = m_->states[idx].id + "." + rid;
          r.parent = idx;
          r.kind = SKind::kCompound;
          r.region = true;
          r.line = rn.line;
          r.col = rn.col;
          int32_t ri = static_cast<int32_t>(m_->states.size());
          m_->state_by_id[r.id] = ri;
          m_->states.push_back(r);
          state_nodes_.push_back(&rn);
          m_->states[idx].children.push_back(ri);
          BuildStates(*rn.Find("states"), ri, r.id, depth + 1);
          m_->states[ri].end = static_cast<int32_t>(m_->states.size());
        }
      }
    }
    m_->states[idx].end = static_cast<int32_t>(m_->states.size());
  }
}

void Loader::ResolveInitials() {
  for (size_t i = 0; i < m_->states.size(); ++i) {
    StateDef& s = m_->states[i];
    if (s.kind != SKind::kCompound) continue;
    const YNode& sn = *state_nodes_[i];
    const YNode* init = sn.Find("initial");
    if (s.children.empty()) {
      Error(s.line, s.col, "compound state '" + s.id + "' has no child states");
      continue;
    }
    if (!init) {
      s.initial = s.children[0];
      continue;
    }
    for (int32_t c : s.children) {
      if (m_->states[c].local == init->scalar) s.initial = c;
    }
    if (s.initial < 0) {
      Error(*init, "initial: '" + init->scalar + "' is not a child of '" +
                       (i == 0 ? std::string("the top level") : s.id) +
                       "'; name one of its states");
    }
  }
}

int32_t Loader::ResolveState(const YNode& at, const std::string& name, int32_t from) {
  if (name.find('.') != std::string::npos) {
    auto it = m_->state_by_id.find(name);
    if (it != m_->state_by_id.end()) return it->second;
    Error(at, "unknown state '" + name + "'; use a state id or a dotted path from the top");
    return -1;
  }
  // Lexical scoping: the children of the source, then of each ancestor (siblings first);
  // failing that, a state anywhere whose id is unique.
  for (int32_t scope = from; scope >= 0; scope = m_->states[scope].parent) {
    for (int32_t c : m_->states[scope].children) {
      if (m_->states[c].local == name) return c;
    }
  }
  for (int32_t scope = 0; scope == 0; scope = -1) {
    std::vector<int32_t> found;
    for (int32_t k = scope; k < m_->states[scope].end; ++k) {
      if (m_->states[k].local == name) found.push_back(k);
    }
    if (found.size() == 1) return found[0];
    if (found.size() > 1) {
      std::string list;
      for (size_t f = 0; f < found.size() && f < 4; ++f) {
        list += (list.empty() ? "" : ", ") + m_->states[found[f]].id;
      }
      if (found.size() > 4) list += ", ...";
      Error(at,
            "state name '" + name + "' is ambiguous here (" + list + "); write its dotted path");
      return -1;
    }
  }
  Error(at, "unknown state '" + name + "'; declare it or fix the name");
  return -1;
}

int32_t Loader::TransDomain(int32_t source, int32_t target) {
  // Least common compound ancestor (proper ancestor of both; a self-transition exits and
  // re-enters its source). The root (0) is compound.
  for (int32_t a = m_->states[source].parent; a >= 0; a = m_->states[a].parent) {
    if (IsAncestor(a, target) && m_->states[a].kind != SKind::kParallel) return a;
  }
  return 0;
}

int32_t Loader::ResolveEvent(const YNode& at, const std::string& name, int32_t source) {
  if (name == "done") {
    if (m_->states[source].done_event < 0) {
      Error(at, "on: done needs a compound or parallel state (it is its completion)");
      return -1;
    }
    return m_->states[source].done_event;
  }
  if (name.rfind("done.state.", 0) == 0) {
    int32_t s = ResolveState(at, name.substr(11), source);
    if (s < 0) return -1;
    if (m_->states[s].done_event < 0) {
      Error(at, "'" + name + "': that state is atomic and has no done event");
      return -1;
    }
    return m_->states[s].done_event;
  }
  auto it = m_->event_by_name.find(name);
  if (it == m_->event_by_name.end() || m_->events[it->second].kind == EventKind::kFailure) {
    Error(at, "unknown input '" + name +
                  "'; declare it under inputs:, or invoke an action of that name, or use "
                  "done / done.state.ID");
    return -1;
  }
  return it->second;
}

void Loader::CompileState(int32_t si) {
  const YNode& sn = *state_nodes_[si];
  StateDef* s = &m_->states[si];
  if (const YNode* d = sn.Find("during")) {
    if (!d->is_seq()) {
      Error(*d, "during: is a list of bool descriptors true while the state is active");
    } else {
      for (const YNode& n : d->seq) {
        auto it = desc_by_name_.find(n.scalar);
        if (it == desc_by_name_.end() || m_->descriptors[it->second].type.t != VType::kBool) {
          Error(n, "during: '" + n.scalar + "' must be a declared bool descriptor");
          continue;
        }
        s->during.push_back(it->second);
      }
    }
  }
  if (const YNode* e = sn.Find("entry")) {
    std::vector<Op> ops;
    CompileOps(*e, -1, si, &ops);
    m_->states[si].entry = std::move(ops);
  }
  if (const YNode* e = sn.Find("exit")) {
    std::vector<Op> ops;
    CompileOps(*e, -1, m_->states[si].parent, &ops);
    m_->states[si].exit = std::move(ops);
  }
  const YNode* ts = sn.Find("transitions");
  if (!ts) return;
  if (!ts->is_seq()) {
    Error(*ts, "transitions: is a list of {on|after, guard, target, do}");
    return;
  }
  if (m_->states[si].kind == SKind::kFinal && !ts->seq.empty()) {
    Error(*ts, "a final state has no transitions; move them to its parent");
    return;
  }
  for (const YNode& tn : ts->seq) {
    if (!tn.is_map()) {
      Error(tn, "a transition is a mapping {on: INPUT, target: STATE, ...}");
      continue;
    }
    CheckKeys(tn, {"on", "after", "guard", "else", "target", "do", "doc"}, "transition");
    Transition t;
    t.source = si;
    t.line = tn.line;
    t.col = tn.col;
    const YNode* on = tn.Find("on");
    const YNode* after = tn.Find("after");
    if (!!on == !!after) {
      Error(tn, "a transition needs exactly one of on: INPUT or after: DURATION");
      continue;
    }
    if (on) {
      t.kind = TransKind::kOn;
      t.event = ResolveEvent(*on, on->scalar, si);
      if (t.event < 0) continue;
    } else {
      t.kind = TransKind::kAfter;
      if (!ParseDuration(*after, &t.after_ns)) continue;
    }
    if (const YNode* tg = tn.Find("target")) {
      t.target = ResolveState(*tg, tg->scalar, si);
      if (t.target < 0) continue;
      t.domain = TransDomain(si, t.target);
    } else {
      t.domain = si;
    }
    if (const YNode* el = tn.Find("else")) {
      t.is_else = el->scalar == "true";
      t.guard_text = "else";
      if (tn.Find("guard")) Error(*el, "a transition has either guard: or else: true, not both");
      if (!on) Error(*el, "else: applies to on: transitions");
    }
    if (const YNode* g = tn.Find("guard")) {
      const TypeInfo kBool{VType::kBool, -1, 0, 1};
      if (!CompileAt(*g, g->scalar, t.event, &kBool, &t.guard, "guard")) continue;
      t.guard_text = g->scalar;
      if (t.guard.type.t != VType::kBool) {
        Error(*g, "guard: type error: a guard is a boolean, this is " +
                      TypeName(m_->domains, t.guard.type));
        continue;
      }
    }
    int32_t ti = static_cast<int32_t>(m_->transitions.size());
    m_->transitions.push_back(std::move(t));
    if (const YNode* d = tn.Find("do")) {
      std::vector<Op> ops;
      const Transition& tr = m_->transitions[ti];
      CompileOps(*d, tr.kind == TransKind::kOn ? tr.event : -1, tr.target >= 0 ? tr.target : si,
                 &ops);
      m_->transitions[ti].ops = std::move(ops);
    }
    if (m_->transitions[ti].kind == TransKind::kOn) {
      m_->states[si].transitions.push_back(ti);
    } else {
      m_->states[si].afters.push_back(ti);
    }
  }
}

}  // namespace hrc::model
