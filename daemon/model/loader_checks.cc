// daemon/model/loader_checks.cc — the loader's checks: else and overlap over finite domains,
// optional reads, control-state reachability and a way to a final state
// (docs/task-models.md).
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "daemon/model/loader_internal.h"

namespace hrc::model {

void Loader::CheckElseAndOverlap() {
  std::vector<int32_t> values(m_->descriptors.size()), fields(64);
  for (size_t si = 0; si < m_->states.size(); ++si) {
    const auto& list = m_->states[si].transitions;
    std::map<int32_t, std::vector<int32_t>> by_event;
    for (int32_t t : list) by_event[m_->transitions[t].event].push_back(t);
    for (auto& [ev, ts] : by_event) {
      std::vector<int32_t> plain, elses;
      for (int32_t t : ts) (m_->transitions[t].is_else ? elses : plain).push_back(t);
      if (elses.size() > 1) {
        const Transition& t = m_->transitions[elses[1]];
        Error(t.line, t.col,
              "two else: transitions for input " + m_->events[ev].name + " in state " +
                  m_->states[si].id + "; keep one");
      }
      if (!elses.empty()) {
        if (plain.empty()) {
          const Transition& t = m_->transitions[elses[0]];
          Error(t.line, t.col,
                "else: without a guarded sibling for input " + m_->events[ev].name +
                    "; drop else: or add the guarded case");
        }
        m_->transitions[elses[0]].else_of = plain;
      }
      for (size_t a = 0; a < plain.size(); ++a) {
        for (size_t b = a + 1; b < plain.size(); ++b) {
          CheckPair(plain[a], plain[b], &values, &fields);
        }
      }
    }
  }
}

// A transition's outputs may read an optional field only if its guard reads it too: a
// guard reading an absent field does not hold, so the field is present when taken.
void Loader::CheckOptionalReads() {
  for (const Transition& t : m_->transitions) {
    if (t.kind != TransKind::kOn || t.event < 0) continue;
    const auto& defs = m_->events[t.event].fields;
    uint64_t optional = 0;
    for (size_t k = 0; k < defs.size() && k < 64; ++k) {
      if (defs[k].optional) optional |= uint64_t{1} << k;
    }
    if (!optional) continue;
    uint64_t reads = 0;
    for (const Op& op : t.ops) {
      if (op.kind == OpKind::kSet) reads |= op.expr.field_mask;
      if (op.kind == OpKind::kSay) {
        for (const TextPart& p : m_->texts[op.index].parts) reads |= p.expr.field_mask;
      }
      if (op.kind == OpKind::kInvoke) {
        for (const ArgsHole& h : m_->invokes[op.index].args.holes) reads |= h.expr.field_mask;
      }
    }
    uint64_t bad = reads & optional & ~t.guard.field_mask;
    if (!bad) continue;
    const std::string& f = defs[static_cast<size_t>(__builtin_ctzll(bad))].name;
    Error(t.line, t.col,
          "the outputs of this transition read result." + f +
              ", which is optional, but its guard does not; read it in the guard (e.g. "
              "result." +
              f +
              " == VALUE && ...) so that it is present when the transition "
              "is taken");
  }
}

uint64_t Loader::DomainCount(const TypeInfo& t) {
  return static_cast<uint64_t>(int64_t{t.max} - t.min + 1);
}

void Loader::CheckPair(int32_t ia, int32_t ib, std::vector<int32_t>* values,
                       std::vector<int32_t>* fields) {
  const Transition& a = m_->transitions[ia];
  const Transition& b = m_->transitions[ib];
  std::vector<Var> vars;
  std::set<int32_t> ds, fs;
  for (auto* e : {&a.guard, &b.guard}) {
    ds.insert(e->reads_desc.begin(), e->reads_desc.end());
    fs.insert(e->reads_field.begin(), e->reads_field.end());
  }
  for (const Pin& p : a.guard.pins) {
    for (const Pin& q : b.guard.pins) {
      if (p.field == q.field && p.index == q.index && p.value != q.value) return;  // disjoint
    }
  }
  uint64_t combos = 1;
  for (int32_t d : ds) vars.push_back({false, d, m_->descriptors[d].type});
  for (int32_t f : fs) vars.push_back({true, f, m_->events[a.event].fields[f].type});
  // `now` ranges over all of int32: it is sampled at 0, +-1, the int32 bounds and every
  // constant of the two guards +-1 (exact for comparisons of now with constants).
  std::vector<int32_t> now_samples;
  if (a.guard.reads_now || b.guard.reads_now) {
    std::set<int64_t> pts{INT32_MIN, -1, 0, 1, INT32_MAX};
    for (const Expr* e : {&a.guard, &b.guard}) {
      for (const Instr& in : e->code) {
        if (in.op != Opc::kConst) continue;
        for (int64_t d = -1; d <= 1; ++d)
          pts.insert(std::clamp<int64_t>(int64_t{in.arg} + d, INT32_MIN, INT32_MAX));
      }
    }
    now_samples.assign(pts.begin(), pts.end());
    vars.push_back({false, -1, {VType::kInt, -1, 0, static_cast<int32_t>(now_samples.size()) - 1}});
  }
  for (Var& v : vars) {
    if (v.index < 0) continue;
    // A pinned variable can only take its pinned value where both guards hold.
    for (const Expr* e : {&a.guard, &b.guard}) {
      for (const Pin& p : e->pins) {
        if (p.field == v.field && p.index == v.index) v.type.min = v.type.max = p.value;
      }
    }
  }
  for (const Var& v : vars) {
    combos *= DomainCount(v.type);
    if (combos > kMaxOverlapCombos) {
      Error(b.line, b.col,
            "cannot check that this transition and the one at line " + std::to_string(a.line) +
                " exclude each other: their guards read more than 2^20 value combinations; "
                "split the state or guard on fewer descriptors");
      return;
    }
  }
  if (fields->size() < m_->events[a.event].fields.size()) {
    fields->resize(m_->events[a.event].fields.size());
  }
  std::vector<int32_t> cur(vars.size());
  for (size_t k = 0; k < vars.size(); ++k) cur[k] = vars[k].type.min;
  for (uint64_t n = 0; n < combos; ++n) {
    int32_t now = 0;
    for (size_t k = 0; k < vars.size(); ++k) {
      if (vars[k].index < 0) {
        now = now_samples[cur[k]];
      } else {
        (vars[k].field ? *fields : *values)[vars[k].index] = cur[k];
      }
    }
    if (Eval(a.guard, values->data(), fields->data(), now) &&
        Eval(b.guard, values->data(), fields->data(), now)) {
      std::string when;
      for (size_t k = 0; k < vars.size(); ++k) {
        when += (when.empty() ? "" : ", ") +
                (vars[k].index < 0 ? "now=" + std::to_string(now)
                 : vars[k].field   ? "result." + m_->events[a.event].fields[vars[k].index].name +
                                       "=" + ValueText(*m_, vars[k].type, cur[k])
                                 : m_->descriptors[vars[k].index].name + "=" +
                                       ValueText(*m_, vars[k].type, cur[k]));
      }
      Error(b.line, b.col,
            "this transition and the one at line " + std::to_string(a.line) +
                " are both enabled in state " + m_->states[a.source].id + " on input " +
                m_->events[a.event].name + (when.empty() ? "" : " when " + when) +
                "; make their guards exclusive (or use else: true for the fallback)");
      return;
    }
    for (size_t k = 0; k < vars.size(); ++k) {
      if (++cur[k] <= vars[k].type.max) break;
      cur[k] = vars[k].type.min;
    }
  }
}

void Loader::CheckReachability() {
  const auto& S = m_->states;
  size_t n = S.size();
  std::vector<std::vector<int32_t>> out(n);  // source -> targets
  for (const auto& t : m_->transitions) {
    if (t.target >= 0 && t.source >= 0) out[t.source].push_back(t.target);
  }
  std::vector<char> reached(n, 0);
  std::vector<int32_t> work{0};
  reached[0] = 1;
  auto enter = [&](int32_t s) {
    if (s >= 0 && !reached[s]) {
      reached[s] = 1;
      work.push_back(s);
    }
  };
  while (!work.empty()) {
    int32_t s = work.back();
    work.pop_back();
    if (S[s].parent >= 0) enter(S[s].parent);
    if (S[s].kind == SKind::kCompound) enter(S[s].initial);
    if (S[s].kind == SKind::kParallel) {
      for (int32_t c : S[s].children) enter(c);
    }
    for (int32_t t : out[s]) enter(t);
  }
  for (size_t s = 1; s < n; ++s) {
    if (!reached[s]) {
      Error(S[s].line, S[s].col,
            "state '" + S[s].id +
                "' is unreachable: no transition or initial: enters it; "
                "add a transition to it or remove it");
    }
  }
  // A way to a final state: least fixpoint over control states (guards ignored).
  std::vector<std::vector<int32_t>> by_source_event(n);
  std::vector<char> cf(n, 0), done_cf(n, 0);
  auto anc_or_self = [&](int32_t s, auto&& fn) {
    for (int32_t a = s; a > 0; a = S[a].parent) fn(a);
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t s = 1; s < n; ++s) {
      if (!done_cf[s] && S[s].done_event >= 0) {
        bool ok = false;
        anc_or_self(static_cast<int32_t>(s), [&](int32_t a) {
          for (int32_t t : S[a].transitions) {
            const Transition& tr = m_->transitions[t];
            if (tr.event == S[s].done_event && tr.target >= 0 && cf[tr.target]) ok = true;
          }
        });
        if (S[s].region && done_cf[S[s].parent]) ok = true;
        if (ok) done_cf[s] = changed = true;
      }
      if (cf[s]) continue;
      bool ok = false;
      if (S[s].kind == SKind::kFinal) {
        ok = S[s].parent == 0 || done_cf[S[s].parent];
      } else if (S[s].kind == SKind::kCompound) {
        ok = S[s].initial >= 0 && cf[S[s].initial];
      } else if (S[s].kind == SKind::kParallel) {
        for (int32_t c : S[s].children) ok = ok || cf[c];
      }
      if (!ok) {
        anc_or_self(static_cast<int32_t>(s), [&](int32_t a) {
          for (int32_t t : S[a].transitions) {
            const Transition& tr = m_->transitions[t];
            if (tr.target >= 0 && cf[tr.target]) ok = true;
          }
          for (int32_t t : S[a].afters) {
            const Transition& tr = m_->transitions[t];
            if (tr.target >= 0 && cf[tr.target]) ok = true;
          }
        });
        // Failure/timeout branches of invokes owned by the state or an ancestor.
        for (const Invoke& iv : m_->invokes) {
          for (int32_t b : {iv.on_failure, iv.on_timeout}) {
            const Transition& tr = m_->transitions[b];
            if (tr.target >= 0 && cf[tr.target] &&
                (iv.owner == static_cast<int32_t>(s) ||
                 IsAncestor(iv.owner, static_cast<int32_t>(s)))) {
              ok = true;
            }
          }
        }
      }
      if (ok) cf[s] = changed = true;
    }
  }
  bool any_top_final = false;
  for (int32_t c : S[0].children) any_top_final = any_top_final || S[c].kind == SKind::kFinal;
  if (!any_top_final) {
    Error(1, 1, "the model has no top-level final state; add {id: done, final: true}");
    return;
  }
  for (size_t s = 1; s < n; ++s) {
    if (reached[s] && !cf[s] && (S[s].kind == SKind::kAtomic || S[s].kind == SKind::kFinal)) {
      Error(S[s].line, S[s].col,
            "no way from state '" + S[s].id +
                "' to a final state; add a transition out of it (or of "
                "a parent) that leads to one");
    }
  }
}

}  // namespace hrc::model
