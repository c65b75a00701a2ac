// daemon/model/yaml_tree.h — a small owned YAML tree with source positions (private to
// daemon/model). yaml-cpp parses; we copy into this tree so that template expansion
// (for_each over the tasks file) keeps the line:column of the template it came from,
// and so that no yaml-cpp exception escapes past the loader.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hrc::model {

struct YEntry;

struct YNode {
  enum class Kind { kNull, kScalar, kSeq, kMap };
  Kind kind = Kind::kNull;
  std::string scalar;
  std::vector<YNode> seq;
  std::vector<YEntry> map;  // keys are scalars; document order
  int line = 0, col = 0;    // 1-based; 0 = synthesised
  bool quoted = false;      // a quoted scalar: its text starts at col + 1

  bool is_map() const { return kind == Kind::kMap; }
  bool is_seq() const { return kind == Kind::kSeq; }
  bool is_scalar() const { return kind == Kind::kScalar; }
  bool is_null() const { return kind == Kind::kNull; }
  const YNode* Find(std::string_view key) const;
};

// One mapping entry (a struct, not std::pair: pair<YNode, YNode> inside YNode would be an
// incomplete type).
struct YEntry {
  YNode first;   // the key
  YNode second;  // the value
};

// Parses YAML text into a tree. Bounds: 200,000 nodes, depth 64 (aliases are expanded,
// so a "billion laughs" document is refused by the node bound). On error returns false
// and sets *error to "<line>:<col>: what" (no file prefix).
bool ParseYaml(std::string_view text, YNode* out, std::string* error);

}  // namespace hrc::model
