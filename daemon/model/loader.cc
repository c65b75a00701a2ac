// daemon/model/loader.cc — YAML task model -> validated, precompiled Model.
//
// Passes: parse (yaml_tree) -> expand for_each templates over the tasks file ->
// declarations (domains, descriptors, inputs, actions) -> state tree (pre-order indices)
// -> events (inputs, invoke results, raised, done.state.*) -> transitions, ops, guards ->
// checks (else, overlap over finite domains, control-state reachability, a way to a
// final state). Every error carries file:line:column; docs/task-models.md lists them.
#include <algorithm>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cell/cell.h"
#include "daemon/model/digest.h"
#include "daemon/model/loader_internal.h"
#include "daemon/model/model.h"

namespace hrc::model {

Result<std::shared_ptr<const Model>> Loader::Load(std::string_view text) {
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

Result<std::shared_ptr<const Model>> Loader::Finish() {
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

bool Loader::LoadTasks(const YNode& tf, std::string* text) {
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
      Error(tf,
            "cannot read tasks_file '" + path + "'; check the path (relative to the model file)");
      return false;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    *text = ss.str();
  }
  if (std::string at = FirstInvalidUtf8(*text); !at.empty()) {
    Error(tf, "tasks_file " + path + ":" + at + ": this byte is not valid UTF-8; save it as UTF-8");
    return false;
  }
  // The one parser of tasks files (cell/cell.h, docs/cell.md): the allocation plugin and
  // the cell description read the same fields with the same checks.
  auto parsed = cell::ParseTasks(*text, path);
  if (!parsed.ok()) {
    Error(tf, "tasks_file " + parsed.status().message() + " (docs/allocation.md)");
    return false;
  }
  if (parsed->tasks.empty()) {
    Error(tf, "tasks_file " + path + " has no tasks: list; see docs/allocation.md");
    return false;
  }
  std::set<std::string> ids;
  int index = 0;
  for (const cell::TaskSpec& t : parsed->tasks) {
    TaskVars tv;
    tv.vars["id"] = t.id;
    tv.vars["name"] = t.name;
    tv.vars["branch"] = t.branch;
    tv.vars["instruction"] = t.instruction;
    tv.vars["human_only"] = t.human_only ? "true" : "false";
    tv.vars["index"] = std::to_string(++index);
    for (const std::string& p : t.after) {
      if (!ids.count(p)) {
        Error(tf, "tasks_file " + path + ":" + std::to_string(t.line) + ": task " + t.id +
                      " comes after '" + p +
                      "', which is not listed before it; list tasks in a precedence order");
        return false;
      }
      tv.after.push_back(p);
    }
    ids.insert(t.id);
    for (const cell::Subtask& sub : t.subtasks) {
      for (const cell::Elementary& e : sub.elementary) {
        StepVars sv;
        sv.vars["kind"] = e.kind;
        sv.vars["object"] = e.object;
        sv.vars["target"] = e.target;
        sv.vars["subtask"] = sub.name;
        sv.vars["index"] = std::to_string(tv.steps.size());
        sv.vars["state"] = "s" + std::to_string(tv.steps.size()) + "_" + sv.vars["kind"];
        tv.steps.push_back(std::move(sv));
      }
    }
    for (size_t k = 0; k < tv.steps.size(); ++k) {
      tv.steps[k].vars["next"] =
          k + 1 < tv.steps.size() ? tv.steps[k + 1].vars["state"] : std::string("finished");
    }
    tasks_.push_back(std::move(tv));  // ParseTasks refuses a task without elementary tasks
  }
  return true;
}

bool Loader::Subst(YNode* n, const TaskVars* task, const StepVars* step) {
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
bool Loader::Expand(YNode* n, const TaskVars* task, const StepVars* step, int depth) {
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

void Loader::Compile(const YNode& root) {
  CheckKeys(root,
            {"version", "model", "doc", "tasks_file", "domains", "descriptors", "inputs", "actions",
             "initial", "states", "max_microsteps"},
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
