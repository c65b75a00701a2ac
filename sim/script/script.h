// sim/script/script.h — the script of the script world: parsing and matching.
//
// A script is what the world is expected to see and how it answers: "on request
// X with these args, answer R after d seconds", plus spontaneous human events at
// given virtual times. Format: docs/scripts.md. This part is pure (no ABI, no
// clock) so it is tested on its own; script_world.cc wraps it as an hrc.world/1
// plugin.
//
// Thread: a Script is a plain value; a Matcher is used by one thread (the core
// thread, through the world hooks).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hrc/status.hpp"

namespace hrc::script {

struct Step {
  int line = 0;              // line in the script file, for messages
  // An expectation (expect non-empty) ...
  std::string expect;        // action name the model must request
  nlohmann::json args = nlohmann::json::object();  // subset the request's args must contain
  int64_t after_ns = 0;      // answer this long after the request was issued
  bool ok = true;            // outcome: ok | failure
  nlohmann::json result = nlohmann::json::object();
  // ... or a spontaneous event (expect empty).
  int64_t at_ns = 0;         // virtual time of the event
  std::string event_type;    // "human_signal" | "observation"
  std::string name;
  std::string note;          // shown in the world's log line
};

struct Script {
  std::string name;
  bool ordered = true;       // Default: true — requests must come in script order
  std::vector<Step> steps;
};

// Seconds (a YAML number) to ns, rounded to the nearest ns.
int64_t SecondsToNs(double s);

// Parses script text; errors name file:line:field.
Result<Script> ParseScript(const std::string& text, const std::string& file);

// Which expectation a request consumes.
class Matcher {
 public:
  explicit Matcher(Script script);
  Matcher(const Matcher&) = default;
  Matcher& operator=(const Matcher&) = default;
  Matcher(Matcher&&) = default;
  Matcher& operator=(Matcher&&) = default;

  // The index of the step the request consumes (and marks it consumed), or an
  // error naming the request and the expectation it was compared with.
  Result<size_t> Match(const std::string& request_id, const std::string& action,
                       const nlohmann::json& args);
  // Marks the next unconsumed spontaneous step named `name` consumed; its index.
  std::optional<size_t> ConsumeEvent(const std::string& name);
  // Unconsumed expectations, as "step N (line L): expect ACTION" lines.
  std::vector<std::string> Missing() const;
  bool consumed(size_t i) const { return consumed_[i]; }
  const Script& script() const { return script_; }

 private:
  Script script_;
  std::vector<bool> consumed_;
};

}  // namespace hrc::script
