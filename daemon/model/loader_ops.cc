// daemon/model/loader_ops.cc — the loader's expressions, ops, args templates and the
// failure/timeout branches of invokes. Errors: docs/task-models.md.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "daemon/model/loader_internal.h"

namespace hrc::model {

ExprScope Loader::Scope(int32_t event) {
  ExprScope sc;
  sc.domains = &m_->domains;
  sc.descriptors = &m_->descriptors;
  sc.desc_by_name = &desc_by_name_;
  if (event >= 0) {
    sc.fields = &m_->events[event].fields;
    sc.fields_owner = m_->events[event].kind == EventKind::kActionResult
                          ? "the result of " + m_->actions[m_->events[event].action].name
                          : "input " + m_->events[event].name;
  }
  return sc;
}

bool Loader::CompileAt(const YNode& at, const std::string& text, int32_t event,
                       const TypeInfo* expect, Expr* out, const std::string& what) {
  std::string err;
  int off = 0;
  if (!CompileExpr(text, Scope(event), expect, out, &err, &off)) {
    // Scalars on one line: the column of the offending character.
    Error(at.line, at.col + (at.quoted ? 1 : 0) + off, what + ": " + err);
    return false;
  }
  return true;
}

int32_t Loader::CompileText(const YNode& at, const std::string& text, int32_t event) {
  TextTemplate t;
  size_t i = 0;
  std::string lit;
  while (i < text.size()) {
    if (text[i] == '{') {
      size_t end = text.find('}', i);
      if (end == std::string::npos) {
        Error(at, "message template: '{' without '}'; write {descriptor} or {result.field}");
        return -1;
      }
      if (!lit.empty()) {
        t.parts.push_back({lit, {}, {}});
        lit.clear();
      }
      std::string inner = text.substr(i + 1, end - i - 1);
      TextPart p;
      std::vector<std::string> pieces;
      size_t q = 0, bar;
      while ((bar = inner.find('|', q)) != std::string::npos) {
        pieces.push_back(inner.substr(q, bar - q));
        q = bar + 1;
      }
      pieces.push_back(inner.substr(q));
      if (!CompileAt(at, pieces[0], event, nullptr, &p.expr, "message template")) return -1;
      for (size_t k = 1; k < pieces.size(); ++k) {
        const std::string& f = pieces[k];
        bool ok = f == "word" || f == "Word" || f == "count" || f == "list" ||
                  (f.rfind("plural:", 0) == 0 && f.find('/') != std::string::npos);
        if (!ok) {
          Error(at, "message template: unknown filter '" + f +
                        "'; use count, word, Word, list or plural:SINGULAR/PLURAL");
          return -1;
        }
        p.filters.push_back(f);
      }
      t.parts.push_back(std::move(p));
      i = end + 1;
    } else {
      lit += text[i++];
    }
  }
  if (!lit.empty()) t.parts.push_back({lit, {}, {}});
  m_->texts.push_back(std::move(t));
  return static_cast<int32_t>(m_->texts.size() - 1);
}

bool Loader::ArgsToJson(const YNode& n, int32_t event, nlohmann::json* out,
                        std::vector<ArgsHole>* holes) {
  if (n.is_map()) {
    *out = nlohmann::json::object();
    for (const auto& [k, v] : n.map) {
      nlohmann::json sub;
      if (!ArgsToJson(v, event, &sub, holes)) return false;
      (*out)[k.scalar] = std::move(sub);
    }
    return true;
  }
  if (n.is_seq()) {
    *out = nlohmann::json::array();
    for (const auto& v : n.seq) {
      nlohmann::json sub;
      if (!ArgsToJson(v, event, &sub, holes)) return false;
      out->push_back(std::move(sub));
    }
    return true;
  }
  if (n.is_null()) {
    *out = nullptr;
    return true;
  }
  const std::string& s = n.scalar;
  if (!s.empty() && s[0] == '$') {
    ArgsHole h;
    if (s.rfind("$group:", 0) == 0) {
      std::string g = s.substr(7);
      std::vector<std::pair<std::string, int32_t>> members;
      for (size_t d = 0; d < m_->descriptors.size(); ++d) {
        if (m_->descriptors[d].group == g) {
          members.emplace_back(m_->descriptors[d].name, static_cast<int32_t>(d));
        }
      }
      if (members.empty()) {
        Error(n, "args: no descriptor has group: " + g);
        return false;
      }
      std::sort(members.begin(), members.end());
      for (auto& [nm, d] : members) h.group.push_back(d);
    } else if (!CompileAt(n, s.substr(1), event, nullptr, &h.expr, "args value")) {
      return false;
    }
    *out = "\x01HOLE" + std::to_string(holes->size()) + "\x01";
    holes->push_back(std::move(h));
    return true;
  }
  if (s == "true" || s == "false") {
    *out = s == "true";
    return true;
  }
  try {
    size_t used = 0;
    long long v = std::stoll(s, &used);
    if (used == s.size()) {
      *out = v;
      return true;
    }
  } catch (...) {
  }
  *out = s;
  return true;
}

bool Loader::CompileArgs(const YNode* n, int32_t event, ArgsTemplate* a) {
  nlohmann::json j = nlohmann::json::object();
  if (n && !ArgsToJson(*n, event, &j, &a->holes)) return false;
  std::string text;
  try {
    text = j.dump();  // throws type_error 316 on a string that is not UTF-8
  } catch (const nlohmann::json::exception&) {
    Error(*n, "args contain text that is not valid UTF-8; write the model file in UTF-8");
    return false;
  }
  // Split at "\u0001HOLEk\u0001" (nlohmann escapes \x01 as \u0001). The holes are
  // numbered in YAML order but dump() sorts keys: order them by position in the text.
  std::vector<std::pair<size_t, size_t>> at;  // (position, hole)
  for (size_t k = 0; k < a->holes.size(); ++k) {
    size_t p = text.find(Marker(k));
    if (p == std::string::npos) {
      Error(*n, "internal: args hole " + std::to_string(k) + " not found; report this");
      return false;
    }
    at.emplace_back(p, k);
  }
  std::sort(at.begin(), at.end());
  std::vector<ArgsHole> holes;
  size_t pos = 0;
  for (const auto& [p, k] : at) {
    a->pieces.push_back(text.substr(pos, p - pos));
    pos = p + Marker(k).size();
    holes.push_back(std::move(a->holes[k]));
  }
  a->holes = std::move(holes);
  a->pieces.push_back(text.substr(pos));
  return true;
}

// A failure/timeout branch of an invoke: a transition from the owner.
int32_t Loader::Branch(const YNode* spec, TransKind kind, int32_t owner, int32_t action,
                       const YNode& at) {
  Transition t;
  t.kind = kind;
  t.source = owner;
  std::string ev =
      m_->actions[action].name + (kind == TransKind::kFailure ? ".failure" : ".timeout");
  auto it = m_->event_by_name.find(ev);
  if (it == m_->event_by_name.end()) {
    EventDef e;
    e.name = ev;
    e.kind = EventKind::kFailure;
    e.action = action;
    t.event = AddEvent(std::move(e));
  } else {
    t.event = it->second;
  }
  const YNode& pos = spec ? *spec : at;
  t.line = pos.line;
  t.col = pos.col;
  int32_t idx = static_cast<int32_t>(m_->transitions.size());
  m_->transitions.push_back(std::move(t));
  if (spec) {
    if (!spec->is_map()) {
      Error(*spec, "on_failure/on_timeout is a mapping {target, do, say}");
      return idx;
    }
    CheckKeys(*spec, {"target", "do", "say", "doc"}, "on_failure/on_timeout");
    int32_t target = -1;
    if (const YNode* tg = spec->Find("target")) target = ResolveState(*tg, tg->scalar, owner);
    std::vector<Op> ops;
    if (const YNode* say = spec->Find("say")) {
      int32_t tx = CompileText(*say, say->scalar, -1);
      if (tx >= 0) ops.push_back({OpKind::kSay, tx, {}});
    }
    if (const YNode* d = spec->Find("do")) CompileOps(*d, -1, target >= 0 ? target : owner, &ops);
    Transition& tr = m_->transitions[idx];
    tr.target = target;
    tr.domain = target >= 0 ? TransDomain(owner, target) : owner;
    tr.ops = std::move(ops);
  }
  return idx;
}

void Loader::CompileOps(const YNode& list, int32_t event, int32_t owner, std::vector<Op>* ops) {
  if (!list.is_seq()) {
    Error(list, "do:/entry:/exit: is a list of {say|set|invoke|raise: ...}");
    return;
  }
  for (const YNode& item : list.seq) {
    if (!item.is_map()) {
      Error(item,
            "an output is a mapping {say: TEXT} | {set: {D: EXPR}} | {invoke: ACTION} | "
            "{raise: EVENT}");
      continue;
    }
    if (const YNode* say = item.Find("say")) {
      CheckKeys(item, {"say"}, "say output");
      int32_t tx = CompileText(*say, say->scalar, event);
      if (tx >= 0) ops->push_back({OpKind::kSay, tx, {}});
    } else if (const YNode* set = item.Find("set")) {
      CheckKeys(item, {"set"}, "set output");
      if (!set->is_map()) {
        Error(*set, "set: is a mapping DESCRIPTOR: EXPRESSION");
        continue;
      }
      for (const auto& [k, v] : set->map) {
        auto it = desc_by_name_.find(k.scalar);
        if (it == desc_by_name_.end()) {
          Error(k, "set: unknown descriptor '" + k.scalar + "'; declare it under descriptors:");
          continue;
        }
        const TypeInfo& dt = m_->descriptors[it->second].type;
        Op op{OpKind::kSet, it->second, {}};
        if (!CompileAt(v, v.scalar, event, &dt, &op.expr, "set " + k.scalar)) continue;
        bool compatible = op.expr.type.t == dt.t && (dt.t == VType::kInt || dt.t == VType::kBool ||
                                                     op.expr.type.domain == dt.domain);
        if (!compatible) {
          Error(v, "set " + k.scalar + ": type error: the descriptor is " +
                       TypeName(m_->domains, dt) + " but the value is " +
                       TypeName(m_->domains, op.expr.type));
          continue;
        }
        ops->push_back(std::move(op));
      }
    } else if (const YNode* inv = item.Find("invoke")) {
      CheckKeys(item, {"invoke", "args", "deadline", "as", "on_failure", "on_timeout", "doc"},
                "invoke");
      int32_t a = ActionIndex(*inv, inv->scalar);
      if (a < 0) continue;
      Invoke iv;
      iv.action = a;
      iv.owner = owner;
      iv.line = inv->line;
      iv.col = inv->col;
      std::string ev = item.Find("as") ? Str(item.Find("as")) : inv->scalar;
      iv.event = m_->event_by_name.at(ev);
      if (!CompileArgs(item.Find("args"), event, &iv.args)) continue;
      iv.deadline_ns = m_->actions[a].deadline_ns;
      if (const YNode* dl = item.Find("deadline")) ParseDuration(*dl, &iv.deadline_ns);
      if (iv.deadline_ns < 0) {
        Error(*inv, "invoke " + inv->scalar +
                        " has no deadline; add deadline: 10s here or "
                        "under actions: " +
                        inv->scalar);
      }
      const YNode* of = item.Find("on_failure");
      const YNode* ot = item.Find("on_timeout");
      if (!of || !ot) {
        Error(*inv, "invoke " + inv->scalar + " must say what its " +
                        std::string(!of ? "failure" : "timeout") + " does; add " +
                        (!of ? "on_failure" : "on_timeout") + ": {target: STATE}");
      }
      iv.on_failure = Branch(of, TransKind::kFailure, owner, a, *inv);
      iv.on_timeout = Branch(ot, TransKind::kTimeout, owner, a, *inv);
      m_->invokes.push_back(std::move(iv));
      ops->push_back({OpKind::kInvoke, static_cast<int32_t>(m_->invokes.size() - 1), {}});
    } else if (const YNode* r = item.Find("raise")) {
      CheckKeys(item, {"raise"}, "raise output");
      ops->push_back({OpKind::kRaise, m_->event_by_name.at(r->scalar), {}});
    } else {
      Error(item, "unknown output; use say:, set:, invoke: or raise:");
    }
  }
}

}  // namespace hrc::model
