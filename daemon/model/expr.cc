// daemon/model/expr.cc — parser, type checker and evaluator of model expressions.
#include "daemon/model/expr.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <map>
#include <memory>
#include <optional>

namespace hrc::model {
namespace {

enum class AK { kInt, kBool, kNow, kName, kField, kCount, kSetLit, kNot, kBin };
struct Ast {
  AK kind = AK::kInt;
  int pos = 0;
  int32_t ival = 0;
  std::string name;                // kName, kField, kBin operator
  std::vector<std::string> items;  // kSetLit
  std::vector<std::unique_ptr<Ast>> kids;
};

struct Parser {
  explicit Parser(std::string_view text) : s(text) {}
  std::string_view s;
  size_t i = 0;
  std::string error;
  int err_pos = 0;
  int depth = 0;

  void Skip() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }
  bool Fail(const std::string& e, size_t at) {
    if (error.empty()) {
      error = e;
      err_pos = static_cast<int>(at);
    }
    return false;
  }
  static bool IdStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
  static bool IdChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
  std::string_view PeekWord() {
    Skip();
    size_t j = i;
    while (j < s.size() && IdChar(s[j])) ++j;
    return s.substr(i, j - i);
  }
  bool Eat(std::string_view tok) {
    Skip();
    if (s.substr(i, tok.size()) == tok) {
      // Word operators must end at a word boundary.
      if (IdChar(tok.back()) && i + tok.size() < s.size() && IdChar(s[i + tok.size()])) {
        return false;
      }
      i += tok.size();
      return true;
    }
    return false;
  }
  std::unique_ptr<Ast> Bin(std::string op, std::unique_ptr<Ast> a, std::unique_ptr<Ast> b,
                           int pos) {
    auto n = std::make_unique<Ast>();
    n->kind = AK::kBin;
    n->name = std::move(op);
    n->pos = pos;
    n->kids.push_back(std::move(a));
    n->kids.push_back(std::move(b));
    return n;
  }

