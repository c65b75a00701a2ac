// daemon/model/export.cc — names, the canonical state encoding and its SHA-256, JSON
// views of models, states and steps, and the Graphviz DOT export (paper 000 Fig. 7
// colours). The encoding is specified in docs/task-models.md, "Canonical state encoding".
#include <cstring>
#include <string>

#include "daemon/model/compiled.h"
#include "daemon/model/digest.h"

namespace hrc::model {
namespace {

constexpr char kMagic[] = "HRCMS1";

void PutU8(std::string* o, uint8_t v) { o->push_back(static_cast<char>(v)); }
void PutU32(std::string* o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU64(std::string* o, uint64_t v) {
  for (int i = 0; i < 8; ++i) o->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

struct Reader {
  std::string_view b;
  size_t i = 0;
  bool ok = true;
  uint64_t Get(int n) {
    if (i + static_cast<size_t>(n) > b.size()) {
      ok = false;
      return 0;
    }
    uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= uint64_t{static_cast<unsigned char>(b[i + k])} << (8 * k);
    i += static_cast<size_t>(n);
    return v;
  }
};

std::string HtmlEscape(std::string_view s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      default:
        r += c;
    }
  }
  return r;
}

std::string Quote(std::string_view s) {
  std::string r = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    r += c;
  }
  return r + "\"";
}

const char* ClassColour(ActionClass c) {
  switch (c) {
    case ActionClass::kRecognition:
      return "darkgreen";
    case ActionClass::kManipulation:
      return "red";
    case ActionClass::kSpeech:
      return "gray35";
    case ActionClass::kAllocation:
      return "darkorange3";
    case ActionClass::kOther:
      return "black";
  }
  return "black";
}

const char* ClassName(ActionClass c) {
  switch (c) {
    case ActionClass::kRecognition:
      return "recognition";
    case ActionClass::kManipulation:
      return "manipulation";
    case ActionClass::kSpeech:
      return "speech";
    case ActionClass::kAllocation:
      return "allocation";
    case ActionClass::kOther:
      return "other";
  }
  return "other";
}

const char* KindName(SKind k) {
  switch (k) {
    case SKind::kAtomic:
      return "atomic";
    case SKind::kCompound:
      return "compound";
    case SKind::kParallel:
      return "parallel";
    case SKind::kFinal:
      return "final";
  }
  return "?";
}

// Coloured lines for a list of outputs (actions green/red, messages gray).
std::string OpsHtml(const Model& m, const std::vector<Op>& ops) {
  std::string r;
  for (const Op& op : ops) {
    if (op.kind == OpKind::kInvoke) {
      const ActionDef& a = m.actions[m.invokes[op.index].action];
      r += "<br/><font color=\"" + std::string(ClassColour(a.klass)) + "\">" + HtmlEscape(a.name) +
           "</font>";
    } else if (op.kind == OpKind::kSay) {
      r += "<br/><font color=\"gray35\"><i>say</i></font>";
    } else if (op.kind == OpKind::kRaise) {
      r += "<br/><font color=\"blue\">raise " + HtmlEscape(m.events[op.index].name) + "</font>";
    }
  }
  return r;
}

std::string NodeId(const Model& m, int32_t s) { return Quote(m.states[s].id); }

}  // namespace

std::string ToString(RequestId id) {
  return std::to_string(id.seq) + "." + std::to_string(id.index);
}

std::optional<RequestId> ParseRequestId(std::string_view t) {
  size_t dot = t.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 >= t.size() || t.size() > 32) {
    return std::nullopt;
  }
  RequestId r;
  uint64_t a = 0, b = 0;
  for (size_t i = 0; i < dot; ++i) {
    if (t[i] < '0' || t[i] > '9' || a > (UINT64_MAX - 9) / 10) return std::nullopt;
    a = a * 10 + static_cast<uint64_t>(t[i] - '0');
  }
  for (size_t i = dot + 1; i < t.size(); ++i) {
    if (t[i] < '0' || t[i] > '9' || b > 0xffffffffu / 10) return std::nullopt;
    b = b * 10 + static_cast<uint64_t>(t[i] - '0');
  }
  if (b > 0xffffffffu) return std::nullopt;
  r.seq = a;
  r.index = static_cast<uint32_t>(b);
  return r;
}

std::string_view InputKindName(InputKind k) {
  switch (k) {
    case InputKind::kStart:
      return "start";
    case InputKind::kActionResult:
      return "action_result";
    case InputKind::kHumanSignal:
      return "human_signal";
    case InputKind::kTimer:
      return "timer";
    case InputKind::kOperator:
      return "operator";
    case InputKind::kObservation:
      return "observation";
  }
  return "?";
}

