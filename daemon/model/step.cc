// daemon/model/step.cc — the pure step: SCXML-style run-to-completion over the
// precompiled model (docs/task-models.md, "Semantics"). No clock, no randomness, no
// globals; the only iteration is over index-ordered vectors and bitsets.
#include <algorithm>
#include <array>
#include <string>

#include "daemon/model/compiled.h"

namespace hrc::model {
namespace {

const char* const kWords[] = {"zero",  "one",   "two",  "three", "four",   "five",  "six",
                              "seven", "eight", "nine", "ten",   "eleven", "twelve"};

constexpr int kMaxSelected = 64;
constexpr int kMaxFields = 64;

struct Ctx {
  Ctx(const Model& model, State& state, StepResult& result, const Input& input)
      : m(model), s(state), out(result), in(input), now(NowMs(input.vtime_ns)) {}
  const Model& m;
  State& s;
  StepResult& out;
  const Input& in;
  const int32_t now;    // the atom `now`, read from the input only
  uint64_t absent = 0;  // optional fields the input being folded does not have
  uint32_t next = 0;
  std::vector<int32_t> queue;  // internal events, FIFO
  size_t queue_head = 0;

  RequestId NextId() { return RequestId{in.seq, next++}; }

  // A guard that reads an absent optional field does not hold.
  bool Holds(const Expr& g, const int32_t* fields) const {
    if (g.field_mask & absent) return false;
    return g.empty() || Eval(g, s.values.data(), fields, now) != 0;
  }
  bool GuardHolds(const Transition& t, const int32_t* fields) const {
    if (t.is_else) {
      for (int32_t o : t.else_of) {
        if (Holds(m.transitions[o].guard, fields)) return false;
      }
      return true;
    }
    return Holds(t.guard, fields);
  }

  // Innermost-first selection over the active atomic states in [lo, hi), document order.
  int Select(int32_t event, const int32_t* fields, int32_t lo, int32_t hi,
             std::array<int32_t, kMaxSelected>* sel) const {
    int n = 0;
    for (int32_t w = lo >> 6; w <= (hi - 1) >> 6 && w < m.bitset_words; ++w) {
      uint64_t bits = s.active[w];
      while (bits) {
        int32_t st = (w << 6) + __builtin_ctzll(bits);
        bits &= bits - 1;
        if (st < lo || st >= hi) continue;
        SKind k = m.states[st].kind;
        if (k != SKind::kAtomic && k != SKind::kFinal) continue;
        for (int32_t a = st; a > 0; a = m.states[a].parent) {
          int32_t found = -1;
          for (int32_t ti : m.states[a].transitions) {
            const Transition& t = m.transitions[ti];
            if (t.event == event && GuardHolds(t, fields)) {
              found = ti;
              break;
            }
          }
          if (found < 0) continue;
          bool keep = n < kMaxSelected;
          for (int i = 0; i < n && keep; ++i) {
            if ((*sel)[i] == found) keep = false;
            const Transition& p = m.transitions[(*sel)[i]];
            const Transition& q = m.transitions[found];
            if (keep && p.target >= 0 && q.target >= 0) {
              // Exit sets conflict when one domain contains the other.
              int32_t pd = p.domain, qd = q.domain;
              bool overlap = (qd >= pd && qd < std::max(pd + 1, m.states[pd].end)) ||
                             (pd >= qd && pd < std::max(qd + 1, m.states[qd].end));
              if (overlap) keep = false;
            }
          }
          if (keep) (*sel)[n++] = found;
          break;
        }
      }
    }
    return n;
  }

