// daemon/model/loader.cc — YAML task model -> validated, precompiled Model.
//
// Passes: parse (yaml_tree) -> expand for_each templates over the tasks file ->
// declarations (domains, descriptors, inputs, actions) -> state tree (pre-order indices)
// -> events (inputs, invoke results, raised, done.state.*) -> transitions, ops, guards ->
// checks (else, overlap over finite domains, control-state reachability, a way to a
// final state). Every error carries file:line:column; docs/task-models.md lists them.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "daemon/model/compiled.h"
#include "daemon/model/digest.h"
#include "daemon/model/expr.h"
#include "daemon/model/yaml_tree.h"

namespace hrc::model {
namespace {

std::string FirstInvalidUtf8(std::string_view text);  // defined at the end

constexpr size_t kMaxErrors = 20;
constexpr uint64_t kMaxOverlapCombos = uint64_t{1} << 20;

struct Err {
  int line, col;
  std::string msg;
};

// ---------------------------------------------------------------------------------------
// Tasks file and template expansion

struct StepVars {
  std::map<std::string, std::string> vars;
};
struct TaskVars {
  std::map<std::string, std::string> vars;
  std::vector<std::string> after;
  std::vector<StepVars> steps;
};

class Loader {
 public:
  Loader(std::string source_name, std::string base_dir,
         std::optional<std::string> tasks_text = std::nullopt)
      : source_(std::move(source_name)),
        base_dir_(std::move(base_dir)),
        given_tasks_(std::move(tasks_text)) {}

  Result<std::shared_ptr<const Model>> Load(std::string_view text) {
    m_ = std::make_shared<Model>();
    m_->source_name = source_;
    std::string hashed(text);
    YNode root;
    std::string perr;
    if (!ParseYaml(text, &root, &perr)) {
      return InvalidArgument(source_ + ":" + perr + "; fix the YAML syntax");
    }
    if (!root.is_map()) {
      return InvalidArgument(source_ +
                             ":1:1: a model file is a mapping (version:, model:, "
                             "states: ...); start from docs/task-models.md");
    }
    if (const YNode* tf = root.Find("tasks_file")) {
      std::string tasks_text;
      if (!LoadTasks(*tf, &tasks_text)) return Finish();
      hashed += '\0';
      hashed += tasks_text;
      m_->tasks_text = tasks_text;
    }
    if (!errs_.empty()) return Finish();
    if (!Expand(&root, nullptr, nullptr, 0)) return Finish();
    m_->source_hash_raw = digest::Sha256Raw(hashed);
    m_->source_hash_hex = digest::Hex(m_->source_hash_raw);
    Compile(root);
    return Finish();
  }

 private:
  std::string source_, base_dir_;
  std::optional<std::string> given_tasks_;  // replaces reading the tasks_file
  std::shared_ptr<Model> m_;
  std::vector<Err> errs_;
  std::vector<TaskVars> tasks_;
  std::string tasks_source_;
  std::unordered_map<std::string, int32_t> desc_by_name_;
  std::unordered_map<std::string, int32_t> domain_by_name_;
  std::unordered_map<std::string, int32_t> action_by_name_;
  std::vector<const YNode*> state_nodes_;  // per state index
  std::string prescan_error_;

  void Error(const YNode& at, std::string msg) { Error(at.line, at.col, std::move(msg)); }
  void Error(int line, int col, std::string msg) { errs_.push_back({line, col, std::move(msg)}); }

  Result<std::shared_ptr<const Model>> Finish() {
    if (errs_.empty()) return std::shared_ptr<const Model>(m_);
    std::stable_sort(errs_.begin(), errs_.end(), [](const Err& a, const Err& b) {
      return a.line != b.line ? a.line < b.line : a.col < b.col;
    });
    std::string msg;
    for (size_t i = 0; i < errs_.size() && i < kMaxErrors; ++i) {
      if (i) msg += '\n';
      msg += source_ + ":" + std::to_string(errs_[i].line) + ":" + std::to_string(errs_[i].col) +
             ": " + errs_[i].msg;
    }
    if (errs_.size() > kMaxErrors) {
      msg += "\n(" + std::to_string(errs_.size() - kMaxErrors) + " more errors)";
    }
    return InvalidArgument(msg);
  }

  static std::string Str(const YNode* n) { return n && n->is_scalar() ? n->scalar : ""; }