std::string_view OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kOk:
      return "ok";
    case Outcome::kFailure:
      return "failure";
    case Outcome::kTimeout:
      return "timeout";
  }
  return "?";
}

std::string_view StateName(const Model& m, int32_t s) {
  if (s < 0 || s >= static_cast<int32_t>(m.states.size())) return "?";
  return s == 0 ? std::string_view("(root)") : std::string_view(m.states[s].id);
}

std::string_view EventName(const Model& m, int32_t e) {
  if (e < 0 || e >= static_cast<int32_t>(m.events.size())) return "";
  return m.events[e].name;
}

std::string TransitionLabel(const Model& m, int32_t edge) {
  if (edge < 0 || edge >= static_cast<int32_t>(m.transitions.size())) return "?";
  const Transition& t = m.transitions[edge];
  std::string trig = t.kind == TransKind::kAfter
                         ? "after " + std::to_string(t.after_ns / 1000000) + "ms"
                         : std::string(EventName(m, t.event));
  if (!t.guard_text.empty()) trig += " [" + t.guard_text + "]";
  return std::string(StateName(m, t.source)) + " --" + trig + "--> " +
         std::string(StateName(m, t.target >= 0 ? t.target : t.source));
}

std::vector<std::string> ActiveStates(const Model& m, const State& s) {
  std::vector<std::string> r;
  for (size_t i = 1; i < m.states.size() && i / 64 < s.active.size(); ++i) {
    SKind k = m.states[i].kind;
    if ((k == SKind::kAtomic || k == SKind::kFinal) && TestBit(s.active, static_cast<int32_t>(i))) {
      r.push_back(m.states[i].id);
    }
  }
  return r;
}

ModelSummary Summarize(const Model& m) {
  ModelSummary s;
  s.name = m.name;
  s.source_hash = m.source_hash_hex;
  for (size_t i = 1; i < m.states.size(); ++i) {
    ++s.all_states;
    if (m.states[i].kind == SKind::kAtomic || m.states[i].kind == SKind::kFinal) {
      ++s.control_states;
    }
  }
  s.edges = static_cast<int>(m.transitions.size());
  for (const auto& t : m.transitions) {
    if (t.kind == TransKind::kOn || t.kind == TransKind::kAfter) ++s.transitions;
  }
  s.descriptors = static_cast<int>(m.descriptors.size());
  s.inputs = m.inputs_declared;
  std::vector<std::string> acts;
  for (const auto& iv : m.invokes) acts.push_back(m.actions[iv.action].name);
  std::sort(acts.begin(), acts.end());
  acts.erase(std::unique(acts.begin(), acts.end()), acts.end());
  s.actions = std::move(acts);
  return s;
}

std::string EncodeState(const Model& m, const State& s) {
  std::string o;
  o.reserve(64 + s.values.size() * 4 + s.pending.size() * 28);
  o.append(kMagic, 6);
  o.append(m.source_hash_raw);
  PutU8(&o, static_cast<uint8_t>((s.started ? 1 : 0) | (s.finished ? 2 : 0)));
  uint32_t n = 0;
  for (uint64_t w : s.active) n += static_cast<uint32_t>(__builtin_popcountll(w));
  PutU32(&o, n);
  for (size_t w = 0; w < s.active.size(); ++w) {
    uint64_t bits = s.active[w];
    while (bits) {
      PutU32(&o, static_cast<uint32_t>(w * 64 + static_cast<size_t>(__builtin_ctzll(bits))));
      bits &= bits - 1;
    }
  }
  PutU32(&o, static_cast<uint32_t>(s.values.size()));
  for (int32_t v : s.values) PutU32(&o, static_cast<uint32_t>(v));
  PutU32(&o, static_cast<uint32_t>(s.pending.size()));
  for (const Pending& p : s.pending) {
    PutU64(&o, p.id.seq);
    PutU32(&o, p.id.index);
    PutU32(&o, static_cast<uint32_t>(p.invoke));
    PutU32(&o, static_cast<uint32_t>(p.owner));
    PutU64(&o, static_cast<uint64_t>(p.deadline_vtime_ns));
  }
  PutU32(&o, static_cast<uint32_t>(s.timers.size()));
  for (const ArmedTimer& t : s.timers) {
    PutU64(&o, t.id.seq);
    PutU32(&o, t.id.index);
    PutU32(&o, static_cast<uint32_t>(t.transition));
    PutU32(&o, static_cast<uint32_t>(t.owner));
    PutU64(&o, static_cast<uint64_t>(t.fire_at_vtime_ns));
  }
  return o;
}