  void RunOps(const std::vector<Op>& ops, const int32_t* fields) {
    for (const Op& op : ops) {
      switch (op.kind) {
        case OpKind::kSay: {
          Message msg;
          msg.id = NextId();
          FillText(m, m.texts[op.index], s.values.data(), fields, now, &msg.text);
          out.messages.push_back(std::move(msg));
          break;
        }
        case OpKind::kSet: {
          const TypeInfo& t = m.descriptors[op.index].type;
          int32_t v = Eval(op.expr, s.values.data(), fields, now);
          if (t.t == VType::kInt) v = std::clamp(v, t.min, t.max);
          if (t.t == VType::kSet) v &= t.max;
          s.values[op.index] = v;
          break;
        }
        case OpKind::kInvoke: {
          const Invoke& iv = m.invokes[op.index];
          ActionRequest r;
          r.id = NextId();
          r.action = m.actions[iv.action].name;
          FillArgs(m, iv.args, s.values.data(), fields, now, &r.args_json);
          r.deadline_vtime_ns = in.vtime_ns + iv.deadline_ns;
          Pending p{r.id, op.index, iv.owner, r.deadline_vtime_ns};
          auto pos =
              std::upper_bound(s.pending.begin(), s.pending.end(), p,
                               [](const Pending& a, const Pending& b) { return a.id < b.id; });
          s.pending.insert(pos, p);
          out.timers_armed.push_back({r.id, TimerKind::kDeadline, r.deadline_vtime_ns});
          out.requests.push_back(std::move(r));
          break;
        }
        case OpKind::kRaise:
          queue.push_back(op.index);
          break;
      }
    }
  }

  void ExitState(int32_t st) {
    const StateDef& d = m.states[st];
    RunOps(d.exit, nullptr);
    for (int32_t b : d.during) s.values[b] = 0;
    ClearBit(s.active, st);
  }

  void ExitDomain(int32_t domain) {
    int32_t lo = domain + 1, hi = m.states[domain].end;
    if (lo >= hi) return;
    for (int32_t w = (hi - 1) >> 6; w >= (lo >> 6); --w) {
      uint64_t bits = s.active[w];
      while (bits) {
        int32_t bit = 63 - __builtin_clzll(bits);
        bits &= ~(uint64_t{1} << bit);
        int32_t st = (w << 6) + bit;
        if (st >= lo && st < hi) ExitState(st);
      }
    }
  }

  // A request or timer made earlier in this same step is withdrawn from the outputs
  // instead of being reported as cancelled: the core never sees it.
  void Withdraw(RequestId id) {
    for (size_t i = 0; i < out.requests.size(); ++i) {
      if (out.requests[i].id == id) {
        out.requests.erase(out.requests.begin() + static_cast<std::ptrdiff_t>(i));
        break;
      }
    }
    for (size_t i = 0; i < out.timers_armed.size(); ++i) {
      if (out.timers_armed[i].id == id) {
        out.timers_armed.erase(out.timers_armed.begin() + static_cast<std::ptrdiff_t>(i));
        break;
      }
    }
  }

  // Drops pending requests and timers whose owner is no longer active.
  void CancelOrphans() {
    size_t k = 0;
    for (size_t i = 0; i < s.pending.size(); ++i) {
      if (TestBit(s.active, s.pending[i].owner)) {
        s.pending[k++] = s.pending[i];
      } else if (s.pending[i].id.seq == in.seq) {
        Withdraw(s.pending[i].id);
      } else {
        out.requests_cancelled.push_back(s.pending[i].id);
        out.timers_cancelled.push_back(s.pending[i].id);
      }
    }
    s.pending.resize(k);
    k = 0;
    for (size_t i = 0; i < s.timers.size(); ++i) {
      if (TestBit(s.active, s.timers[i].owner)) {
        s.timers[k++] = s.timers[i];
      } else if (s.timers[i].id.seq == in.seq) {
        Withdraw(s.timers[i].id);
      } else {
        out.timers_cancelled.push_back(s.timers[i].id);
      }
    }
    s.timers.resize(k);
  }

  bool RegionDone(int32_t region) const {
    for (int32_t c : m.states[region].children) {
      if (m.states[c].kind == SKind::kFinal && TestBit(s.active, c)) return true;
    }
    return false;
  }

