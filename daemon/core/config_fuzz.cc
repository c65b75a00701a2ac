// daemon/core/config_fuzz.cc — libFuzzer target over the two config parsers (hrcd.yaml and
// a cell file): arbitrary bytes must give a config or an error value naming the file,
// never a crash, hang or sanitizer report. The cell parser's model path resolves under a
// directory that does not exist, so a cell that parses stops at "cannot read the model".
#include <cstddef>
#include <cstdint>
#include <string>

#include "daemon/core/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  const std::string file = "/nonexistent-hrcd-fuzz/hrcd.yaml";
  auto d = hrc::core::ParseDaemonConfig(text, file);
  if (!d.ok() && d.status().message().empty()) __builtin_trap();  // an error must say what
  auto c = hrc::core::ParseCellConfig(text, "/nonexistent-hrcd-fuzz/cells/cell.yaml");
  if (!c.ok() && c.status().message().empty()) __builtin_trap();
  return 0;
}
