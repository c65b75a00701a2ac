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

namespace {

std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// A field as text: a string as it is, anything else as JSON; `fallback` when missing.
std::string StatusStr(const json& j, const char* key, const char* fallback = "-") {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return fallback;
  return j[key].is_string() ? j[key].get<std::string>() : Dump(j[key]);
}

}  // namespace

void PrintStatusText(const json& s, std::ostream& out) {
  out << "protocol      " << StatusStr(s, "protocol_version") << "\n";
  if (s.contains("run") && s["run"].is_object()) {
    out << "run           " << StatusStr(s["run"], "id") << " (since seq "
        << StatusStr(s["run"], "started_seq") << ")\n";
  }
  out << "durable seq   " << StatusStr(s, "durable_seq") << "\n";
  out << "queue depth   " << StatusStr(s, "queue_depth") << "\n";
  if (s.contains("fsync_latency_us")) {
    const json& f = s["fsync_latency_us"];
    out << "fsync µs      p50 " << StatusStr(f, "p50") << "  p99 " << StatusStr(f, "p99")
        << "  max " << StatusStr(f, "max") << "\n";
  }
  out << "degraded      "
      << (s.value("degraded", json()).is_null() ? "no" : StatusStr(s, "degraded")) << "\n";
  if (s.contains("plugins") && s["plugins"].is_array()) {
    for (const json& p : s["plugins"]) {
      out << "plugin        " << StatusStr(p, "id") << ": " << StatusStr(p, "health");
      for (const char* k : {"hangs", "failures", "errors"}) {
        if (p.value(k, 0) != 0) out << ", " << p.value(k, 0) << " " << k;
      }
      const json in = p.value("in_flight", json::object());
      if (in.value("count", 0) != 0) {
        out << ", " << in.value("count", 0) << " in flight (oldest " << StatusStr(in, "oldest")
            << ", " << StatusStr(in, "oldest_age_ms") << " ms)";
      }
      out << "\n";
    }
  }
  if (s.contains("frames") && s["frames"].contains("cameras")) {
    for (const json& c : s["frames"]["cameras"]) {
      out << "camera        " << StatusStr(c, "id") << " (" << StatusStr(c, "producer")
          << "): " << StatusStr(c, "width") << "x" << StatusStr(c, "height") << " "
          << StatusStr(c, "streams") << ", " << StatusStr(c, "published") << " published, "
          << StatusStr(c, "slots_in_use") << " of " << StatusStr(s["frames"], "ring_slots")
          << " slots in use, " << StatusStr(c, "dropped") << " dropped";
      // Plain iterators: GCC 12 warns maybe-uninitialized on items() with bindings here.
      const json drops = c.value("drops", json::object());
      for (auto who = drops.begin(); who != drops.end(); ++who) {
        for (auto n = who->begin(); who->is_object() && n != who->end(); ++n) {
          out << " (" << who.key() << ": " << Dump(*n) << " " << n.key() << ")";
        }
      }
      out << "\n";
    }
  }
  if (s.contains("server")) {
    out << "clients       " << StatusStr(s["server"], "clients") << ", subscribers "
        << StatusStr(s["server"], "subscribers") << "\n";
  }
}

}  // namespace hrc::ctl