  void EnterOne(int32_t st) {
    if (TestBit(s.active, st)) return;
    const StateDef& d = m.states[st];
    SetBit(s.active, st);
    for (int32_t b : d.during) s.values[b] = 1;
    for (int32_t ti : d.afters) {
      ArmedTimer t{NextId(), ti, st, in.vtime_ns + m.transitions[ti].after_ns};
      s.timers.push_back(t);  // ids grow within a step; sorted below
      out.timers_armed.push_back({t.id, TimerKind::kAfter, t.fire_at_vtime_ns});
    }
    RunOps(d.entry, nullptr);
    if (d.kind == SKind::kFinal) {
      int32_t p = d.parent;
      if (p == 0) {
        s.finished = true;
      } else {
        queue.push_back(m.states[p].done_event);
        const StateDef& pd = m.states[p];
        if (pd.region) {
          int32_t par = pd.parent;
          bool all = true;
          for (int32_t r : m.states[par].children) all = all && RegionDone(r);
          if (all) queue.push_back(m.states[par].done_event);
        }
      }
    }
  }

  void EnterDefault(int32_t st) {
    EnterOne(st);
    const StateDef& d = m.states[st];
    if (d.kind == SKind::kCompound) {
      EnterDefault(d.initial);
    } else if (d.kind == SKind::kParallel) {
      for (int32_t c : d.children) {
        if (!TestBit(s.active, c)) EnterDefault(c);
      }
    }
  }

  // Enters target and its ancestors below `domain`; regions of parallel ancestors that
  // the path does not cross are entered by default.
  void EnterPath(int32_t domain, int32_t target) {
    std::array<int32_t, 32> path;
    int n = 0;
    for (int32_t a = target; a != domain && a > 0 && n < 32; a = m.states[a].parent) path[n++] = a;
    for (int i = n - 1; i >= 1; --i) {
      int32_t a = path[i];
      EnterOne(a);
      if (m.states[a].kind == SKind::kParallel) {
        for (int32_t c : m.states[a].children) {
          if (c != path[i - 1] && !TestBit(s.active, c)) EnterDefault(c);
        }
      }
    }
    EnterDefault(target);
  }

  void Microstep(const int32_t* sel, int n, const int32_t* fields) {
    for (int i = 0; i < n; ++i) {
      const Transition& t = m.transitions[sel[i]];
      if (t.target >= 0) ExitDomain(t.domain);
    }
    CancelOrphans();
    for (int i = 0; i < n; ++i) {
      const Transition& t = m.transitions[sel[i]];
      out.taken.push_back({sel[i], t.source, t.target >= 0 ? t.target : t.source, t.event});
      RunOps(t.ops, fields);
    }
    for (int i = 0; i < n; ++i) {
      const Transition& t = m.transitions[sel[i]];
      if (t.target >= 0) EnterPath(t.domain, t.target);
    }
    std::sort(s.timers.begin(), s.timers.end(),
              [](const ArmedTimer& a, const ArmedTimer& b) { return a.id < b.id; });
  }