  std::unique_ptr<Ast> ParseOr() {
    if (++depth > 40) {
      Fail("expression nested too deeply; split it", i);
      return nullptr;
    }
    auto a = ParseAnd();
    while (a) {
      Skip();
      int pos = static_cast<int>(i);
      if (Eat("||") || Eat("or")) {
        auto b = ParseAnd();
        if (!b) return nullptr;
        a = Bin("||", std::move(a), std::move(b), pos);
      } else {
        break;
      }
    }
    --depth;
    return a;
  }
  std::unique_ptr<Ast> ParseAnd() {
    auto a = ParseUnary();
    while (a) {
      Skip();
      int pos = static_cast<int>(i);
      if (Eat("&&") || Eat("and")) {
        auto b = ParseUnary();
        if (!b) return nullptr;
        a = Bin("&&", std::move(a), std::move(b), pos);
      } else {
        break;
      }
    }
    return a;
  }
  std::unique_ptr<Ast> ParseUnary() {
    Skip();
    int pos = static_cast<int>(i);
    if ((s.substr(i, 2) != "!=" && Eat("!")) || Eat("not")) {
      if (++depth > 40) {
        Fail("expression nested too deeply; split it", i);
        return nullptr;
      }
      auto a = ParseUnary();
      --depth;
      if (!a) return nullptr;
      auto n = std::make_unique<Ast>();
      n->kind = AK::kNot;
      n->pos = pos;
      n->kids.push_back(std::move(a));
      return n;
    }
    return ParseCmp();
  }
  std::unique_ptr<Ast> ParseCmp() {
    auto a = ParseSum();
    if (!a) return nullptr;
    Skip();
    int pos = static_cast<int>(i);
    static const char* kOps[] = {"==", "!=", "<=", ">=", "<", ">"};
    for (const char* op : kOps) {
      if (Eat(op)) {
        auto b = ParseSum();
        if (!b) return nullptr;
        return Bin(op, std::move(a), std::move(b), pos);
      }
    }
    size_t save = i;
    if (Eat("not")) {
      if (Eat("in")) {
        auto b = ParseSum();
        if (!b) return nullptr;
        auto in = Bin("in", std::move(a), std::move(b), pos);
        auto n = std::make_unique<Ast>();
        n->kind = AK::kNot;
        n->pos = pos;
        n->kids.push_back(std::move(in));
        return n;
      }
      i = save;
    }
    if (Eat("in")) {
      auto b = ParseSum();
      if (!b) return nullptr;
      return Bin("in", std::move(a), std::move(b), pos);
    }
    return a;
  }
  std::unique_ptr<Ast> ParseSum() {
    auto a = ParseAtom();
    while (a) {
      Skip();
      int pos = static_cast<int>(i);
      if (Eat("+")) {
        auto b = ParseAtom();
        if (!b) return nullptr;
        a = Bin("+", std::move(a), std::move(b), pos);
      } else if (Eat("-")) {
        auto b = ParseAtom();
        if (!b) return nullptr;
        a = Bin("-", std::move(a), std::move(b), pos);
      } else {
        break;
      }
    }
    return a;
  }
  std::unique_ptr<Ast> ParseAtom() {
    Skip();
    auto n = std::make_unique<Ast>();
    n->pos = static_cast<int>(i);
    if (i >= s.size()) {
      Fail("expression ends too early; complete it", i);
      return nullptr;
    }
    char c = s[i];
    if (std::isdigit(static_cast<unsigned char>(c))) {
      int64_t v = 0;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
        v = v * 10 + (s[i] - '0');
        if (v > 1000000000) {
          Fail("integer literal too large (limit 1e9)", n->pos);
          return nullptr;
        }
        ++i;
      }
      n->kind = AK::kInt;
      n->ival = static_cast<int32_t>(v);
      return n;
    }
    if (c == '(') {
      ++i;
      auto e = ParseOr();
      if (!e) return nullptr;
      if (!Eat(")")) {
        Fail("missing ')'", i);
        return nullptr;
      }
      return e;
    }
    if (c == '[') {
      ++i;
      n->kind = AK::kSetLit;
      Skip();
      if (Eat("]")) return n;
      while (true) {
        std::string_view w = PeekWord();
        if (w.empty() || !IdStart(w[0])) {
          Fail("expected a value name in the set literal", i);
          return nullptr;
        }
        n->items.emplace_back(w);
        i += w.size();
        if (Eat("]")) return n;
        if (!Eat(",")) {
          Fail("expected ',' or ']' in the set literal", i);
          return nullptr;
        }
      }
    }
    if (IdStart(c)) {
      std::string_view w = PeekWord();
      i += w.size();
      if (w == "true" || w == "false") {
        n->kind = AK::kBool;
        n->ival = w == "true";
        return n;
      }
      if (w == "now") {  // the input's virtual time in ms; a reserved name (loader.cc)
        n->kind = AK::kNow;
        return n;
      }
      if (w == "count" && Eat("(")) {
        n->kind = AK::kCount;
        auto e = ParseOr();
        if (!e) return nullptr;
        if (!Eat(")")) {
          Fail("missing ')' after count(", i);
          return nullptr;
        }
        n->kids.push_back(std::move(e));
        return n;
      }
      if (w == "result" && i < s.size() && s[i] == '.') {
        ++i;
        std::string_view f = PeekWord();
        if (f.empty() || !IdStart(f[0])) {
          Fail("expected a field name after 'result.'", i);
          return nullptr;
        }
        i += f.size();
        n->kind = AK::kField;
        n->name = std::string(f);
        return n;
      }
      n->kind = AK::kName;
      n->name = std::string(w);
      return n;
    }
    Fail(std::string("unexpected character '") + c + "'", i);
    return nullptr;
  }
};

struct Compiler {
  explicit Compiler(const ExprScope& scope) : sc(scope) {}
  const ExprScope& sc;
  std::string error;
  int err_pos = 0;
  bool needs_hint = false;
  std::map<const Ast*, Pin> pins;  // `var == const` comparison nodes

  void TopPins(const Ast& a, std::vector<Pin>* out) const {
    if (a.kind == AK::kBin && a.name == "&&") {
      TopPins(*a.kids[0], out);
      TopPins(*a.kids[1], out);
      return;
    }
    auto it = pins.find(&a);
    if (it != pins.end()) out->push_back(it->second);
  }

