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
          << p.value("owner", "?") << ", deadline " << Seconds(p.value("deadline_vtime_ns", json()))
          << ")\n";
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

namespace {

std::string Join(const json& a) {
  if (!a.is_array() || a.empty()) return "none";
  std::string s;
  for (const auto& e : a) s += (s.empty() ? "" : ", ") + ValueText(e);
  return s;
}

void PrintRequests(const json& p, const std::string& indent, std::ostream& out) {
  const json in = p.value("in_flight", json::object());
  for (const auto& q : in.value("requests", json::array())) {
    out << indent << q.value("id", "?") << "  " << q.value("action", "?") << "  waiting "
        << q.value("age_ms", int64_t{0}) << " ms (wall)";
    if (q.contains("deadline_vtime_ns")) out << ", deadline " << Seconds(q["deadline_vtime_ns"]);
    if (q.value("hung", false)) out << ", hung (the core no longer waits for it)";
    out << "\n";
  }
}

}  // namespace

void PrintPluginText(const json& p, std::ostream& out) {
  auto str = [&](const char* k) {
    return p.contains(k) && p[k].is_string() ? p[k].get<std::string>() : std::string("-");
  };
  out << str("id") << "  " << str("version") << "  " << str("kind") << "  " << str("health");
  std::string counts;
  for (const char* k : {"hangs", "failures", "errors"}) {
    const int64_t n = p.value(k, int64_t{0});
    if (n != 0) counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " " + k;
  }
  if (!counts.empty()) out << " (" << counts << ")";
  out << "\n";
  if (p.contains("serves")) {
    out << "  serves: " << Join(p["serves"]);
    if (p.contains("routes") && p["routes"].is_array() && !p["routes"].empty()) {
      out << "  (route rules: " << Join(p["routes"]) << ")";
    }
    out << "\n";
  } else {
    out << "  actions: " << Join(p.value("actions", json::array())) << "\n";
  }
  const json in = p.value("in_flight", json::object());
  const int64_t n = in.value("count", int64_t{0});
  if (n > 0) {
    out << "  in flight: " << n << " (oldest " << ValueText(in.value("oldest", json("-"))) << ", "
        << in.value("oldest_age_ms", int64_t{0}) << " ms; " << in.value("hung", 0) << " hung)\n";
    PrintRequests(p, "    ", out);
  }
}

void PrintInFlightText(const json& plugins, std::ostream& out) {
  size_t n = 0;
  for (const auto& p : plugins) n += p.value("in_flight", json::object()).value("count", size_t{0});
  out << "unanswered at plugins:" << (n == 0 ? " none" : "") << "\n";
  for (const auto& p : plugins) {
    if (p.value("in_flight", json::object()).value("count", 0) == 0) continue;
    out << "  " << p.value("id", "?") << ":\n";
    PrintRequests(p, "    ", out);
  }
}

}  // namespace hrc::ctl