  void RunInternal() {
    int steps = 0;
    std::array<int32_t, kMaxSelected> sel;
    while (queue_head < queue.size()) {
      if (++steps > m.max_microsteps) {
        queue.clear();
        break;
      }
      int32_t ev = queue[queue_head++];
      int n = Select(ev, nullptr, 0, static_cast<int32_t>(m.states.size()), &sel);
      if (n > 0) Microstep(sel.data(), n, nullptr);
    }
    out.finished = s.finished;
  }
};

std::string ActiveList(const Model& m, const State& s) {
  std::string r;
  for (const auto& n : ActiveStates(m, s)) r += (r.empty() ? "" : ", ") + n;
  return r;
}

void Ignore(StepResult* out, std::string reason) {
  out->ignored = true;
  out->reason = std::move(reason);
}

}  // namespace

void StepResult::Clear() {
  ignored = false;
  reason.clear();
  taken.clear();
  requests.clear();
  messages.clear();
  timers_armed.clear();
  timers_cancelled.clear();
  requests_cancelled.clear();
  finished = false;
}

std::string ValueText(const Model& m, const TypeInfo& t, int32_t v) {
  switch (t.t) {
    case VType::kBool:
      return v ? "true" : "false";
    case VType::kInt:
      return std::to_string(v);
    case VType::kEnum:
      return v >= 0 && v < static_cast<int32_t>(m.domains[t.domain].values.size())
                 ? m.domains[t.domain].values[v]
                 : "?";
    case VType::kSet: {
      std::string r;
      const auto& vals = m.domains[t.domain].values;
      for (size_t i = 0; i < vals.size(); ++i) {
        if ((static_cast<uint32_t>(v) >> i) & 1u) r += (r.empty() ? "" : ", ") + vals[i];
      }
      return r.empty() ? "none" : r;
    }
  }
  return "?";
}

void AppendValueJson(const Model& m, const TypeInfo& t, int32_t v, std::string* out) {
  switch (t.t) {
    case VType::kBool:
      *out += v ? "true" : "false";
      return;
    case VType::kInt:
      *out += std::to_string(v);
      return;
    case VType::kEnum:
      *out += '"';
      *out += ValueText(m, t, v);
      *out += '"';
      return;
    case VType::kSet: {
      *out += '[';
      const auto& vals = m.domains[t.domain].values;
      bool first = true;
      for (size_t i = 0; i < vals.size(); ++i) {
        if ((static_cast<uint32_t>(v) >> i) & 1u) {
          if (!first) *out += ',';
          first = false;
          *out += '"';
          *out += vals[i];
          *out += '"';
        }
      }
      *out += ']';
      return;
    }
  }
}

nlohmann::json ValueJson(const Model& m, const TypeInfo& t, int32_t v) {
  std::string s;
  AppendValueJson(m, t, v, &s);
  return nlohmann::json::parse(s);
}

void FillText(const Model& m, const TextTemplate& t, const int32_t* values, const int32_t* fields,
              int32_t now_ms, std::string* out) {
  out->clear();
  for (const TextPart& p : t.parts) {
    if (p.expr.empty()) {
      *out += p.literal;
      continue;
    }
    int32_t v = Eval(p.expr, values, fields, now_ms);
    TypeInfo ty = p.expr.type;
    std::string text;
    bool have_text = false;
    for (const std::string& f : p.filters) {
      if (f == "count" && ty.t == VType::kSet) {
        v = __builtin_popcount(static_cast<uint32_t>(v));
        ty = {VType::kInt, -1, 0, 30};
      } else if ((f == "word" || f == "Word") && ty.t == VType::kInt) {
        text = v >= 0 && v <= 12 ? kWords[v] : std::to_string(v);
        if (f == "Word") text[0] = static_cast<char>(text[0] - 'a' + 'A');
        have_text = true;
      } else if (f.rfind("plural:", 0) == 0 && ty.t == VType::kInt) {
        size_t slash = f.find('/');
        text = v == 1 ? f.substr(7, slash - 7) : f.substr(slash + 1);
        have_text = true;
      } else if (f == "list" && ty.t == VType::kSet) {
        std::vector<std::string> items;
        const auto& vals = m.domains[ty.domain].values;
        for (size_t i = 0; i < vals.size(); ++i) {
          if ((static_cast<uint32_t>(v) >> i) & 1u) items.push_back(vals[i]);
        }
        text.clear();
        for (size_t i = 0; i < items.size(); ++i) {
          if (i) text += i + 1 == items.size() ? " and " : ", ";
          text += items[i];
        }
        if (items.empty()) text = "none";
        have_text = true;
      }
    }
    *out += have_text ? text : ValueText(m, ty, v);
  }
}

void FillArgs(const Model& m, const ArgsTemplate& a, const int32_t* values, const int32_t* fields,
              int32_t now_ms, std::string* out) {
  out->clear();
  for (size_t i = 0; i < a.pieces.size(); ++i) {
    *out += a.pieces[i];
    if (i >= a.holes.size()) break;
    const ArgsHole& h = a.holes[i];
    if (!h.group.empty()) {
      *out += '{';
      for (size_t k = 0; k < h.group.size(); ++k) {
        if (k) *out += ',';
        const Descriptor& d = m.descriptors[h.group[k]];
        *out += '"';
        *out += d.name;
        *out += "\":";
        AppendValueJson(m, d.type, values[h.group[k]], out);
      }
      *out += '}';
    } else {
      AppendValueJson(m, h.expr.type, Eval(h.expr, values, fields, now_ms), out);
    }
  }
}

bool ConvertFields(const Model& m, const std::vector<FieldDef>& defs, const nlohmann::json& in,
                   int32_t* out, uint64_t* absent, std::string* error) {
  *absent = 0;
  for (size_t i = 0; i < defs.size(); ++i) {
    const FieldDef& f = defs[i];
    const nlohmann::json* v = nullptr;
    if (in.is_object()) {
      auto it = in.find(f.name);
      if (it != in.end()) v = &*it;
    }
    if (!v || (v->is_null() && f.optional)) {  // null = absent for an optional field
      if (f.optional && i < 64) {
        out[i] = 0;
        *absent |= uint64_t{1} << i;
        continue;
      }
      *error = "field '" + f.name + "' is missing";
      return false;
    }
    switch (f.type.t) {
      case VType::kBool:
        if (!v->is_boolean()) {
          *error = "field '" + f.name + "' must be true or false";
          return false;
        }
        out[i] = v->get<bool>();
        break;
      case VType::kInt: {
        if (!v->is_number_integer()) {
          *error = "field '" + f.name + "' must be an integer";
          return false;
        }
        int64_t x = v->get<int64_t>();
        if (x < f.type.min || x > f.type.max) {
          *error = "field '" + f.name + "' must be in " + std::to_string(f.type.min) + ".." +
                   std::to_string(f.type.max);
          return false;
        }
        out[i] = static_cast<int32_t>(x);
        break;
      }
      case VType::kEnum: {
        const auto& vals = m.domains[f.type.domain].values;
        auto it = v->is_string()
                      ? std::find(vals.begin(), vals.end(), v->get_ref<const std::string&>())
                      : vals.end();
        if (it == vals.end()) {
          *error = "field '" + f.name + "' must be one of " +
                   ValueText(m, {VType::kSet, f.type.domain, 0, 0}, -1);
          return false;
        }
        out[i] = static_cast<int32_t>(it - vals.begin());
        break;
      }
      case VType::kSet: {
        const auto& vals = m.domains[f.type.domain].values;
        if (!v->is_array()) {
          *error = "field '" + f.name + "' must be a list";
          return false;
        }
        int32_t mask = 0;
        for (const auto& e : *v) {
          auto it = e.is_string()
                        ? std::find(vals.begin(), vals.end(), e.get_ref<const std::string&>())
                        : vals.end();
          if (it == vals.end()) {
            *error = "field '" + f.name + "' has a value outside " + m.domains[f.type.domain].name;
            return false;
          }
          mask |= int32_t{1} << (it - vals.begin());
        }
        out[i] = mask;
        break;
      }
    }
  }
  return true;
}

State InitialState(const Model& model) {
  State s;
  s.active.assign(static_cast<size_t>(model.bitset_words), 0);
  s.values.reserve(model.descriptors.size());
  for (const auto& d : model.descriptors) s.values.push_back(d.initial);
  return s;
}

void StepInPlace(const Model& m, State* state, const Input& in, StepResult* out) {
  out->Clear();
  State& s = *state;
  if (in.kind == InputKind::kStart) {
    if (s.started) return Ignore(out, "the run has already started");
    Ctx c(m, s, *out, in);
    s.started = true;
    SetBit(s.active, 0);
    c.EnterDefault(m.states[0].initial);
    std::sort(s.timers.begin(), s.timers.end(),
              [](const ArmedTimer& a, const ArmedTimer& b) { return a.id < b.id; });
    c.RunInternal();
    return;
  }
  if (!s.started) return Ignore(out, "the run has not started (fold a start input first)");
  if (s.finished) return Ignore(out, "the run has finished (a top-level final state is active)");

  std::array<int32_t, kMaxFields> fields{};
  std::array<int32_t, kMaxSelected> sel;
  Ctx c(m, s, *out, in);

  auto find_pending = [&](RequestId id) {
    auto it = std::lower_bound(s.pending.begin(), s.pending.end(), id,
                               [](const Pending& p, RequestId x) { return p.id < x; });
    return it != s.pending.end() && it->id == id ? it : s.pending.end();
  };
  auto branch = [&](std::vector<Pending>::iterator it, bool timeout, bool cancel_timer) {
    const Invoke& iv = m.invokes[it->invoke];
    RequestId id = it->id;
    s.pending.erase(it);
    if (cancel_timer) out->timers_cancelled.push_back(id);
    int32_t t = timeout ? iv.on_timeout : iv.on_failure;
    c.Microstep(&t, 1, nullptr);
    c.RunInternal();
  };

  switch (in.kind) {
    case InputKind::kActionResult: {
      auto it = find_pending(in.request_id);
      if (it == s.pending.end()) {
        return Ignore(out, "request " + ToString(in.request_id) +
                               " is not pending (late, duplicated, cancelled or unknown result)");
      }
      if (in.outcome != Outcome::kOk) return branch(it, in.outcome == Outcome::kTimeout, true);
      const Invoke& iv = m.invokes[it->invoke];
      const EventDef& ev = m.events[iv.event];
      std::string err;
      if (ev.fields.size() > kMaxFields) return Ignore(out, "too many result fields");
      if (!ConvertFields(m, ev.fields, in.fields, fields.data(), &c.absent, &err)) {
        return Ignore(out, "result of " + m.actions[iv.action].name + " (request " +
                               ToString(in.request_id) + "): " + err);
      }
      int32_t owner = it->owner;
      int n = c.Select(iv.event, fields.data(), owner, m.states[owner].end, &sel);
      if (n == 0) {
        return Ignore(out, "no transition of state " + std::string(StateName(m, owner)) +
                               " takes this result of " + m.actions[iv.action].name +
                               " (no guard holds); the request stays pending");
      }
      RequestId id = it->id;
      s.pending.erase(it);
      out->timers_cancelled.push_back(id);
      c.Microstep(sel.data(), n, fields.data());
      c.RunInternal();
      return;
    }
    case InputKind::kTimer: {
      auto tt = std::lower_bound(s.timers.begin(), s.timers.end(), in.request_id,
                                 [](const ArmedTimer& t, RequestId x) { return t.id < x; });
      if (tt != s.timers.end() && tt->id == in.request_id) {
        int32_t ti = tt->transition;
        s.timers.erase(tt);
        const Transition& t = m.transitions[ti];
        if (c.GuardHolds(t, nullptr)) c.Microstep(&ti, 1, nullptr);
        c.RunInternal();
        return;
      }
      auto it = find_pending(in.request_id);
      if (it != s.pending.end()) {
        if (in.vtime_ns < it->deadline_vtime_ns) {
          return Ignore(out,
                        "deadline timer " + ToString(in.request_id) + " fired before the deadline");
        }
        return branch(it, true, false);
      }
      return Ignore(out, "timer " + ToString(in.request_id) +
                             " is not armed (cancelled, already fired or unknown)");
    }
    default: {
      auto e = m.event_by_name.find(in.name);
      if (e == m.event_by_name.end() || m.events[e->second].kind != EventKind::kExternal) {
        return Ignore(out, "the model declares no input '" + in.name + "'");
      }
      const EventDef& ev = m.events[e->second];
      if (ev.input_kind != in.kind) {
        return Ignore(out, "input '" + in.name + "' is declared as " +
                               std::string(InputKindName(ev.input_kind)) + ", not " +
                               std::string(InputKindName(in.kind)));
      }
      std::string err;
      if (ev.fields.size() > kMaxFields) return Ignore(out, "too many input fields");
      if (!ConvertFields(m, ev.fields, in.fields, fields.data(), &c.absent, &err)) {
        return Ignore(out, "input '" + in.name + "': " + err);
      }
      int n = c.Select(e->second, fields.data(), 0, static_cast<int32_t>(m.states.size()), &sel);
      if (n == 0) {
        return Ignore(out, "no active state takes input '" + in.name +
                               "' now (active: " + ActiveList(m, s) + ")");
      }
      c.Microstep(sel.data(), n, fields.data());
      c.RunInternal();
      return;
    }
  }
}

StepOutput Step(const Model& model, const State& state, const Input& input) {
  StepOutput o{state, {}};
  StepInPlace(model, &o.state, input, &o.result);
  if (o.result.ignored) o.state = state;
  return o;
}

}  // namespace hrc::model