  bool Fail(const std::string& e, int pos) {
    if (error.empty()) {
      error = e;
      err_pos = pos;
    }
    return false;
  }
  std::string TN(const TypeInfo& t) { return TypeName(*sc.domains, t); }
  int32_t DomainSize(int32_t d) { return static_cast<int32_t>((*sc.domains)[d].values.size()); }
  std::optional<int32_t> ValueIndex(int32_t d, const std::string& name) {
    const auto& v = (*sc.domains)[d].values;
    for (size_t k = 0; k < v.size(); ++k) {
      if (v[k] == name) return static_cast<int32_t>(k);
    }
    return std::nullopt;
  }
  std::string ValueList(int32_t d) {
    std::string r;
    for (const auto& v : (*sc.domains)[d].values) r += (r.empty() ? "" : ", ") + v;
    return r;
  }

  // Emits code for `a` into `code`, sets *t. hint may be null.
  bool C(const Ast& a, const TypeInfo* hint, std::vector<Instr>* code, TypeInfo* t, Expr* ex) {
    switch (a.kind) {
      case AK::kInt:
        code->push_back({Opc::kConst, a.ival});
        *t = {VType::kInt, -1, a.ival, a.ival};
        return true;
      case AK::kBool:
        code->push_back({Opc::kConst, a.ival});
        *t = {VType::kBool, -1, 0, 1};
        return true;
      case AK::kNow:
        code->push_back({Opc::kNow, 0});
        *t = {VType::kInt, -1, INT32_MIN, INT32_MAX};
        ex->reads_now = true;
        return true;
      case AK::kName: {
        auto it = sc.desc_by_name->find(a.name);
        if (it != sc.desc_by_name->end()) {
          code->push_back({Opc::kDesc, it->second});
          *t = (*sc.descriptors)[it->second].type;
          ex->reads_desc.push_back(it->second);
          return true;
        }
        if (hint && (hint->t == VType::kEnum || hint->t == VType::kSet)) {
          auto v = ValueIndex(hint->domain, a.name);
          if (!v) {
            return Fail("'" + a.name + "' is neither a descriptor nor a value of " +
                            (*sc.domains)[hint->domain].name + " (" + ValueList(hint->domain) +
                            "); declare it or use one of those",
                        a.pos);
          }
          code->push_back({Opc::kConst, *v});
          *t = {VType::kEnum, hint->domain, 0, DomainSize(hint->domain) - 1};
          return true;
        }
        needs_hint = true;
        return Fail("unknown name '" + a.name +
                        "': not a declared descriptor, and no enum type here to read it as a "
                        "value; declare it under descriptors: or compare it with an enum",
                    a.pos);
      }
      case AK::kField: {
        if (sc.fields) {
          for (size_t k = 0; k < sc.fields->size(); ++k) {
            if ((*sc.fields)[k].name == a.name) {
              code->push_back({Opc::kField, static_cast<int32_t>(k)});
              *t = (*sc.fields)[k].type;
              ex->reads_field.push_back(static_cast<int32_t>(k));
              if (k < 64) ex->field_mask |= uint64_t{1} << k;
              return true;
            }
          }
        }
        std::string declared;
        if (sc.fields) {
          for (const auto& f : *sc.fields) declared += (declared.empty() ? "" : ", ") + f.name;
        }
        return Fail(
            "result." + a.name + " is not a declared field of " +
                (sc.fields_owner.empty() ? std::string("this input") : sc.fields_owner) +
                (declared.empty() ? " (it declares none)" : " (declared: " + declared + ")") +
                "; declare it under the action's result: or the input's fields:",
            a.pos);
      }
      case AK::kCount: {
        TypeInfo k;
        if (!C(*a.kids[0], nullptr, code, &k, ex)) return false;
        if (k.t != VType::kSet) return Fail("count() takes a set, got " + TN(k), a.pos);
        code->push_back({Opc::kCount, 0});
        *t = {VType::kInt, -1, 0, DomainSize(k.domain)};
        return true;
      }
      case AK::kSetLit: {
        if (!hint || (hint->t != VType::kSet && hint->t != VType::kEnum)) {
          needs_hint = true;
          return Fail(
              "a set literal needs a set type here (compare or combine it with a set "
              "descriptor)",
              a.pos);
        }
        int32_t mask = 0;
        for (const auto& item : a.items) {
          auto v = ValueIndex(hint->domain, item);
          if (!v) {
            return Fail("'" + item + "' is not a value of " + (*sc.domains)[hint->domain].name +
                            " (" + ValueList(hint->domain) + ")",
                        a.pos);
          }
          mask |= int32_t{1} << *v;
        }
        code->push_back({Opc::kConst, mask});
        *t = {VType::kSet, hint->domain, 0, (int32_t{1} << DomainSize(hint->domain)) - 1};
        return true;
      }
      case AK::kNot: {
        TypeInfo k;
        TypeInfo b{VType::kBool, -1, 0, 1};
        if (!C(*a.kids[0], &b, code, &k, ex)) return false;
        if (k.t != VType::kBool) return Fail("'!' takes a boolean, got " + TN(k), a.pos);
        code->push_back({Opc::kNot, 0});
        *t = b;
        return true;
      }
      case AK::kBin:
        return Binary(a, hint, code, t, ex);
    }
    return Fail("internal: unknown node", a.pos);
  }