  bool LoadTasks(const YNode& tf, std::string* text) {
    if (!tf.is_scalar() || tf.scalar.empty()) {
      Error(tf, "tasks_file: must be a path; e.g. tasks_file: ../cells/crusher/tasks.yaml");
      return false;
    }
    std::string path = tf.scalar;
    if (path[0] != '/' && !base_dir_.empty()) path = base_dir_ + "/" + path;
    if (given_tasks_) {
      *text = *given_tasks_;
    } else {
      std::ifstream f(path, std::ios::binary);
      if (!f) {
        Error(tf, "cannot read tasks_file '" + path +
                      "'; check the path (relative to the model file)");
        return false;
      }
      std::stringstream ss;
      ss << f.rdbuf();
      *text = ss.str();
    }
    if (std::string at = FirstInvalidUtf8(*text); !at.empty()) {
      Error(tf,
            "tasks_file " + path + ":" + at + ": this byte is not valid UTF-8; save it as UTF-8");
      return false;
    }
    YNode root;
    std::string perr;
    if (!ParseYaml(*text, &root, &perr)) {
      Error(tf, "tasks_file " + path + ":" + perr);
      return false;
    }
    const YNode* tasks = root.Find("tasks");
    if (!tasks || !tasks->is_seq() || tasks->seq.empty()) {
      Error(tf, "tasks_file " + path + " has no tasks: list; see docs/allocation.md");
      return false;
    }
    std::set<std::string> ids;
    int index = 0;
    for (const YNode& t : tasks->seq) {
      TaskVars tv;
      std::string id = Str(t.Find("id"));
      if (id.empty() || !ids.insert(id).second) {
        Error(tf, "tasks_file " + path + ":" + std::to_string(t.line) +
                      ": a task without id or with a duplicate id '" + id + "'");
        return false;
      }
      tv.vars["id"] = id;
      tv.vars["name"] = Str(t.Find("name"));
      tv.vars["branch"] = Str(t.Find("branch"));
      tv.vars["instruction"] = Str(t.Find("instruction"));
      std::string ho = Str(t.Find("human_only"));
      tv.vars["human_only"] = ho == "true" ? "true" : "false";
      tv.vars["index"] = std::to_string(++index);
      if (const YNode* a = t.Find("after"); a && a->is_seq()) {
        for (const YNode& p : a->seq) {
          if (!ids.count(p.scalar)) {
            Error(tf, "tasks_file " + path + ":" + std::to_string(p.line) + ": task " + id +
                          " comes after '" + p.scalar +
                          "', which is not listed before it; list tasks in a precedence order");
            return false;
          }
          tv.after.push_back(p.scalar);
        }
      }
      if (const YNode* st = t.Find("subtasks"); st && st->is_seq()) {
        for (const YNode& sub : st->seq) {
          const YNode* el = sub.Find("elementary");
          if (!el || !el->is_seq()) continue;
          for (const YNode& e : el->seq) {
            StepVars sv;
            sv.vars["kind"] = Str(e.Find("kind"));
            sv.vars["object"] = Str(e.Find("object"));
            sv.vars["target"] = Str(e.Find("target"));
            sv.vars["subtask"] = Str(sub.Find("name"));
            sv.vars["index"] = std::to_string(tv.steps.size());
            sv.vars["state"] = "s" + std::to_string(tv.steps.size()) + "_" + sv.vars["kind"];
            tv.steps.push_back(std::move(sv));
          }
        }
      }
      for (size_t k = 0; k < tv.steps.size(); ++k) {
        tv.steps[k].vars["next"] =
            k + 1 < tv.steps.size() ? tv.steps[k + 1].vars["state"] : std::string("finished");
      }
      if (tv.steps.empty()) {
        Error(tf, "tasks_file " + path + ": task " + id + " has no elementary tasks");
        return false;
      }
      tasks_.push_back(std::move(tv));
    }
    return true;
  }

