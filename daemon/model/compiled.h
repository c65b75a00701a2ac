// daemon/model/compiled.h — the precompiled, integer-indexed form of a task model
// (private to daemon/model). The loader (loader.cc) builds it once; Step (step.cc) only
// reads it. Names are interned: states, events, descriptors, actions are indices.
//
// State indices are in document pre-order with index 0 the implicit root, so the proper
// descendants of state s are exactly the index range (s, end[s]).
#pragma once

#include <climits>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "daemon/model/model.h"

namespace hrc::model {

enum class VType : uint8_t { kBool, kInt, kEnum, kSet };

struct TypeInfo {
  VType t = VType::kBool;
  int32_t domain = -1;  // kEnum, kSet
  int32_t min = 0;      // kInt; kEnum 0; kSet 0
  int32_t max = 1;      // kInt; kEnum n-1; kSet (1<<n)-1
  friend bool operator==(const TypeInfo&, const TypeInfo&) = default;
};

struct Domain {
  std::string name;
  std::vector<std::string> values;
};

struct Descriptor {
  std::string name;
  TypeInfo type;
  int32_t initial = 0;
  std::string group;  // for $group:NAME in args
  std::string doc;
};

struct FieldDef {
  std::string name;
  TypeInfo type;
  bool optional = false;  // may be absent from the result/input (`optional: true`)
};

// Expressions: postfix code over an int32 stack. Operands read descriptors (state
// values), fields of the input being folded, or `now` (the input's virtual time in ms).
enum class Opc : uint8_t {
  kConst,
  kDesc,
  kField,
  kNow,
  kNot,
  kAnd,
  kOr,
  kEq,
  kNe,
  kLt,
  kLe,
  kGt,
  kGe,
  kIn,  // elem set -> bool
  kAddInt,
  kSubInt,
  kAddElem,
  kSubElem,
  kUnion,
  kMinus,
  kCount,
};
struct Instr {
  Opc op;
  int32_t arg = 0;
};
// A conjunct `descriptor == constant` or `result.field == constant` at the top-level && chain
// of a guard: the guard can only hold when that value is taken (used by the overlap check).
struct Pin {
  bool field = false;
  int32_t index = 0;
  int32_t value = 0;
};
struct Expr {
  std::vector<Instr> code;  // empty = constant true (guards)
  std::vector<Pin> pins;
  TypeInfo type;
  std::vector<int32_t> reads_desc;   // sorted, unique
  std::vector<int32_t> reads_field;  // sorted, unique
  uint64_t field_mask = 0;           // bit k: reads field k (k < 64)
  bool reads_now = false;            // reads the atom `now`
  bool empty() const { return code.empty(); }
};

// Message template: literal pieces and expressions with formatting filters.
struct TextPart {
  std::string literal;  // used when expr is empty
  Expr expr;
  std::vector<std::string> filters;  // "count", "word", "Word", "plural:a/b", "list"
};
struct TextTemplate {
  std::vector<TextPart> parts;
};

// Args JSON template: canonical text split at holes (pieces.size() == holes.size() + 1).
struct ArgsHole {
  Expr expr;                   // value of one typed expression, or
  std::vector<int32_t> group;  // a {descriptor name: value} object, names sorted
};
struct ArgsTemplate {
  std::vector<std::string> pieces;
  std::vector<ArgsHole> holes;
};

enum class ActionClass : uint8_t { kRecognition, kManipulation, kSpeech, kAllocation, kOther };

struct ActionDef {
  std::string name;
  ActionClass klass = ActionClass::kOther;
  int64_t deadline_ns = -1;  // default deadline; -1 = none declared
  std::vector<FieldDef> result;
};

struct Invoke {
  int32_t action = -1;
  ArgsTemplate args;
  int64_t deadline_ns = 0;
  int32_t event = -1;       // event raised by an ok result
  int32_t owner = -1;       // state whose exit cancels the request
  int32_t on_failure = -1;  // transition index
  int32_t on_timeout = -1;  // transition index
  int line = 0, col = 0;
};

enum class OpKind : uint8_t { kSay, kSet, kInvoke, kRaise };
struct Op {
  OpKind kind = OpKind::kSay;
  int32_t index = -1;  // kSay: template; kSet: descriptor; kInvoke: invoke; kRaise: event
  Expr expr;           // kSet value
};

enum class TransKind : uint8_t { kOn, kAfter, kFailure, kTimeout };
struct Transition {
  TransKind kind = TransKind::kOn;
  int32_t source = -1;
  int32_t event = -1;   // kOn: the event; kFailure/kTimeout: a synthetic "<action>.failure"
  int32_t target = -1;  // -1 = targetless (no exit, no entry)
  int32_t domain = 0;   // the state whose proper descendants are exited and re-entered
  int64_t after_ns = 0;
  bool is_else = false;
  std::vector<int32_t> else_of;  // kOn else: the sibling transitions it negates
  Expr guard;
  std::string guard_text;  // as written, for labels
  std::vector<Op> ops;
  int line = 0, col = 0;
};

enum class SKind : uint8_t { kAtomic, kCompound, kParallel, kFinal };
enum class SClass : uint8_t { kNone, kStatic, kDynamic };

struct StateDef {
  std::string id;     // full dotted path below the root, e.g. "assembly.robot.selecting"
  std::string local;  // last component
  SKind kind = SKind::kAtomic;
  SClass klass = SClass::kNone;
  int32_t parent = -1;
  int32_t end = 0;       // one past the last descendant
  int32_t initial = -1;  // compound: initial child
  std::vector<int32_t> children;
  std::vector<Op> entry, exit;
  std::vector<int32_t> transitions;  // kOn, document order
  std::vector<int32_t> afters;       // kAfter transitions
  std::vector<int32_t> during;       // bool descriptors true while active
  int32_t done_event = -1;           // compound/parallel: "done.state.<id>"
  bool region = false;               // a region of a parallel state
  std::string doc;
  int line = 0, col = 0;
};

enum class EventKind : uint8_t { kExternal, kActionResult, kInternal, kFailure };
struct EventDef {
  std::string name;
  EventKind kind = EventKind::kInternal;
  InputKind input_kind = InputKind::kHumanSignal;  // kExternal
  std::vector<FieldDef> fields;                    // external fields / action result
  int32_t action = -1;                             // kActionResult
};

class Model {
 public:
  Model() = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;
  Model(Model&&) = default;
  Model& operator=(Model&&) = default;

