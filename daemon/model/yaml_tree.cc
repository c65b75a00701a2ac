// daemon/model/yaml_tree.cc — yaml-cpp into the owned YNode tree, bounded.
#include "daemon/model/yaml_tree.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <exception>
#include <string>

namespace hrc::model {
namespace {

constexpr int kMaxNodes = 200000;
constexpr int kMaxDepth = 64;

struct Converter {
  int nodes = 0;
  std::string error;

  bool Convert(const YAML::Node& in, YNode* out, int depth) {
    if (++nodes > kMaxNodes) {
      error = "document too large (more than 200000 nodes after expanding aliases)";
      return false;
    }
    const YAML::Mark m = in.Mark();
    out->line = m.line >= 0 ? m.line + 1 : 0;
    out->col = m.column >= 0 ? m.column + 1 : 0;
    if (depth > kMaxDepth) {
      error = "nesting deeper than 64 levels";
      return false;
    }
    switch (in.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        out->kind = YNode::Kind::kNull;
        return true;
      case YAML::NodeType::Scalar:
        out->kind = YNode::Kind::kScalar;
        out->scalar = in.Scalar();
        out->quoted = in.Tag() == "!";
        return true;
      case YAML::NodeType::Sequence:
        out->kind = YNode::Kind::kSeq;
        for (const auto& item : in) {
          out->seq.emplace_back();
          if (!Convert(item, &out->seq.back(), depth + 1)) return false;
        }
        return true;
      case YAML::NodeType::Map:
        out->kind = YNode::Kind::kMap;
        for (const auto& kv : in) {
          YNode key, value;
          if (!Convert(kv.first, &key, depth + 1)) return false;
          if (!key.is_scalar()) {
            error = std::to_string(key.line) + ":" + std::to_string(key.col) +
                    ": a mapping key must be a plain scalar";
            return false;
          }
          for (const auto& [k, v] : out->map) {
            if (k.scalar == key.scalar) {
              error = std::to_string(key.line) + ":" + std::to_string(key.col) +
                      ": duplicate key '" + key.scalar + "'; remove one of them";
              return false;
            }
          }
          if (!Convert(kv.second, &value, depth + 1)) return false;
          out->map.push_back(YEntry{std::move(key), std::move(value)});
        }
        return true;
    }
    return true;
  }
};

}  // namespace

const YNode* YNode::Find(std::string_view key) const {
  if (kind != Kind::kMap) return nullptr;
  for (const auto& [k, v] : map) {
    if (k.scalar == key) return &v;
  }
  return nullptr;
}

bool ParseYaml(std::string_view text, YNode* out, std::string* error) {
  // yaml-cpp's parser recurses per nesting level; refuse absurd nesting before it does.
  int depth = 0, max_depth = 0;
  for (char c : text) {
    if (c == '[' || c == '{') max_depth = std::max(max_depth, ++depth);
    if ((c == ']' || c == '}') && depth > 0) --depth;
  }
  if (max_depth > kMaxDepth) {
    *error = "1:1: flow nesting deeper than 64 levels";
    return false;
  }
  try {
    YAML::Node root = YAML::Load(std::string(text));
    Converter c;
    if (!c.Convert(root, out, 0)) {
      *error =
          c.error.find(':') != std::string::npos && isdigit(static_cast<unsigned char>(c.error[0]))
              ? c.error
              : "1:1: " + c.error;
      return false;
    }
    return true;
  } catch (const YAML::Exception& e) {
    *error = std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
             ": YAML syntax: " + e.msg;
    return false;
  } catch (const std::exception& e) {
    *error = std::string("1:1: YAML: ") + e.what();
    return false;
  }
}

}  // namespace hrc::model
