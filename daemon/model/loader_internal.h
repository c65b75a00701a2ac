// daemon/model/loader_internal.h — private to daemon/model: the loader of a YAML task model
// (class Loader) and what its files share. loader.cc: the passes in order, the tasks file
// and for_each expansion, the public LoadModel*; loader_decls.cc: domains, descriptors,
// inputs and actions; loader_states.cc: the state tree and the transitions of each state;
// loader_ops.cc: expressions, ops, args templates and invoke branches; loader_checks.cc:
// else and overlap, optional reads, reachability. Errors: docs/task-models.md.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "daemon/model/compiled.h"
#include "daemon/model/expr.h"
#include "daemon/model/yaml_tree.h"

namespace hrc::model {

// Empty when `text` is valid UTF-8; else "line:col" (1-based) of the first bad byte.
// Every name and message of a model ends up in JSON (step records, model.get), and
// nlohmann refuses to dump invalid UTF-8, so the loader refuses it up front.
std::string FirstInvalidUtf8(std::string_view text);  // defined in loader.cc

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

  Result<std::shared_ptr<const Model>> Load(std::string_view text);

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

  Result<std::shared_ptr<const Model>> Finish();

  static std::string Str(const YNode* n) { return n && n->is_scalar() ? n->scalar : ""; }

  bool LoadTasks(const YNode& tf, std::string* text);

  bool Subst(YNode* n, const TaskVars* task, const StepVars* step);

  bool Expand(YNode* n, const TaskVars* task, const StepVars* step, int depth);

  // ---------------------------------------------------------------------------------------
  // Declarations

  bool ParseDuration(const YNode& n, int64_t* ns);

  bool CheckKeys(const YNode& n, std::initializer_list<std::string_view> allowed,
                 std::string_view what);

  static bool IsIdent(const std::string& s);

  int32_t AddDomain(const YNode& at, const std::string& name, const YNode& values);

  bool ParseType(const YNode& n, const std::string& owner, TypeInfo* t);

  bool ParseValue(const YNode& n, const TypeInfo& t, const std::string& owner, int32_t* v);

  void Declarations(const YNode& root);

  bool Optional(const YNode& n, const std::string& owner);

  static ActionClass DefaultClass(const std::string& name);
  static bool KnownKind(const std::string& name);

  int32_t AddEvent(EventDef e);

  int32_t ActionIndex(const YNode& at, const std::string& name);

  void Prescan(const YNode& n);

  // ---------------------------------------------------------------------------------------
  // States

  void BuildStates(const YNode& list, int32_t parent, const std::string prefix, int depth);

  void ResolveInitials();

  bool IsAncestor(int32_t a, int32_t s) const {  // a is a proper ancestor of s
    return a < s && s < m_->states[a].end;
  }

  int32_t ResolveState(const YNode& at, const std::string& name, int32_t from);

  int32_t TransDomain(int32_t source, int32_t target);

  // ---------------------------------------------------------------------------------------
  // Ops, templates, args

  ExprScope Scope(int32_t event);

  bool CompileAt(const YNode& at, const std::string& text, int32_t event, const TypeInfo* expect,
                 Expr* out, const std::string& what);

  int32_t CompileText(const YNode& at, const std::string& text, int32_t event);

  bool ArgsToJson(const YNode& n, int32_t event, nlohmann::json* out, std::vector<ArgsHole>* holes);

  static std::string Marker(size_t k) { return "\"\\u0001HOLE" + std::to_string(k) + "\\u0001\""; }

  bool CompileArgs(const YNode* n, int32_t event, ArgsTemplate* a);

  int32_t Branch(const YNode* spec, TransKind kind, int32_t owner, int32_t action, const YNode& at);

  void CompileOps(const YNode& list, int32_t event, int32_t owner, std::vector<Op>* ops);

  // ---------------------------------------------------------------------------------------
  // Transitions

  int32_t ResolveEvent(const YNode& at, const std::string& name, int32_t source);

  void CompileState(int32_t si);

  // ---------------------------------------------------------------------------------------
  // Checks

  struct Var {
    bool field;
    int32_t index;  // descriptor or field; -1: the atom now (cur indexes now_samples)
    TypeInfo type;
  };

  void CheckElseAndOverlap();

  void CheckOptionalReads();

  static uint64_t DomainCount(const TypeInfo& t);

  void CheckPair(int32_t ia, int32_t ib, std::vector<int32_t>* values,
                 std::vector<int32_t>* fields);

  void CheckReachability();

  void Compile(const YNode& root);
};

}  // namespace hrc::model