Result<State> DecodeState(const Model& m, std::string_view bytes) {
  if (bytes.size() < 38 || bytes.substr(0, 6) != std::string_view(kMagic, 6)) {
    return InvalidArgument("state encoding: bad magic (expected HRCMS1); not a model state");
  }
  if (bytes.substr(6, 32) != m.source_hash_raw) {
    return InvalidArgument("state encoding: made by another model (source hash differs from " +
                           m.source_hash_hex + "); decode it with the model it came from");
  }
  Reader r{bytes, 38};
  State s = InitialState(m);
  uint64_t flags = r.Get(1);
  s.started = flags & 1;
  s.finished = flags & 2;
  const uint64_t nstates = m.states.size();
  uint64_t n = r.Get(4);
  if (n > nstates) return DataLoss("state encoding: more active states than the model has");
  for (uint64_t i = 0; i < n && r.ok; ++i) {
    uint64_t idx = r.Get(4);
    if (idx >= nstates) return DataLoss("state encoding: active state index out of range");
    SetBit(s.active, static_cast<int32_t>(idx));
  }
  uint64_t nv = r.Get(4);
  if (nv != m.descriptors.size()) return DataLoss("state encoding: descriptor count differs");
  for (uint64_t i = 0; i < nv && r.ok; ++i) {
    int32_t v = static_cast<int32_t>(r.Get(4));
    const TypeInfo& t = m.descriptors[i].type;
    if (v < t.min || v > t.max) return DataLoss("state encoding: descriptor value out of range");
    s.values[i] = v;
  }
  uint64_t np = r.Get(4);
  if (np > bytes.size()) return DataLoss("state encoding: truncated");
  for (uint64_t i = 0; i < np && r.ok; ++i) {
    Pending p;
    p.id.seq = r.Get(8);
    p.id.index = static_cast<uint32_t>(r.Get(4));
    p.invoke = static_cast<int32_t>(r.Get(4));
    p.owner = static_cast<int32_t>(r.Get(4));
    p.deadline_vtime_ns = static_cast<int64_t>(r.Get(8));
    if (p.invoke < 0 || p.invoke >= static_cast<int32_t>(m.invokes.size()) || p.owner < 0 ||
        p.owner >= static_cast<int32_t>(nstates)) {
      return DataLoss("state encoding: pending request refers outside the model");
    }
    if (!s.pending.empty() && !(s.pending.back().id < p.id)) {
      return DataLoss("state encoding: pending requests not sorted");
    }
    s.pending.push_back(p);
  }
  uint64_t nt = r.Get(4);
  if (nt > bytes.size()) return DataLoss("state encoding: truncated");
  for (uint64_t i = 0; i < nt && r.ok; ++i) {
    ArmedTimer t;
    t.id.seq = r.Get(8);
    t.id.index = static_cast<uint32_t>(r.Get(4));
    t.transition = static_cast<int32_t>(r.Get(4));
    t.owner = static_cast<int32_t>(r.Get(4));
    t.fire_at_vtime_ns = static_cast<int64_t>(r.Get(8));
    if (t.transition < 0 || t.transition >= static_cast<int32_t>(m.transitions.size()) ||
        t.owner < 0 || t.owner >= static_cast<int32_t>(nstates)) {
      return DataLoss("state encoding: timer refers outside the model");
    }
    if (!s.timers.empty() && !(s.timers.back().id < t.id)) {
      return DataLoss("state encoding: timers not sorted");
    }
    s.timers.push_back(t);
  }
  if (!r.ok) return DataLoss("state encoding: truncated");
  if (r.i != bytes.size()) return DataLoss("state encoding: trailing bytes");
  return s;
}

std::string StateHash(const Model& m, const State& s) {
  return digest::Hex(digest::Sha256Raw(EncodeState(m, s)));
}

