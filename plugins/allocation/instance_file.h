// plugins/allocation/instance_file.h — a user's own allocation problem in one file
// (docs/allocation.md, "Your own instance file"): agents by any ids, tasks with
// precedence, durations per agent (which also say who is capable), optional capability
// lists and subtasks, optional workload figures. YAML or JSON (JSON is read as YAML), so
// the benchmark's instance JSON reads too.
//
// What `hrc-alloc run FILE` reads. Errors name the file, the line and column, and the
// field (e.g. `shelf.yaml:14:7: tasks[2] (screw).duration.arm: expected a positive
// number of seconds or null`). Pure apart from reading the file.
#pragma once

#include <string>

#include "hrc/status.hpp"
#include "plugins/allocation/instance.h"

namespace hrc::alloc {

// Parses the text of an instance file; `name` is used in error messages (the path).
Result<Instance> ParseInstanceText(const std::string& text, const std::string& name);
// Reads and parses `path`.
Result<Instance> LoadInstanceFile(const std::string& path);

}  // namespace hrc::alloc
