// daemon/model/expr.h — the guard/update expression language of task models (private).
// Grammar and typing rules: docs/task-models.md, "Expressions". Compiled once at load
// into postfix code (compiled.h Expr); evaluated by Eval() without allocation.
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "daemon/model/compiled.h"

namespace hrc::model {

struct ExprScope {
  const std::vector<Domain>* domains = nullptr;
  const std::vector<Descriptor>* descriptors = nullptr;
  const std::unordered_map<std::string, int32_t>* desc_by_name = nullptr;
  const std::vector<FieldDef>* fields = nullptr;  // result/input fields; null = none
  std::string fields_owner;                       // for messages: "input task_done"
};

// Compiles `text`. `expect` (optional) is the wanted type, used to resolve bare enum
// value names and set literals. On error returns false with *error (what and how to fix)
// and *offset (0-based byte offset into text where it went wrong).
bool CompileExpr(std::string_view text, const ExprScope& scope, const TypeInfo* expect, Expr* out,
                 std::string* error, int* offset);

std::string TypeName(const std::vector<Domain>& domains, const TypeInfo& t);

}  // namespace hrc::model