  // Compiles both sides; if the left one needs a type hint, takes it from the right.
  bool Pair(const Ast& a, const TypeInfo* hint_left, std::vector<Instr>* code, TypeInfo* tl,
            TypeInfo* tr, Expr* ex, bool right_elem_of_left) {
    std::vector<Instr> cl, cr;
    Compiler trial(sc);
    Expr scratch;
    if (trial.C(*a.kids[0], hint_left, &cl, tl, &scratch)) {
      TypeInfo rh = *tl;
      if (right_elem_of_left && tl->t == VType::kSet) rh = {VType::kEnum, tl->domain, 0, 0};
      if (!C(*a.kids[1], &rh, &cr, tr, ex)) return false;
      cl.clear();
      C(*a.kids[0], hint_left, &cl, tl, ex);
    } else {
      if (!trial.needs_hint) return Fail(trial.error, trial.err_pos);
      if (!C(*a.kids[1], nullptr, &cr, tr, ex)) return false;
      if (!C(*a.kids[0], tr, &cl, tl, ex)) return false;
    }
    code->insert(code->end(), cl.begin(), cl.end());
    code->insert(code->end(), cr.begin(), cr.end());
    return true;
  }

  static bool IsLeaf(const Ast& a) {
    return a.kind == AK::kInt || a.kind == AK::kBool || a.kind == AK::kNow || a.kind == AK::kName ||
           a.kind == AK::kField || (a.kind == AK::kSetLit);
  }
  static bool IsSingle(const Ast& a) { return IsLeaf(*a.kids[0]) && IsLeaf(*a.kids[1]); }