  bool Subst(YNode* n, const TaskVars* task, const StepVars* step) {
    if (n->is_scalar()) {
      std::string& s = n->scalar;
      size_t pos = 0;
      while ((pos = s.find("${", pos)) != std::string::npos) {
        size_t end = s.find('}', pos);
        if (end == std::string::npos) {
          Error(*n, "unterminated ${ in a template; write ${task.id} or ${step.state}");
          return false;
        }
        std::string var = s.substr(pos + 2, end - pos - 2);
        std::string val;
        bool ok = false;
        if (var.rfind("task.", 0) == 0 && task) {
          std::string k = var.substr(5);
          if (k.rfind("after_all:", 0) == 0) {
            std::string pat = k.substr(10);
            for (const auto& p : task->after) {
              std::string one = pat;
              for (size_t q = 0; (q = one.find('%', q)) != std::string::npos; q += p.size()) {
                one.replace(q, 1, p);
              }
              val += (val.empty() ? "" : " && ") + one;
            }
            if (val.empty()) val = "true";
            ok = true;
          } else if (auto it = task->vars.find(k); it != task->vars.end()) {
            val = it->second;
            ok = true;
          }
        } else if (var.rfind("step.", 0) == 0 && step) {
          if (auto it = step->vars.find(var.substr(5)); it != step->vars.end()) {
            val = it->second;
            ok = true;
          }
        }
        if (!ok) {
          Error(*n, "unknown template variable ${" + var +
                        "}; inside for_each: task use ${task.id|name|branch|instruction|index|"
                        "human_only|after_all:PATTERN}, inside for_each: step ${step.kind|object|"
                        "target|subtask|index|state|next}");
          return false;
        }
        s.replace(pos, end - pos + 1, val);
        pos += val.size();
      }
      return true;
    }
    for (auto& c : n->seq) {
      if (!Subst(&c, task, step)) return false;
    }
    for (auto& [k, v] : n->map) {
      if (!Subst(&k, task, step) || !Subst(&v, task, step)) return false;
    }
    return true;
  }

  // Expands every sequence item {for_each: task|step, in: tasks|task.steps, items: [...]}.
  bool Expand(YNode* n, const TaskVars* task, const StepVars* step, int depth) {
    if (depth > 8 && n->is_seq()) {
      // for_each nests at most task -> step; deeper nesting only recurses into data.
    }
    if (n->is_map()) {
      for (auto& [k, v] : n->map) {
        if (!Expand(&v, task, step, depth)) return false;
      }
      return true;
    }
    if (!n->is_seq()) return true;
    std::vector<YNode> out;
    for (YNode& item : n->seq) {
      const YNode* fe = item.Find("for_each");
      if (!fe) {
        if (!Expand(&item, task, step, depth)) return false;
        out.push_back(std::move(item));
        continue;
      }
      const YNode* in = item.Find("in");
      const YNode* items = item.Find("items");
      if (!items || !items->is_seq()) {
        Error(item, "for_each needs items: [...] (the list to copy per element)");
        return false;
      }
      std::string var = Str(fe), coll = Str(in);
      if (var == "task" && coll == "tasks") {
        if (tasks_.empty()) {
          Error(item, "for_each: task needs tasks_file: at the top of the model");
          return false;
        }
        for (const TaskVars& t : tasks_) {
          for (const YNode& tmpl : items->seq) {
            YNode copy = tmpl;
            if (!Expand(&copy, &t, nullptr, depth + 1)) return false;
            if (!Subst(&copy, &t, nullptr)) return false;
            if (copy.is_seq()) {
              for (auto& c : copy.seq) out.push_back(std::move(c));
            } else {
              out.push_back(std::move(copy));
            }
          }
        }
      } else if (var == "step" && coll == "task.steps" && task) {
        for (const StepVars& s : task->steps) {
          for (const YNode& tmpl : items->seq) {
            YNode copy = tmpl;
            if (!Subst(&copy, task, &s)) return false;
            out.push_back(std::move(copy));
          }
        }
      } else {
        Error(item, "for_each: '" + var + "' in: '" + coll +
                        "' is not supported; use for_each: task, in: tasks (top level) or "
                        "for_each: step, in: task.steps (inside a task template)");
        return false;
      }
      if (out.size() > 100000) {
        Error(item, "template expansion too large");
        return false;
      }
    }
    n->seq = std::move(out);
    return true;
  }

  // ---------------------------------------------------------------------------------------
  // Declarations

