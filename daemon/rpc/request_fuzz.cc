// daemon/rpc/request_fuzz.cc — libFuzzer target for the request parser (request.h): any
// bytes must give a parse result without crashing, and every answer the server would send
// for it must be valid JSON. Seeds: tests/fuzz/request_fuzz/.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "daemon/rpc/request.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hrc::rpc;
  ParseLimits limits;
  limits.max_line_bytes = 1 << 16;
  std::string_view line(reinterpret_cast<const char*>(data), size);
  ParsedMessage msg = ParseMessage(line, limits);
  if (msg.items.empty()) std::abort();
  for (const Item& item : msg.items) {
    if (!item.request && item.error.message.empty()) std::abort();
    std::string out = item.request ? EncodeResult(item.id, "{}") : EncodeError(item.id, item.error);
    if (!nlohmann::json::accept(out)) std::abort();
  }
  return 0;
}