  std::string name;
  std::string source_name;
  std::string source_hash_hex;
  std::string tasks_text;  // the tasks_file's text, "" when none
  std::string source_hash_raw;  // 32 bytes
  std::vector<Domain> domains;
  std::vector<Descriptor> descriptors;
  std::vector<ActionDef> actions;
  std::vector<EventDef> events;
  std::vector<StateDef> states;  // [0] is the root
  std::vector<Transition> transitions;
  std::vector<Invoke> invokes;
  std::vector<TextTemplate> texts;
  std::unordered_map<std::string, int32_t> event_by_name;  // lookup only, never iterated
  std::unordered_map<std::string, int32_t> state_by_id;    // lookup only, never iterated
  int32_t bitset_words = 1;
  int max_microsteps = 10000;
  int edges = 0;
  int inputs_declared = 0;
};

// The atom `now`: the input's virtual time in whole milliseconds, rounded toward minus
// infinity (floor, also for negative times), clamped to the int32 range.
constexpr int32_t NowMs(int64_t vtime_ns) {
  int64_t q = vtime_ns / 1000000;
  if (vtime_ns % 1000000 < 0) --q;
  return q < INT32_MIN ? INT32_MIN : q > INT32_MAX ? INT32_MAX : static_cast<int32_t>(q);
}

// Expression evaluation over a state's descriptor values, the input's field values and
// the input's `now` (NowMs of its vtime). Int + and - saturate at the int32 range.
int32_t Eval(const Expr& e, const int32_t* values, const int32_t* fields, int32_t now_ms);
// Formats one value as text ("A, B" for sets) and as canonical JSON.
std::string ValueText(const Model& m, const TypeInfo& t, int32_t v);
void AppendValueJson(const Model& m, const TypeInfo& t, int32_t v, std::string* out);
nlohmann::json ValueJson(const Model& m, const TypeInfo& t, int32_t v);
// Fills a template / args with the values given.
void FillText(const Model& m, const TextTemplate& t, const int32_t* values, const int32_t* fields,
              int32_t now_ms, std::string* out);
void FillArgs(const Model& m, const ArgsTemplate& a, const int32_t* values, const int32_t* fields,
              int32_t now_ms, std::string* out);
// Converts an input's JSON fields to values of the declared fields; error text on failure.
// Fields the input has but the model does not declare are ignored. An `optional` field
// that is absent (or null) gets value 0 and its bit in *absent (bit k = defs[k], k < 64); any other
// absent field is an error. REQUIRES: defs.size() <= 64.
bool ConvertFields(const Model& m, const std::vector<FieldDef>& defs, const nlohmann::json& in,
                   int32_t* out, uint64_t* absent, std::string* error);

inline bool TestBit(const std::vector<uint64_t>& b, int32_t i) {
  return (b[static_cast<size_t>(i) >> 6] >> (i & 63)) & 1u;
}
inline void SetBit(std::vector<uint64_t>& b, int32_t i) {
  b[static_cast<size_t>(i) >> 6] |= uint64_t{1} << (i & 63);
}
inline void ClearBit(std::vector<uint64_t>& b, int32_t i) {
  b[static_cast<size_t>(i) >> 6] &= ~(uint64_t{1} << (i & 63));
}

}  // namespace hrc::model