  bool Binary(const Ast& a, const TypeInfo* hint, std::vector<Instr>* code, TypeInfo* t, Expr* ex) {
    const std::string& op = a.name;
    TypeInfo tl, tr;
    const TypeInfo kBool{VType::kBool, -1, 0, 1};
    if (op == "&&" || op == "||") {
      if (!C(*a.kids[0], &kBool, code, &tl, ex)) return false;
      if (!C(*a.kids[1], &kBool, code, &tr, ex)) return false;
      if (tl.t != VType::kBool || tr.t != VType::kBool) {
        return Fail("'" + op + "' takes booleans, got " + TN(tl) + " and " + TN(tr), a.pos);
      }
      code->push_back({op == "&&" ? Opc::kAnd : Opc::kOr, 0});
      *t = kBool;
      return true;
    }
    if (op == "in") {
      // elem in set: hint the element from the set.
      std::vector<Instr> cl, cr;
      Compiler trial(sc);
      Expr scratch;
      if (trial.C(*a.kids[1], nullptr, &cr, &tr, &scratch)) {
        cr.clear();
        C(*a.kids[1], nullptr, &cr, &tr, ex);
        if (tr.t != VType::kSet) {
          return Fail("'in' needs a set on its right, got " + TN(tr), a.pos);
        }
        TypeInfo eh{VType::kEnum, tr.domain, 0, 0};
        if (!C(*a.kids[0], &eh, &cl, &tl, ex)) return false;
      } else {
        if (!trial.needs_hint) return Fail(trial.error, trial.err_pos);
        if (!C(*a.kids[0], nullptr, &cl, &tl, ex)) return false;
        if (tl.t != VType::kEnum) {
          return Fail("'in' needs a value of an enum on its left, got " + TN(tl), a.pos);
        }
        TypeInfo sh{VType::kSet, tl.domain, 0, 0};
        if (!C(*a.kids[1], &sh, &cr, &tr, ex)) return false;
      }
      if (tl.t != VType::kEnum || tl.domain != tr.domain) {
        return Fail("'in' needs a value of " + (*sc.domains)[tr.domain].name +
                        " on its left, got " + TN(tl),
                    a.pos);
      }
      code->insert(code->end(), cl.begin(), cl.end());
      code->insert(code->end(), cr.begin(), cr.end());
      code->push_back({Opc::kIn, 0});
      *t = kBool;
      return true;
    }
    if (op == "+" || op == "-") {
      if (!Pair(a, hint, code, &tl, &tr, ex, true)) return false;
      bool plus = op == "+";
      if (tl.t == VType::kInt && tr.t == VType::kInt) {
        code->push_back({plus ? Opc::kAddInt : Opc::kSubInt, 0});
        *t = {VType::kInt, -1, INT32_MIN / 2, INT32_MAX / 2};
        return true;
      }
      if (tl.t == VType::kSet && tr.t == VType::kEnum && tl.domain == tr.domain) {
        code->push_back({plus ? Opc::kAddElem : Opc::kSubElem, 0});
        *t = tl;
        return true;
      }
      if (tl.t == VType::kSet && tr.t == VType::kSet && tl.domain == tr.domain) {
        code->push_back({plus ? Opc::kUnion : Opc::kMinus, 0});
        *t = tl;
        return true;
      }
      return Fail("'" + op + "' takes int and int, or a set and a value/set of its domain; got " +
                      TN(tl) + " and " + TN(tr),
                  a.pos);
    }
    // Comparisons.
    if (!Pair(a, nullptr, code, &tl, &tr, ex, false)) return false;
    bool eq = op == "==" || op == "!=";
    bool same =
        tl.t == tr.t && (tl.t == VType::kInt || tl.t == VType::kBool || tl.domain == tr.domain);
    if (!same || (!eq && tl.t != VType::kInt)) {
      return Fail("cannot compare " + TN(tl) + " " + op + " " + TN(tr) +
                      (eq ? "; compare values of one type" : "; '<' and friends take ints"),
                  a.pos);
    }
    if (op == "==" && code->size() >= 2) {
      const Instr& x = (*code)[code->size() - 2];
      const Instr& y = (*code)[code->size() - 1];
      auto var = [](const Instr& i) { return i.op == Opc::kDesc || i.op == Opc::kField; };
      // Only when each side is a single instruction (a variable and a constant).
      if (var(x) && y.op == Opc::kConst && IsSingle(a)) {
        pins[&a] = Pin{x.op == Opc::kField, x.arg, y.arg};
      } else if (x.op == Opc::kConst && var(y) && IsSingle(a)) {
        pins[&a] = Pin{y.op == Opc::kField, y.arg, x.arg};
      }
    }
    Opc o = op == "=="   ? Opc::kEq
            : op == "!=" ? Opc::kNe
            : op == "<"  ? Opc::kLt
            : op == "<=" ? Opc::kLe
            : op == ">"  ? Opc::kGt
                         : Opc::kGe;
    code->push_back({o, 0});
    *t = kBool;
    return true;
  }
};

int StackDepth(const std::vector<Instr>& code) {
  int d = 0, m = 0;
  for (const auto& in : code) {
    switch (in.op) {
      case Opc::kConst:
      case Opc::kDesc:
      case Opc::kField:
      case Opc::kNow:
        ++d;
        break;
      case Opc::kNot:
      case Opc::kCount:
        break;
      default:
        --d;
        break;
    }
    m = std::max(m, d);
  }
  return m;
}