nlohmann::json ModelToJson(const Model& m) {
  using nlohmann::json;
  ModelSummary sum = Summarize(m);
  json j;
  j["name"] = m.name;
  j["source_hash"] = m.source_hash_hex;
  j["summary"] = {{"control_states", sum.control_states},
                  {"all_states", sum.all_states},
                  {"edges", sum.edges},
                  {"transitions", sum.transitions},
                  {"descriptors", sum.descriptors},
                  {"inputs", sum.inputs},
                  {"actions", sum.actions}};
  json doms = json::object();
  for (const auto& d : m.domains) doms[d.name] = d.values;
  j["domains"] = doms;
  json descs = json::array();
  for (const auto& d : m.descriptors) {
    descs.push_back({{"name", d.name},
                     {"type", d.type.t == VType::kBool   ? "bool"
                              : d.type.t == VType::kInt  ? "int"
                              : d.type.t == VType::kEnum ? "enum"
                                                         : "set"},
                     {"domain", d.type.domain >= 0 ? json(m.domains[d.type.domain].name) : json()},
                     {"initial", ValueJson(m, d.type, d.initial)}});
  }
  j["descriptors"] = descs;
  json inputs = json::array();
  for (const auto& e : m.events) {
    if (e.kind != EventKind::kExternal) continue;
    json fs = json::array();
    for (const auto& f : e.fields) fs.push_back(f.name);
    inputs.push_back({{"name", e.name}, {"kind", InputKindName(e.input_kind)}, {"fields", fs}});
  }
  j["inputs"] = inputs;
  json acts = json::array();
  for (const auto& a : m.actions) {
    json fs = json::array();
    for (const auto& f : a.result) fs.push_back(f.name);
    acts.push_back({{"name", a.name}, {"class", ClassName(a.klass)}, {"result", fs}});
  }
  j["actions"] = acts;
  json states = json::array();
  for (size_t i = 1; i < m.states.size(); ++i) {
    const StateDef& s = m.states[i];
    json st = {{"id", s.id}, {"kind", KindName(s.kind)}};
    if (s.klass != SClass::kNone) st["class"] = s.klass == SClass::kStatic ? "static" : "dynamic";
    if (s.parent > 0) st["parent"] = m.states[s.parent].id;
    if (s.initial >= 0) st["initial"] = m.states[s.initial].id;
    if (s.region) st["region"] = true;
    states.push_back(st);
  }
  j["states"] = states;
  json ts = json::array();
  for (size_t i = 0; i < m.transitions.size(); ++i) {
    ts.push_back({{"edge", i}, {"label", TransitionLabel(m, static_cast<int32_t>(i))}});
  }
  j["transitions"] = ts;
  return j;
}

nlohmann::json StateToJson(const Model& m, const State& s) {
  using nlohmann::json;
  json j;
  j["started"] = s.started;
  j["finished"] = s.finished;
  j["active"] = ActiveStates(m, s);
  json d = json::object();
  for (size_t i = 0; i < m.descriptors.size() && i < s.values.size(); ++i) {
    d[m.descriptors[i].name] = ValueJson(m, m.descriptors[i].type, s.values[i]);
  }
  j["descriptors"] = d;
  json p = json::array();
  for (const auto& r : s.pending) {
    p.push_back({{"id", ToString(r.id)},
                 {"action", m.actions[m.invokes[r.invoke].action].name},
                 {"owner", StateName(m, r.owner)},
                 {"deadline_vtime_ns", r.deadline_vtime_ns}});
  }
  j["pending"] = p;
  json t = json::array();
  for (const auto& r : s.timers) {
    t.push_back({{"id", ToString(r.id)},
                 {"transition", TransitionLabel(m, r.transition)},
                 {"fire_at_vtime_ns", r.fire_at_vtime_ns}});
  }
  j["timers"] = t;
  j["hash"] = StateHash(m, s);
  return j;
}

nlohmann::json StepResultToJson(const Model& m, const StepResult& r) {
  using nlohmann::json;
  json j;
  j["ignored"] = r.ignored;
  if (r.ignored) j["reason"] = r.reason;
  json taken = json::array();
  for (const auto& t : r.taken) {
    taken.push_back({{"edge", t.edge},
                     {"from", StateName(m, t.from)},
                     {"to", StateName(m, t.to)},
                     {"event", EventName(m, t.event)}});
  }
  j["taken"] = taken;
  json reqs = json::array();
  for (const auto& q : r.requests) {
    reqs.push_back({{"id", ToString(q.id)},
                    {"action", q.action},
                    {"args", json::parse(q.args_json, nullptr, false)},
                    {"deadline_vtime_ns", q.deadline_vtime_ns}});
  }
  j["requests"] = reqs;
  json msgs = json::array();
  for (const auto& msg : r.messages) msgs.push_back({{"id", ToString(msg.id)}, {"text", msg.text}});
  j["messages"] = msgs;
  json armed = json::array();
  for (const auto& t : r.timers_armed) {
    armed.push_back({{"id", ToString(t.id)},
                     {"kind", t.kind == TimerKind::kAfter ? "after" : "deadline"},
                     {"fire_at_vtime_ns", t.fire_at_vtime_ns}});
  }
  j["timers_armed"] = armed;
  json tc = json::array();
  for (const auto& id : r.timers_cancelled) tc.push_back(ToString(id));
  j["timers_cancelled"] = tc;
  json rc = json::array();
  for (const auto& id : r.requests_cancelled) rc.push_back(ToString(id));
  j["requests_cancelled"] = rc;
  j["finished"] = r.finished;
  return j;
}

