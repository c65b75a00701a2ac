// daemon/ctl/state_text.cc — see state_text.h.
#include "daemon/ctl/state_text.h"

#include <cstdint>
#include <cstdio>
#include <string>

namespace hrc::ctl {
namespace {

using nlohmann::json;

// A descriptor value as a person reads it: sets as "A1, B2" (or "none").
std::string ValueText(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    if (v.empty()) return "none";
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : ", ") + ValueText(e);
    return s;
  }
  return v.dump();
}

// Virtual nanoseconds as seconds with millisecond precision: "12.500 s".
std::string Seconds(const json& ns) {
  if (!ns.is_number_integer()) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f s", static_cast<double>(ns.get<int64_t>()) / 1e9);
  return buf;
}

}  // namespace

void PrintStateText(const json& reply, std::ostream& out) {
  const json& st = reply.contains("state") && reply["state"].is_object() ? reply["state"] : reply;
  out << "seq " << (reply.contains("seq") ? reply["seq"].dump() : std::string("-"));
  if (reply.contains("hash") && reply["hash"].is_string()) {
    out << "  state hash " << reply["hash"].get<std::string>();
  }
  out << "\n";
  auto flag = [&](const char* k) { return st.value(k, false) ? "yes" : "no"; };
  out << "started: " << flag("started") << "   finished: " << flag("finished") << "\n";
  if (st.contains("active") && st["active"].is_array()) {
    out << "active states:";
    if (st["active"].empty()) out << " none";
    out << "\n";
    for (const auto& a : st["active"]) out << "  " << ValueText(a) << "\n";
  }
  if (st.contains("descriptors") && st["descriptors"].is_object()) {
    size_t width = 0;
    for (const auto& [k, v] : st["descriptors"].items()) width = std::max(width, k.size());
    out << "descriptors:\n";
    for (const auto& [k, v] : st["descriptors"].items()) {
      out << "  " << k << std::string(width - k.size(), ' ') << " = " << ValueText(v) << "\n";
    }
  }
  if (st.contains("pending") && st["pending"].is_array()) {
    out << "pending requests:" << (st["pending"].empty() ? " none" : "") << "\n";
    for (const auto& p : st["pending"]) {
      out << "  " << p.value("id", "?") << "  " << p.value("action", "?") << "  (owner "
          << p.value("owner", "?") << ", deadline "
          << Seconds(p.value("deadline_vtime_ns", json())) << ")\n";
    }
  }
  if (st.contains("timers") && st["timers"].is_array()) {
    out << "armed timers:" << (st["timers"].empty() ? " none" : "") << "\n";
    for (const auto& t : st["timers"]) {
      out << "  " << t.value("id", "?") << "  " << t.value("transition", "?") << "  at "
          << Seconds(t.value("fire_at_vtime_ns", json())) << "\n";
    }
  }
}

}  // namespace hrc::ctl
