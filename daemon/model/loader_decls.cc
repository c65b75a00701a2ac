// daemon/model/loader_decls.cc — the loader's declarations pass: durations, keys, domains,
// types and values, the descriptors, inputs and actions of a model, and the events that
// invokes and raises produce (Prescan). Errors: docs/task-models.md.
#include <algorithm>
#include <cctype>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "daemon/model/loader_internal.h"

namespace hrc::model {

bool Loader::ParseDuration(const YNode& n, int64_t* ns) {
  const std::string& s = n.scalar;
  size_t i = 0;
  int64_t whole = 0, frac = 0, frac_div = 1;
  if (!n.is_scalar() || s.empty() || !isdigit(static_cast<unsigned char>(s[0]))) goto bad;
  while (i < s.size() && isdigit(static_cast<unsigned char>(s[i]))) {
    whole = whole * 10 + (s[i++] - '0');
    if (whole > 1000000000) goto bad;
  }
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && isdigit(static_cast<unsigned char>(s[i]))) {
      if (frac_div < 1000000000) {
        frac = frac * 10 + (s[i] - '0');
        frac_div *= 10;
      }
      ++i;
    }
  }
  {
    std::string unit = s.substr(i);
    int64_t mul = 0;
    if (unit == "ns")
      mul = 1;
    else if (unit == "us")
      mul = 1000;
    else if (unit == "ms")
      mul = 1000000;
    else if (unit == "s")
      mul = 1000000000;
    else if (unit == "min")
      mul = 60000000000;
    else
      goto bad;
    if (whole > (int64_t{1} << 62) / mul) goto bad;
    *ns = whole * mul + frac * mul / frac_div;
    return true;
  }
bad:
  Error(n, "'" + s + "' is not a duration; write e.g. 500ms, 10s, 1.5s or 2min");
  return false;
}

bool Loader::CheckKeys(const YNode& n, std::initializer_list<std::string_view> allowed,
                       std::string_view what) {
  bool ok = true;
  for (const auto& [k, v] : n.map) {
    if (std::find(allowed.begin(), allowed.end(), k.scalar) == allowed.end()) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      Error(k, "unknown key '" + k.scalar + "' in " + std::string(what) + "; allowed: " + list);
      ok = false;
    }
  }
  return ok;
}