std::string ToDot(const Model& m, const State* current) {
  std::string o = "digraph " + Quote(m.name) + " {\n";
  o += "  compound=true; rankdir=TB; fontname=\"Helvetica\";\n";
  o += "  node [shape=box, style=rounded, fontname=\"Helvetica\", fontsize=10];\n";
  o += "  edge [fontname=\"Helvetica\", fontsize=9];\n";
  o += "  \"__start\" [shape=point, width=0.15];\n";
  auto active = [&](int32_t s) {
    return current && static_cast<size_t>(s) / 64 < current->active.size() &&
           TestBit(current->active, s);
  };
  // States, recursively as clusters.
  std::function<void(int32_t, int)> emit = [&](int32_t s, int depth) {
    std::string ind(static_cast<size_t>(depth) * 2, ' ');
    const StateDef& d = m.states[s];
    if (d.kind == SKind::kCompound || d.kind == SKind::kParallel) {
      o += ind + "subgraph " + Quote("cluster_" + d.id) + " {\n";
      std::string label = d.local + (d.kind == SKind::kParallel ? " (parallel)" : "") +
                          (d.region ? " (region)" : "");
      o += ind + "  label=<" + HtmlEscape(label) + OpsHtml(m, d.entry) + ">;\n";
      o += ind + "  style=" + std::string(d.kind == SKind::kParallel ? "dashed" : "rounded") + ";";
      if (active(s)) o += " bgcolor=\"lightyellow\";";
      o += "\n";
      o += ind + "  " + NodeId(m, s) + " [shape=point, width=0.08];\n";
      for (int32_t c : d.children) emit(c, depth + 1);
      o += ind + "}\n";
      return;
    }
    std::string label = HtmlEscape(d.local);
    if (d.klass != SClass::kNone) {
      label += "<br/><font point-size=\"8\">" +
               std::string(d.klass == SClass::kStatic ? "static" : "dynamic") + "</font>";
    }
    label += OpsHtml(m, d.entry);
    o += ind + NodeId(m, s) + " [label=<" + label + ">";
    if (d.kind == SKind::kFinal) o += ", shape=doublecircle";
    if (active(s)) o += ", style=\"rounded,filled\", fillcolor=\"gold\", penwidth=2";
    o += "];\n";
  };
  for (int32_t c : m.states[0].children) emit(c, 1);
  if (m.states[0].initial >= 0) {
    o += "  \"__start\" -> " + NodeId(m, m.states[0].initial) + ";\n";
  }
  for (size_t i = 0; i < m.transitions.size(); ++i) {
    const Transition& t = m.transitions[i];
    int32_t to = t.target >= 0 ? t.target : t.source;
    std::string trig;
    if (t.kind == TransKind::kAfter) {
      trig = "after " + std::to_string(t.after_ns / 1000000) + " ms";
    } else {
      trig = std::string(EventName(m, t.event));
    }
    if (!t.guard_text.empty()) trig += " [" + t.guard_text + "]";
    std::string label = "<font color=\"blue\">" + HtmlEscape(trig) + "</font>" + OpsHtml(m, t.ops);
    o += "  " + NodeId(m, t.source) + " -> " + NodeId(m, to) + " [label=<" + label + ">";
    const StateDef& sd = m.states[t.source];
    if (sd.kind == SKind::kCompound || sd.kind == SKind::kParallel) {
      o += ", ltail=" + Quote("cluster_" + sd.id);
    }
    const StateDef& td = m.states[to];
    if ((td.kind == SKind::kCompound || td.kind == SKind::kParallel) && to != t.source) {
      o += ", lhead=" + Quote("cluster_" + td.id);
    }
    if (t.kind == TransKind::kFailure || t.kind == TransKind::kTimeout) o += ", style=dashed";
    o += "];\n";
  }
  o += "}\n";
  return o;
}

}  // namespace hrc::model