  bool ParseDuration(const YNode& n, int64_t* ns) {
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

  bool CheckKeys(const YNode& n, std::initializer_list<std::string_view> allowed,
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

  static bool IsIdent(const std::string& s) {
    if (s.empty() || !(isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
    for (char c : s) {
      if (!(isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    }
    return true;
  }

  int32_t AddDomain(const YNode& at, const std::string& name, const YNode& values) {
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
  bool ParseType(const YNode& n, const std::string& owner, TypeInfo* t) {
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

  bool ParseValue(const YNode& n, const TypeInfo& t, const std::string& owner, int32_t* v) {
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

  void Declarations(const YNode& root) {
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
  bool Optional(const YNode& n, const std::string& owner) {
    const YNode* o = n.is_map() ? n.Find("optional") : nullptr;
    if (!o) return false;
    if (o->scalar != "true" && o->scalar != "false") {
      Error(*o, owner + ": optional: is true or false");
      return false;
    }
    return o->scalar == "true";
  }

  static ActionClass DefaultClass(const std::string& name) {
    if (name.rfind("perception.", 0) == 0) return ActionClass::kRecognition;
    if (name.rfind("motion.", 0) == 0) return ActionClass::kManipulation;
    if (name == "speech.say") return ActionClass::kSpeech;
    if (name == "allocation.allocate") return ActionClass::kAllocation;
    return ActionClass::kOther;
  }
  static bool KnownKind(const std::string& name) {
    return (name.rfind("perception.", 0) == 0 && name.size() > 11) ||
           (name.rfind("motion.", 0) == 0 && name.size() > 7) || name == "speech.say" ||
           name == "allocation.allocate";
  }

  int32_t AddEvent(EventDef e) {
    int32_t idx = static_cast<int32_t>(m_->events.size());
    m_->event_by_name[e.name] = idx;
    m_->events.push_back(std::move(e));
    return idx;
  }

  int32_t ActionIndex(const YNode& at, const std::string& name) {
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
  void Prescan(const YNode& n) {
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

  // ---------------------------------------------------------------------------------------
  // States

  void BuildStates(const YNode& list, int32_t parent, const std::string prefix, int depth) {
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

  void ResolveInitials() {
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

  bool IsAncestor(int32_t a, int32_t s) const {  // a is a proper ancestor of s
    return a < s && s < m_->states[a].end;
  }

  int32_t ResolveState(const YNode& at, const std::string& name, int32_t from) {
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

  int32_t TransDomain(int32_t source, int32_t target) {
    // Least common compound ancestor (proper ancestor of both; a self-transition exits and
    // re-enters its source). The root (0) is compound.
    for (int32_t a = m_->states[source].parent; a >= 0; a = m_->states[a].parent) {
      if (IsAncestor(a, target) && m_->states[a].kind != SKind::kParallel) return a;
    }
    return 0;
  }

  // ---------------------------------------------------------------------------------------
  // Ops, templates, args

  ExprScope Scope(int32_t event) {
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

  bool CompileAt(const YNode& at, const std::string& text, int32_t event, const TypeInfo* expect,
                 Expr* out, const std::string& what) {
    std::string err;
    int off = 0;
    if (!CompileExpr(text, Scope(event), expect, out, &err, &off)) {
      // Scalars on one line: the column of the offending character.
      Error(at.line, at.col + (at.quoted ? 1 : 0) + off, what + ": " + err);
      return false;
    }
    return true;
  }

  int32_t CompileText(const YNode& at, const std::string& text, int32_t event) {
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

  bool ArgsToJson(const YNode& n, int32_t event, nlohmann::json* out,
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

  static std::string Marker(size_t k) { return "\"\\u0001HOLE" + std::to_string(k) + "\\u0001\""; }

  bool CompileArgs(const YNode* n, int32_t event, ArgsTemplate* a) {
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
  int32_t Branch(const YNode* spec, TransKind kind, int32_t owner, int32_t action,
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

  void CompileOps(const YNode& list, int32_t event, int32_t owner, std::vector<Op>* ops) {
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
          bool compatible =
              op.expr.type.t == dt.t &&
              (dt.t == VType::kInt || dt.t == VType::kBool || op.expr.type.domain == dt.domain);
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

  // ---------------------------------------------------------------------------------------
  // Transitions

  int32_t ResolveEvent(const YNode& at, const std::string& name, int32_t source) {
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

  void CompileState(int32_t si) {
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

  // ---------------------------------------------------------------------------------------
  // Checks

  struct Var {
    bool field;
    int32_t index;  // descriptor or field; -1: the atom now (cur indexes now_samples)
    TypeInfo type;
  };

  void CheckElseAndOverlap() {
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
  void CheckOptionalReads() {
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

  static uint64_t DomainCount(const TypeInfo& t) {
    return static_cast<uint64_t>(int64_t{t.max} - t.min + 1);
  }

  void CheckPair(int32_t ia, int32_t ib, std::vector<int32_t>* values,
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
      vars.push_back(
          {false, -1, {VType::kInt, -1, 0, static_cast<int32_t>(now_samples.size()) - 1}});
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

  void CheckReachability() {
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

  void Compile(const YNode& root) {
    CheckKeys(root,
              {"version", "model", "doc", "tasks_file", "domains", "descriptors", "inputs",
               "actions", "initial", "states", "max_microsteps"},
              "the model");
    if (Str(root.Find("version")) != "1") {
      const YNode* v = root.Find("version");
      Error(v ? *v : root, "version: must be 1 (the format of docs/task-models.md)");
    }
    m_->name = Str(root.Find("model"));
    if (m_->name.empty()) Error(root, "model: NAME is missing");
    Declarations(root);
    const YNode* states = root.Find("states");
    if (!states) {
      Error(root, "states: is missing; a model needs at least one state and a final state");
      return;
    }
    StateDef rootdef;
    rootdef.kind = SKind::kCompound;
    rootdef.id = "";
    rootdef.local = "";
    m_->states.push_back(rootdef);
    state_nodes_.push_back(&root);
    BuildStates(*states, 0, "", 0);
    m_->states[0].end = static_cast<int32_t>(m_->states.size());
    if (!errs_.empty()) return;
    ResolveInitials();
    for (size_t i = 1; i < m_->states.size(); ++i) {
      if (m_->states[i].kind == SKind::kCompound || m_->states[i].kind == SKind::kParallel) {
        EventDef e;
        e.name = "done.state." + m_->states[i].id;
        e.kind = EventKind::kInternal;
        m_->states[i].done_event = AddEvent(std::move(e));
      }
    }
    Prescan(*states);
    if (!errs_.empty()) return;
    for (size_t i = 1; i < m_->states.size(); ++i) CompileState(static_cast<int32_t>(i));
    if (!errs_.empty()) return;
    CheckElseAndOverlap();
    CheckOptionalReads();
    CheckReachability();
    m_->bitset_words = static_cast<int32_t>((m_->states.size() + 63) / 64);
    if (const YNode* ms = root.Find("max_microsteps")) {
      try {
        m_->max_microsteps = std::max(1, std::min(1000000, std::stoi(ms->scalar)));
      } catch (...) {
        Error(*ms, "max_microsteps: must be an integer");
      }
    }
    int edges = 0;
    for (const auto& t : m_->transitions) {
      (void)t;
      ++edges;
    }
    m_->edges = edges;
  }
};

// Empty when `text` is valid UTF-8; else "line:col" (1-based) of the first bad byte.
// Every name and message of a model ends up in JSON (step records, model.get), and
// nlohmann refuses to dump invalid UTF-8, so the loader refuses it up front.
std::string FirstInvalidUtf8(std::string_view text) {
  int line = 1, col = 1;
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    bool ok = n != 0 && i + n <= text.size() && !(n == 2 && c < 0xC2) && !(c > 0xF4);
    for (size_t k = 1; ok && k < n; ++k) {
      ok = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
    }
    if (ok && n == 3) {  // no overlong forms, no surrogates
      const auto c1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(c == 0xE0 && c1 < 0xA0) && !(c == 0xED && c1 >= 0xA0);
    }
    if (ok && n == 4) {  // no overlong forms, nothing above U+10FFFF
      const auto c1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(c == 0xF0 && c1 < 0x90) && !(c == 0xF4 && c1 >= 0x90);
    }
    if (!ok) return std::to_string(line) + ":" + std::to_string(col);
    if (c == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
    i += n;
  }
  return "";
}

}  // namespace

const std::string& TasksText(const Model& model) { return model.tasks_text; }
const std::string& SourceHash(const Model& model) { return model.source_hash_hex; }

Result<std::shared_ptr<const Model>> LoadModelText(std::string_view text,
                                                   std::string_view source_name,
                                                   const std::string& base_dir,
                                                   const std::optional<std::string>& tasks_text) {
  if (std::string at = FirstInvalidUtf8(text); !at.empty()) {
    return InvalidArgument(std::string(source_name) + ":" + at +
                           ": this byte is not valid UTF-8; save the model file as UTF-8");
  }
  Loader l{std::string(source_name), base_dir, tasks_text};
  return l.Load(text);
}

Result<std::shared_ptr<const Model>> LoadModelFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return NotFound(path + ": cannot read the model file; check the path");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string dir = ".";
  if (auto slash = path.rfind('/'); slash != std::string::npos) dir = path.substr(0, slash);
  if (dir.empty()) dir = "/";
  return LoadModelText(ss.str(), path, dir);
}

}  // namespace hrc::model
