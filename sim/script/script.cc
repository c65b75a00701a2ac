// sim/script/script.cc — parsing docs/scripts.md and matching requests to it.
#include "sim/script/script.h"

#include <cmath>

#include <yaml-cpp/yaml.h>

namespace hrc::script {
namespace {

nlohmann::json ToJson(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Sequence: {
      auto a = nlohmann::json::array();
      for (const auto& e : n) a.push_back(ToJson(e));
      return a;
    }
    case YAML::NodeType::Map: {
      auto o = nlohmann::json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = ToJson(kv.second);
      return o;
    }
    case YAML::NodeType::Scalar: {
      std::string s = n.as<std::string>();
      if (n.Tag() == "!") return s;
      if (s == "true") return true;
      if (s == "false") return false;
      if (s == "null" || s == "~") return nullptr;
      char* end = nullptr;
      long long v = std::strtoll(s.c_str(), &end, 10);
      if (!s.empty() && *end == '\0') return static_cast<int64_t>(v);
      double d = std::strtod(s.c_str(), &end);
      if (!s.empty() && *end == '\0' && s.find_first_of("0123456789") != std::string::npos) {
        return d;
      }
      return s;
    }
    default:
      return nullptr;
  }
}

std::string At(const std::string& file, const YAML::Node& n, const std::string& f) {
  return file + ":" + std::to_string(n.Mark().line + 1) + ": " + f;
}

Result<int64_t> Seconds(const std::string& file, const YAML::Node& n, const std::string& f) {
  if (!n.IsScalar()) return InvalidArgument(At(file, n, f) + ": expected seconds (a number)");
  std::string s = n.as<std::string>();
  char* end = nullptr;
  double d = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(d) || d < 0 || d > 1e9) {
    return InvalidArgument(At(file, n, f) + ": expected seconds >= 0, got '" + s + "'");
  }
  return SecondsToNs(d);
}

// Every key of `want` is in `have` with an equal value.
bool Contains(const nlohmann::json& have, const nlohmann::json& want) {
  if (!want.is_object()) return have == want;
  if (!have.is_object()) return false;
  for (const auto& [k, v] : want.items()) {
    auto it = have.find(k);
    if (it == have.end() || !Contains(*it, v)) return false;
  }
  return true;
}

std::string Describe(const Step& s, size_t i) {
  return "step " + std::to_string(i + 1) + " (line " + std::to_string(s.line) + "): expect " +
         s.expect + (s.args.empty() ? "" : " " + s.args.dump());
}

}  // namespace

int64_t SecondsToNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

Result<Script> ParseScript(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) return InvalidArgument(file + ":1: a script is a map with `steps:`");
  Script sc;
  try {
    if (root["name"]) sc.name = root["name"].as<std::string>();
    if (root["ordered"]) sc.ordered = root["ordered"].as<bool>();
    YAML::Node steps = root["steps"];
    if (!steps || !steps.IsSequence()) {
      return InvalidArgument(file + ":1: steps: missing; a list of expect/at entries");
    }
    for (size_t i = 0; i < steps.size(); ++i) {
      const YAML::Node n = steps[i];
      std::string f = "steps[" + std::to_string(i) + "]";
      if (!n.IsMap()) return InvalidArgument(At(file, n, f) + ": expected a map");
      Step s;
      s.line = n.Mark().line + 1;
      if (n["note"]) s.note = n["note"].as<std::string>();
      if (n["expect"]) {
        s.expect = n["expect"].as<std::string>();
        if (n["args"]) s.args = ToJson(n["args"]);
        if (n["result"]) s.result = ToJson(n["result"]);
        if (!s.args.is_object()) return InvalidArgument(At(file, n["args"], f + ".args") +
                                                        ": expected a map");
        if (!s.result.is_object()) return InvalidArgument(At(file, n["result"], f + ".result") +
                                                          ": expected a map");
        if (n["after"]) {
          auto d = Seconds(file, n["after"], f + ".after");
          if (!d.ok()) return d.status();
          s.after_ns = *d;
        }
        if (n["outcome"]) {
          std::string o = n["outcome"].as<std::string>();
          if (o != "ok" && o != "failure") {
            return InvalidArgument(At(file, n["outcome"], f + ".outcome") +
                                   ": expected ok or failure, got '" + o + "'");
          }
          s.ok = o == "ok";
        }
        if (n["at"] || n["signal"] || n["observation"]) {
          return InvalidArgument(At(file, n, f) +
                                 ": an expect step takes after/args/outcome/result, not at/signal");
        }
      } else if (n["at"]) {
        auto t = Seconds(file, n["at"], f + ".at");
        if (!t.ok()) return t.status();
        s.at_ns = *t;
        if (n["signal"]) {
          s.event_type = "human_signal";
          s.name = n["signal"].as<std::string>();
        } else if (n["observation"]) {
          s.event_type = "observation";
          s.name = n["observation"].as<std::string>();
        } else {
          return InvalidArgument(At(file, n, f) + ": an `at` step needs signal: or observation:");
        }
        if (n["args"]) s.args = ToJson(n["args"]);
        if (!s.args.is_object()) return InvalidArgument(At(file, n["args"], f + ".args") +
                                                        ": expected a map");
      } else {
        return InvalidArgument(At(file, n, f) + ": a step needs expect: or at:");
      }
      sc.steps.push_back(std::move(s));
    }
  } catch (const YAML::Exception& e) {
    return InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return sc;
}

Matcher::Matcher(Script script)
    : script_(std::move(script)), consumed_(script_.steps.size(), false) {}

Result<size_t> Matcher::Match(const std::string& request_id, const std::string& action,
                              const nlohmann::json& args) {
  const std::string got = "request " + request_id + " " + action + " " + args.dump();
  for (size_t i = 0; i < script_.steps.size(); ++i) {
    const Step& s = script_.steps[i];
    if (consumed_[i] || s.expect.empty()) continue;
    if (s.expect == action && Contains(args, s.args)) {
      consumed_[i] = true;
      return i;
    }
    if (script_.ordered) {
      return FailedPrecondition("script '" + script_.name + "': unexpected " + got +
                                "; the script expects " + Describe(s, i) + " next");
    }
  }
  return FailedPrecondition("script '" + script_.name + "': unexpected " + got +
                            "; no expectation left matches it");
}

std::optional<size_t> Matcher::ConsumeEvent(const std::string& name) {
  for (size_t i = 0; i < script_.steps.size(); ++i) {
    const Step& s = script_.steps[i];
    if (!consumed_[i] && s.expect.empty() && s.name == name) {
      consumed_[i] = true;
      return i;
    }
  }
  return std::nullopt;
}

std::vector<std::string> Matcher::Missing() const {
  std::vector<std::string> out;
  for (size_t i = 0; i < script_.steps.size(); ++i) {
    if (!consumed_[i] && !script_.steps[i].expect.empty()) {
      out.push_back(Describe(script_.steps[i], i));
    }
  }
  return out;
}

}  // namespace hrc::script