int32_t Saturate(int64_t v) {
  return v < INT32_MIN ? INT32_MIN : v > INT32_MAX ? INT32_MAX : static_cast<int32_t>(v);
}

void SortUnique(std::vector<int32_t>* v) {
  std::sort(v->begin(), v->end());
  v->erase(std::unique(v->begin(), v->end()), v->end());
}

}  // namespace

std::string TypeName(const std::vector<Domain>& domains, const TypeInfo& t) {
  switch (t.t) {
    case VType::kBool:
      return "bool";
    case VType::kInt:
      return "int";
    case VType::kEnum:
      return "enum " + domains[t.domain].name;
    case VType::kSet:
      return "set of " + domains[t.domain].name;
  }
  return "?";
}

bool CompileExpr(std::string_view text, const ExprScope& scope, const TypeInfo* expect, Expr* out,
                 std::string* error, int* offset) {
  Parser p(text);
  auto ast = p.ParseOr();
  if (ast) {
    p.Skip();
    if (p.i != text.size()) {
      p.Fail("unexpected text '" + std::string(text.substr(p.i, 12)) +
                 "' after the expression; an operator is missing",
             p.i);
      ast.reset();
    }
  }
  if (!ast) {
    *error = p.error.empty() ? "cannot parse the expression" : p.error;
    *offset = p.err_pos;
    return false;
  }
  Compiler c(scope);
  Expr e;
  TypeInfo t;
  if (!c.C(*ast, expect, &e.code, &t, &e)) {
    *error = c.error;
    *offset = c.err_pos;
    return false;
  }
  if (StackDepth(e.code) > 32) {
    *error = "expression too large (stack deeper than 32); split it";
    *offset = 0;
    return false;
  }
  e.type = t;
  c.TopPins(*ast, &e.pins);
  SortUnique(&e.reads_desc);
  SortUnique(&e.reads_field);
  *out = std::move(e);
  return true;
}

int32_t Eval(const Expr& e, const int32_t* values, const int32_t* fields, int32_t now_ms) {
  int32_t st[40];
  int sp = 0;
  for (const Instr& in : e.code) {
    switch (in.op) {
      case Opc::kConst:
        st[sp++] = in.arg;
        break;
      case Opc::kDesc:
        st[sp++] = values[in.arg];
        break;
      case Opc::kField:
        st[sp++] = fields ? fields[in.arg] : 0;
        break;
      case Opc::kNow:
        st[sp++] = now_ms;
        break;
      case Opc::kNot:
        st[sp - 1] = !st[sp - 1];
        break;
      case Opc::kCount:
        st[sp - 1] = __builtin_popcount(static_cast<uint32_t>(st[sp - 1]));
        break;
      default: {
        int32_t b = st[--sp];
        int32_t& a = st[sp - 1];
        switch (in.op) {
          case Opc::kAnd:
            a = a && b;
            break;
          case Opc::kOr:
            a = a || b;
            break;
          case Opc::kEq:
            a = a == b;
            break;
          case Opc::kNe:
            a = a != b;
            break;
          case Opc::kLt:
            a = a < b;
            break;
          case Opc::kLe:
            a = a <= b;
            break;
          case Opc::kGt:
            a = a > b;
            break;
          case Opc::kGe:
            a = a >= b;
            break;
          case Opc::kIn:
            a = (static_cast<uint32_t>(b) >> a) & 1u;
            break;
          case Opc::kAddInt:
            a = Saturate(int64_t{a} + b);
            break;
          case Opc::kSubInt:
            a = Saturate(int64_t{a} - b);
            break;
          case Opc::kAddElem:
            a = a | static_cast<int32_t>(uint32_t{1} << b);
            break;
          case Opc::kSubElem:
            a = a & ~static_cast<int32_t>(uint32_t{1} << b);
            break;
          case Opc::kUnion:
            a = a | b;
            break;
          case Opc::kMinus:
            a = a & ~b;
            break;
          default:
            break;
        }
      }
    }
  }
  return e.code.empty() ? 1 : st[0];
}

}  // namespace hrc::model