bool Loader::IsIdent(const std::string& s) {
  if (s.empty() || !(isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

int32_t Loader::AddDomain(const YNode& at, const std::string& name, const YNode& values) {
  Domain d;
  d.name = name;
  if (values.is_scalar() && values.scalar == "$tasks") {
    if (tasks_.empty()) {
      Error(values, "domain $tasks needs tasks_file:");
      return -1;
    }
    for (const auto& t : tasks_) {
      if (t.vars.at("id") == "now") {
        Error(values, "domain " + name +
                          ": a task id 'now' clashes with the atom now (the "
                          "input's virtual time in ms); rename the task in the tasks file");
        return -1;
      }
      d.values.push_back(t.vars.at("id"));
    }
  } else if (values.is_seq() && !values.seq.empty()) {
    for (const YNode& v : values.seq) {
      if (!v.is_scalar() || !IsIdent(v.scalar)) {
        Error(v, "a domain value must be a name (letters, digits, _)");
        return -1;
      }
      if (v.scalar == "now") {
        Error(v, "domain " + name +
                     ": 'now' is reserved (the atom now is the input's "
                     "virtual time in ms); rename the value");
        return -1;
      }
      if (std::find(d.values.begin(), d.values.end(), v.scalar) != d.values.end()) {
        Error(v, "duplicate value '" + v.scalar + "' in domain " + name + "; remove one");
        return -1;
      }
      d.values.push_back(v.scalar);
    }
  } else {
    Error(values.line ? values : at, "domain " + name + " needs a non-empty list of values");
    return -1;
  }
  if (domain_by_name_.count(name)) {
    Error(at, "duplicate domain '" + name + "'; rename one");
    return -1;
  }
  int32_t idx = static_cast<int32_t>(m_->domains.size());
  domain_by_name_[name] = idx;
  m_->domains.push_back(std::move(d));
  return idx;
}

// {type: bool|int|enum|set, min, max, of, values}
bool Loader::ParseType(const YNode& n, const std::string& owner, TypeInfo* t) {
  if (!n.is_map()) {
    Error(n, owner + ": a type is a mapping, e.g. {type: bool} or {type: enum, of: position}");
    return false;
  }
  std::string ty = Str(n.Find("type"));
  if (ty == "bool") {
    *t = {VType::kBool, -1, 0, 1};
    return true;
  }
  if (ty == "int") {
    const YNode* mn = n.Find("min");
    const YNode* mx = n.Find("max");
    if (!mn || !mx) {
      Error(n, owner + ": an int needs min: and max: (finite domains)");
      return false;
    }
    try {
      int64_t a = std::stoll(mn->scalar), b = std::stoll(mx->scalar);
      if (a > b || a < -2000000000 || b > 2000000000) {
        Error(n, owner + ": int range must satisfy -2e9 <= min <= max <= 2e9");
        return false;
      }
      *t = {VType::kInt, -1, static_cast<int32_t>(a), static_cast<int32_t>(b)};
      return true;
    } catch (...) {
      Error(n, owner + ": min: and max: must be integers");
      return false;
    }
  }
  if (ty == "enum" || ty == "set") {
    int32_t d = -1;
    if (const YNode* of = n.Find("of")) {
      auto it = domain_by_name_.find(of->scalar);
      if (it == domain_by_name_.end()) {
        Error(*of, owner + ": unknown domain '" + of->scalar + "'; declare it under domains:");
        return false;
      }
      d = it->second;
    } else if (const YNode* vals = n.Find("values")) {
      d = AddDomain(n, owner, *vals);
      if (d < 0) return false;
    } else {
      Error(n, owner + ": an " + ty + " needs of: DOMAIN or values: [...]");
      return false;
    }
    int32_t size = static_cast<int32_t>(m_->domains[d].values.size());
    if (ty == "set" && size > 30) {
      Error(n, owner + ": a set's domain may have at most 30 values");
      return false;
    }
    *t = ty == "enum" ? TypeInfo{VType::kEnum, d, 0, size - 1}
                      : TypeInfo{VType::kSet, d, 0, (int32_t{1} << size) - 1};
    return true;
  }
  Error(n, owner + ": type must be bool, int, enum or set (got '" + ty + "')");
  return false;
}

bool Loader::ParseValue(const YNode& n, const TypeInfo& t, const std::string& owner, int32_t* v) {
  auto fail = [&](const std::string& want) {
    Error(n, owner + ": initial value must be " + want);
    return false;
  };
  switch (t.t) {
    case VType::kBool:
      if (n.scalar == "true")
        *v = 1;
      else if (n.scalar == "false")
        *v = 0;
      else
        return fail("true or false");
      return true;
    case VType::kInt:
      try {
        size_t used = 0;
        long long x = std::stoll(n.scalar, &used);
        if (used != n.scalar.size() || x < t.min || x > t.max) throw 0;
        *v = static_cast<int32_t>(x);
        return true;
      } catch (...) {
        return fail("an integer in " + std::to_string(t.min) + ".." + std::to_string(t.max));
      }
    case VType::kEnum: {
      const auto& vals = m_->domains[t.domain].values;
      auto it = std::find(vals.begin(), vals.end(), n.scalar);
      if (it == vals.end()) return fail("one of the values of " + m_->domains[t.domain].name);
      *v = static_cast<int32_t>(it - vals.begin());
      return true;
    }
    case VType::kSet: {
      if (!n.is_seq()) return fail("a list of values of " + m_->domains[t.domain].name);
      const auto& vals = m_->domains[t.domain].values;
      *v = 0;
      for (const YNode& e : n.seq) {
        auto it = std::find(vals.begin(), vals.end(), e.scalar);
        if (it == vals.end()) return fail("a list of values of " + m_->domains[t.domain].name);
        *v |= int32_t{1} << (it - vals.begin());
      }
      return true;
    }
  }
  return false;
}

void Loader::Declarations(const YNode& root) {
  if (const YNode* d = root.Find("domains")) {
    if (!d->is_map()) Error(*d, "domains: is a mapping NAME: [values]");
    for (const auto& [k, v] : d->map) {
      if (!IsIdent(k.scalar)) Error(k, "domain name must be an identifier");
      AddDomain(k, k.scalar, v);
    }
  }
  if (const YNode* ds = root.Find("descriptors")) {
    // A mapping NAME: {type...} or a list of {id: NAME, type...} (the list form is what
    // for_each templates produce).
    std::vector<std::pair<const YNode*, const YNode*>> list;
    if (ds->is_map()) {
      for (const auto& [k, v] : ds->map) list.emplace_back(&k, &v);
    } else if (ds->is_seq()) {
      for (const YNode& item : ds->seq) {
        const YNode* id = item.Find("id");
        if (!id) {
          Error(item, "a descriptor in list form needs id:");
          continue;
        }
        list.emplace_back(id, &item);
      }
    } else {
      Error(*ds, "descriptors: is a mapping NAME: {type: ...} or a list of {id: ...}");
    }
    for (auto [k, v] : list) {
      const std::string& name = k->scalar;
      if (!IsIdent(name) || name == "result" || name == "true" || name == "false" ||
          name == "count" || name == "now") {
        Error(*k, "descriptor name '" + name +
                      "' must be an identifier other than result, "
                      "true, false, count, now (now is the input's virtual time in ms)");
        continue;
      }
      if (desc_by_name_.count(name)) {
        Error(*k, "duplicate descriptor '" + name + "'; rename or remove one");
        continue;
      }
      if (v->is_map()) {
        CheckKeys(*v, {"id", "type", "min", "max", "of", "values", "initial", "group", "doc"},
                  "descriptor " + name);
      }
      Descriptor d;
      d.name = name;
      if (!ParseType(*v, "descriptor " + name, &d.type)) continue;
      d.initial = d.type.t == VType::kInt ? d.type.min : 0;
      if (const YNode* init = v->Find("initial")) {
        if (!ParseValue(*init, d.type, "descriptor " + name, &d.initial)) continue;
      }
      d.group = Str(v->Find("group"));
      d.doc = Str(v->Find("doc"));
      desc_by_name_[name] = static_cast<int32_t>(m_->descriptors.size());
      m_->descriptors.push_back(std::move(d));
    }
  }
  if (const YNode* acts = root.Find("actions")) {
    if (!acts->is_map()) Error(*acts, "actions: is a mapping ACTION: {class, deadline, result}");
    for (const auto& [k, v] : acts->map) {
      if (action_by_name_.count(k.scalar)) {
        Error(k, "duplicate action '" + k.scalar + "'");
        continue;
      }
      ActionDef a;
      a.name = k.scalar;
      a.klass = DefaultClass(a.name);
      if (v.is_map()) {
        CheckKeys(v, {"class", "deadline", "result", "doc"}, "action " + a.name);
        if (const YNode* c = v.Find("class")) {
          static const std::pair<const char*, ActionClass> kClasses[] = {
              {"recognition", ActionClass::kRecognition},
              {"manipulation", ActionClass::kManipulation},
              {"speech", ActionClass::kSpeech},
              {"allocation", ActionClass::kAllocation},
              {"other", ActionClass::kOther}};
          bool found = false;
          for (auto [n, cl] : kClasses) {
            if (c->scalar == n) {
              a.klass = cl;
              found = true;
            }
          }
          if (!found) {
            Error(*c,
                  "action class must be recognition, manipulation, speech, allocation or "
                  "other");
          }
        }
        if (const YNode* dl = v.Find("deadline")) ParseDuration(*dl, &a.deadline_ns);
        if (const YNode* r = v.Find("result")) {
          if (!r->is_map()) {
            Error(*r, "result: is a mapping FIELD: {type: ...}");
          } else {
            for (const auto& [fk, fv] : r->map) {
              FieldDef f;
              f.name = fk.scalar;
              if (!IsIdent(f.name)) {
                Error(fk, "field name must be an identifier");
                continue;
              }
              f.optional = Optional(fv, "result field " + f.name);
              if (ParseType(fv, "result field " + f.name, &f.type)) a.result.push_back(f);
            }
          }
        }
      } else if (!v.is_null()) {
        Error(v, "action " + a.name + ": expected a mapping {class, deadline, result}");
      }
      action_by_name_[a.name] = static_cast<int32_t>(m_->actions.size());
      m_->actions.push_back(std::move(a));
    }
  }
  if (const YNode* ins = root.Find("inputs")) {
    if (!ins->is_map()) Error(*ins, "inputs: is a mapping NAME: {kind, fields}");
    for (const auto& [k, v] : ins->map) {
      EventDef e;
      e.name = k.scalar;
      e.kind = EventKind::kExternal;
      if (m_->event_by_name.count(e.name)) {
        Error(k, "duplicate input '" + e.name + "'");
        continue;
      }
      std::string kind = Str(v.Find("kind"));
      if (kind == "human_signal")
        e.input_kind = InputKind::kHumanSignal;
      else if (kind == "operator")
        e.input_kind = InputKind::kOperator;
      else if (kind == "observation")
        e.input_kind = InputKind::kObservation;
      else {
        Error(v.line ? v : k,
              "input " + e.name + ": kind must be human_signal, operator or observation");
        continue;
      }
      if (v.is_map()) CheckKeys(v, {"kind", "fields", "doc"}, "input " + e.name);
      if (const YNode* fs = v.Find("fields"); fs && fs->is_map()) {
        for (const auto& [fk, fv] : fs->map) {
          FieldDef f;
          f.name = fk.scalar;
          f.optional = Optional(fv, "field " + f.name);
          if (ParseType(fv, "field " + f.name, &f.type)) e.fields.push_back(f);
        }
      }
      AddEvent(std::move(e));
      ++m_->inputs_declared;
    }
  }
}

// `optional: true` in a field's type: the result/input may lack the field.
bool Loader::Optional(const YNode& n, const std::string& owner) {
  const YNode* o = n.is_map() ? n.Find("optional") : nullptr;
  if (!o) return false;
  if (o->scalar != "true" && o->scalar != "false") {
    Error(*o, owner + ": optional: is true or false");
    return false;
  }
  return o->scalar == "true";
}

ActionClass Loader::DefaultClass(const std::string& name) {
  if (name.rfind("perception.", 0) == 0) return ActionClass::kRecognition;
  if (name.rfind("motion.", 0) == 0) return ActionClass::kManipulation;
  if (name == "speech.say") return ActionClass::kSpeech;
  if (name == "allocation.allocate") return ActionClass::kAllocation;
  return ActionClass::kOther;
}

bool Loader::KnownKind(const std::string& name) {
  return (name.rfind("perception.", 0) == 0 && name.size() > 11) ||
         (name.rfind("motion.", 0) == 0 && name.size() > 7) || name == "speech.say" ||
         name == "allocation.allocate";
}

int32_t Loader::AddEvent(EventDef e) {
  int32_t idx = static_cast<int32_t>(m_->events.size());
  m_->event_by_name[e.name] = idx;
  m_->events.push_back(std::move(e));
  return idx;
}

int32_t Loader::ActionIndex(const YNode& at, const std::string& name) {
  auto it = action_by_name_.find(name);
  if (it != action_by_name_.end()) return it->second;
  if (!KnownKind(name)) {
    Error(at, "unknown action kind '" + name +
                  "'; use perception.*, motion.*, speech.say, allocation.allocate or declare "
                  "it under actions:");
    return -1;
  }
  ActionDef a;
  a.name = name;
  a.klass = DefaultClass(name);
  int32_t idx = static_cast<int32_t>(m_->actions.size());
  action_by_name_[name] = idx;
  m_->actions.push_back(std::move(a));
  return idx;
}

// Registers the events that invokes and raises produce, before transitions are compiled.
void Loader::Prescan(const YNode& n) {
  if (n.is_map()) {
    if (const YNode* inv = n.Find("invoke"); inv && inv->is_scalar()) {
      int32_t a = ActionIndex(*inv, inv->scalar);
      if (a >= 0) {
        std::string ev = n.Find("as") ? Str(n.Find("as")) : inv->scalar;
        auto it = m_->event_by_name.find(ev);
        if (it == m_->event_by_name.end()) {
          EventDef e;
          e.name = ev;
          e.kind = EventKind::kActionResult;
          e.action = a;
          e.fields = m_->actions[a].result;
          AddEvent(std::move(e));
        } else if (m_->events[it->second].kind != EventKind::kActionResult ||
                   m_->events[it->second].action != a) {
          Error(*inv, "event name '" + ev +
                          "' of this invoke is already used by another "
                          "input or action; give the invoke a distinct as: NAME");
        }
      }
    }
    if (const YNode* r = n.Find("raise"); r && r->is_scalar()) {
      if (!m_->event_by_name.count(r->scalar)) {
        EventDef e;
        e.name = r->scalar;
        e.kind = EventKind::kInternal;
        AddEvent(std::move(e));
      }
    }
    for (const auto& [k, v] : n.map) Prescan(v);
  } else if (n.is_seq()) {
    for (const auto& c : n.seq) Prescan(c);
  }
}

}  // namespace hrc::model
