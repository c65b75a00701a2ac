// daemon/core/config.cc — parsing and validating hrcd.yaml and cell files.
// Every error names file:line:field (line from yaml-cpp's mark, 1-based).
#include "daemon/core/config.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace hrc::core {
namespace fs = std::filesystem;

namespace {

// The description's share of the run start, whose record is at most 1 MiB (the log's
// largest record, docs/log-format.md) beside the model and tasks texts.
constexpr size_t kMaxDescriptionBytes = 512 * 1024;

std::string Where(const std::string& file, const YAML::Node& n, const std::string& field) {
  int line = n.IsDefined() ? n.Mark().line + 1 : 0;
  return file + ":" + std::to_string(line < 0 ? 0 : line) + ": " + field;
}

std::string Resolve(const std::string& base_file, const std::string& p) {
  fs::path path(p);
  if (path.is_absolute() || base_file.empty()) return fs::absolute(path).lexically_normal();
  return (fs::path(base_file).parent_path() / path).lexically_normal().string();
}

Result<std::string> GetString(const std::string& file, const YAML::Node& map,
                              const std::string& key, const std::string& field) {
  YAML::Node n = map[key];
  if (!n.IsDefined()) return InvalidArgument(Where(file, map, field) + ": missing");
  if (!n.IsScalar()) {
    return InvalidArgument(Where(file, n.IsDefined() ? n : map, field) +
                           ": expected a string");
  }
  return n.as<std::string>();
}

Result<uint64_t> GetUint(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsDefined() || !n.IsScalar()) return InvalidArgument(Where(file, n, field) + ": expected an integer");
  const std::string s = n.as<std::string>();
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 19) {
    return InvalidArgument(Where(file, n, field) + ": expected a non-negative integer, got '" +
                           s + "'");
  }
  return static_cast<uint64_t>(std::stoull(s));
}

Result<bool> GetBool(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) return InvalidArgument(Where(file, n, field) + ": expected true or false");
  const std::string s = n.as<std::string>();
  if (s == "true" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "no" || s == "off") return false;
  return InvalidArgument(Where(file, n, field) + ": expected true or false, got '" + s + "'");
}

Status CheckKeys(const std::string& file, const YAML::Node& map, const std::string& what,
                 const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      return InvalidArgument(Where(file, kv.first, what + k) + ": unknown field (known: " +
                             list + ")");
    }
  }
  return Status::Ok();
}

// `record_frames:` of a cell (config.h, FrameRecordingConfig).
Status ParseRecordFrames(const std::string& file, const YAML::Node& n, FrameRecordingConfig* out) {
  const std::string hint =
      " (e.g. record_frames: {cameras: [head], every: 1, max_bytes: 1 GiB}; or true / false)";
  if (n.IsScalar()) {
    auto on = GetBool(file, n, "record_frames");
    if (!on.ok()) return InvalidArgument(on.status().message() + hint);
    out->enabled = *on;
    return Status::Ok();
  }
  if (!n.IsMap()) return InvalidArgument(Where(file, n, "record_frames") + ": expected a map" + hint);
  HRC_RETURN_IF_ERROR(
      CheckKeys(file, n, "record_frames.", {"enabled", "cameras", "every", "max_bytes"}));
  out->enabled = true;
  if (n["enabled"]) {
    auto on = GetBool(file, n["enabled"], "record_frames.enabled");
    if (!on.ok()) return on.status();
    out->enabled = *on;
  }
  if (YAML::Node c = n["cameras"]) {
    if (!c.IsSequence()) {
      return InvalidArgument(Where(file, c, "record_frames.cameras") +
                             ": expected a list of camera ids, e.g. [head] (leave it out to "
                             "record every camera)");
    }
    for (size_t i = 0; i < c.size(); ++i) {
      const std::string field = "record_frames.cameras[" + std::to_string(i) + "]";
      const std::string id = c[i].IsScalar() ? c[i].as<std::string>() : "";
      const bool valid = !id.empty() && id.size() <= 64 &&
                         id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTU"
                                              "VWXYZ0123456789_.-") == std::string::npos;
      if (!valid) {
        return InvalidArgument(Where(file, c[i], field) +
                               ": expected a camera id of 1..64 characters [A-Za-z0-9_.-]");
      }
      if (std::find(out->cameras.begin(), out->cameras.end(), id) != out->cameras.end()) {
        return InvalidArgument(Where(file, c[i], field) + ": '" + id +
                               "' is listed twice; list each camera once");
      }
      out->cameras.push_back(id);
    }
  }
  if (YAML::Node e = n["every"]) {
    auto v = GetUint(file, e, "record_frames.every");
    if (!v.ok()) return v.status();
    if (*v < 1 || *v > 1000000) {
      return InvalidArgument(Where(file, e, "record_frames.every") +
                             ": must be 1..1000000 (1 records every frame, 3 every third), "
                             "got " +
                             std::to_string(*v));
    }
    out->every = *v;
  }
  if (YAML::Node m = n["max_bytes"]) {
    const std::string field = "record_frames.max_bytes";
    const std::string s = m.IsScalar() ? m.as<std::string>() : "";
    // An integer, optionally followed by B, KiB, MiB, GiB or TiB.
    size_t digits = s.find_first_not_of("0123456789");
    if (digits == std::string::npos) digits = s.size();
    std::string unit = s.substr(digits);
    unit.erase(0, std::min(unit.size(), unit.find_first_not_of(' ')));
    static const std::map<std::string, int> kShift = {
        {"", 0}, {"B", 0}, {"KiB", 10}, {"MiB", 20}, {"GiB", 30}, {"TiB", 40}};
    auto shift = kShift.find(unit);
    if (digits == 0 || digits > 15 || shift == kShift.end()) {
      return InvalidArgument(Where(file, m, field) +
                             ": expected a size in bytes, or with KiB, MiB, GiB or TiB "
                             "(e.g. 2 GiB), got '" +
                             s + "'");
    }
    const uint64_t count = std::stoull(s.substr(0, digits));
    constexpr uint64_t kMin = uint64_t{1} << 20, kMax = uint64_t{1} << 50;
    if (count > (kMax >> shift->second) || (count << shift->second) < kMin) {
      return InvalidArgument(Where(file, m, field) + ": must be 1 MiB..1024 TiB, got '" + s +
                             "'");
    }
    out->max_bytes = count << shift->second;
  }
  return Status::Ok();
}

}  // namespace

// YAML to JSON: quoted scalars stay strings; plain scalars become null, bool,
// integer or number when they read as one.
nlohmann::json YamlToJson(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return nullptr;
    case YAML::NodeType::Sequence: {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& e : n) a.push_back(YamlToJson(e));
      return a;
    }
    case YAML::NodeType::Map: {
      nlohmann::json o = nlohmann::json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = YamlToJson(kv.second);
      return o;
    }
    case YAML::NodeType::Scalar: {
      const std::string s = n.as<std::string>();
      if (n.Tag() == "!") return s;  // quoted
      if (s == "~" || s == "null") return nullptr;
      if (s == "true") return true;
      if (s == "false") return false;
      if (!s.empty()) {
        char* end = nullptr;
        errno = 0;
        long long v = std::strtoll(s.c_str(), &end, 10);
        if (*end == '\0' && errno == 0) return static_cast<int64_t>(v);
        errno = 0;
        double d = std::strtod(s.c_str(), &end);
        if (*end == '\0' && errno == 0 && s.find_first_of("0123456789") != std::string::npos &&
            s.find_first_not_of("0123456789.eE+-") == std::string::npos) {
          return d;
        }
      }
      return s;
    }
  }
  return nullptr;
}

std::string DurabilityName(Durability d) {
  switch (d) {
    case Durability::kAlways: return "always";
    case Durability::kBatch: return "batch";
    case Durability::kNone: return "none";
  }
  return "always";
}

std::string CellConfig::DescriptionJson() const {
  return description_json.empty() ? hrc::cell::CanonicalJson(description) : description_json;
}

std::optional<std::string> CellConfig::RouteFor(const std::string& action) const {
  const Route* best = nullptr;
  size_t best_len = 0;
  for (const auto& r : routes) {
    std::string m = r.match;
    bool prefix = !m.empty() && (m.back() == '.' || m.back() == '*');
    if (!m.empty() && m.back() == '*') m.pop_back();
    bool hit = prefix ? action.compare(0, m.size(), m) == 0 : action == m;
    size_t len = prefix ? m.size() : m.size() + 1;  // exact beats prefix of equal length
    if (hit && (best == nullptr || len > best_len)) {
      best = &r;
      best_len = len;
    }
  }
  if (best == nullptr) return std::nullopt;
  return best->plugin;
}

Result<std::string> ReadFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return NotFound(path + ": no such file");
  if (fs::is_directory(path, ec)) return InvalidArgument(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Result<CellConfig> ParseCellConfig(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) return InvalidArgument(file + ":1: the cell file must be a YAML map");
  HRC_RETURN_IF_ERROR(CheckKeys(
      file, root, "",
      {"name", "model", "actions", "plugins", "world", "worlds", "seeds", "description",
       "record_frames"}));
  CellConfig c;
  c.file = fs::absolute(file).lexically_normal();
  c.name = root["name"] ? root["name"].as<std::string>() : fs::path(file).stem().string();
  auto model = GetString(file, root, "model", "model");
  if (!model.ok()) {
    return InvalidArgument(model.status().message() +
                           " (the path of the task model, relative to the cell file)");
  }
  c.model_path = Resolve(c.file, *model);
  auto text_or = ReadFile(c.model_path);
  if (!text_or.ok()) {
    return Status(text_or.status().code(),
                  Where(file, root["model"], "model") + ": " + text_or.status().message());
  }
  c.model_text = std::move(*text_or);

  if (YAML::Node a = root["actions"]) {
    if (!a.IsMap()) return InvalidArgument(Where(file, a, "actions") + ": expected a map "
                                           "from action name or prefix to plugin id");
    for (const auto& kv : a) {
      std::string m = kv.first.as<std::string>();
      if (!kv.second.IsScalar()) {
        return InvalidArgument(Where(file, kv.second, "actions." + m) + ": expected a plugin id");
      }
      c.routes.push_back({m, kv.second.as<std::string>()});
    }
  }
  if (YAML::Node p = root["plugins"]) {
    if (!p.IsMap()) return InvalidArgument(Where(file, p, "plugins") +
                                           ": expected a map from plugin id to its config");
    for (const auto& kv : p) {
      std::string id = kv.first.as<std::string>();
      nlohmann::json section = YamlToJson(kv.second);
      if (section.is_null()) section = nlohmann::json::object();
      if (!section.is_object()) {
        return InvalidArgument(Where(file, kv.second, "plugins." + id) +
                               ": a plugin's section must be a map");
      }
      section["cell_dir"] = fs::path(c.file).parent_path().string();
      c.plugin_config[id] = std::move(section);
    }
  }
  if (root["world"] && root["worlds"]) {
    return InvalidArgument(Where(file, root["worlds"], "worlds") +
                           ": give either `world: ID` (one world) or `worlds: [ID, ...]`, not "
                           "both (`world:` is at line " +
                           std::to_string(root["world"].Mark().line + 1) + ")");
  }
  if (YAML::Node w = root["world"]) {
    if (!w.IsScalar() || w.as<std::string>().empty()) {
      return InvalidArgument(Where(file, w, "world") +
                             ": expected a plugin id (several worlds: `worlds: [ID, ...]`)");
    }
    c.world_plugins.push_back(w.as<std::string>());
  }
  if (YAML::Node w = root["worlds"]) {
    if (!w.IsSequence()) {
      return InvalidArgument(
          Where(file, w, "worlds") +
          ": expected a list of world plugin ids, e.g. [sim.script, sim.person]");
    }
    for (size_t i = 0; i < w.size(); ++i) {
      const std::string field = "worlds[" + std::to_string(i) + "]";
      if (!w[i].IsScalar() || w[i].as<std::string>().empty()) {
        return InvalidArgument(Where(file, w[i], field) + ": expected a plugin id");
      }
      const std::string id = w[i].as<std::string>();
      if (std::find(c.world_plugins.begin(), c.world_plugins.end(), id) != c.world_plugins.end()) {
        return InvalidArgument(Where(file, w[i], field) + ": '" + id +
                               "' is listed twice; list each world once");
      }
      c.world_plugins.push_back(id);
    }
  }
  c.seeds["world"] = 1;
  if (YAML::Node s = root["seeds"]) {
    if (!s.IsMap()) return InvalidArgument(Where(file, s, "seeds") + ": expected a map name: int");
    c.seeds.clear();
    for (const auto& kv : s) {
      std::string k = kv.first.as<std::string>();
      auto v = GetUint(file, kv.second, "seeds." + k);
      if (!v.ok()) return v.status();
      c.seeds[k] = *v;
    }
  }
  if (YAML::Node r = root["record_frames"]) {
    HRC_RETURN_IF_ERROR(ParseRecordFrames(file, r, &c.record_frames));
  }
  // The cell description (docs/cell.md): read here, once; the run start records it.
  auto desc = hrc::cell::LoadFromCellFile(text, file, c.name);
  if (!desc.ok()) return desc.status();
  c.description = std::move(*desc);
  c.description_json = hrc::cell::CanonicalJson(c.description);
  if (c.description_json.size() > kMaxDescriptionBytes) {
    std::string parts;
    for (const auto& r : c.description.robots) {
      parts += ", robot " + r.id + "'s URDF " + std::to_string(r.urdf_text.size()) + " bytes";
    }
    return InvalidArgument(Where(file, root["description"], "description") + ": its JSON form is " +
                           std::to_string(c.description_json.size()) + " bytes" + parts +
                           "; the run start holds at most " +
                           std::to_string(kMaxDescriptionBytes) +
                           " bytes of it (docs/cell.md): strip comments and unused links "
                           "from the URDF files");
  }
  return c;
}

Result<DaemonConfig> ParseDaemonConfig(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidArgument(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  DaemonConfig d;
  d.file = file.empty() ? "" : fs::absolute(file).lexically_normal().string();
  if (root.IsNull()) return d;
  if (!root.IsMap()) return InvalidArgument(file + ":1: hrcd config must be a YAML map");
  HRC_RETURN_IF_ERROR(CheckKeys(file, root, "",
                                {"data_dir", "socket", "control_uids", "durability", "snapshot",
                                 "queue", "plugin_dirs", "watchdog", "frames", "log_level",
                                 "cell", "realtime", "time_scale"}));
  if (root["data_dir"]) {
    auto v = GetString(file, root, "data_dir", "data_dir");
    if (!v.ok()) return v.status();
    d.data_dir = Resolve(d.file, *v);
  }
  if (YAML::Node s = root["socket"]) {
    if (!s.IsMap()) {
      return InvalidArgument(Where(file, s, "socket") +
                             ": expected a map {path, mode, max_clients, ...} "
                             "(docs/protocol.md \"Limits and configuration\")");
    }
    rpc::ServerOptions& so = d.socket_options;
    // Every socket field docs/protocol.md lists: name, where it goes, range.
    struct Field {
      const char* key;
      uint64_t min, max;
      std::function<void(uint64_t)> set;
    };
    const Field fields[] = {
        {"max_line_bytes", 1024, uint64_t{64} << 20, [&](uint64_t v) { so.max_line_bytes = v; }},
        {"max_depth", 1, 1024, [&](uint64_t v) { so.max_depth = v; }},
        {"max_batch", 1, 10000, [&](uint64_t v) { so.max_batch = v; }},
        {"max_clients", 1, 65536, [&](uint64_t v) { so.max_clients = v; }},
        {"reserved_clients", 0, 65535, [&](uint64_t v) { so.reserved_clients = v; }},
        {"max_inflight_per_client", 1, 65536,
         [&](uint64_t v) { so.max_inflight_per_client = v; }},
        {"max_control_inflight_per_client", 1, 65536,
         [&](uint64_t v) { so.max_control_inflight_per_client = v; }},
        {"max_control_inflight", 1, 1000000, [&](uint64_t v) { so.max_control_inflight = v; }},
        {"subscriber_queue", 1, 1000000, [&](uint64_t v) { so.subscriber_queue = v; }},
        {"drop_grace_ms", 0, 600000, [&](uint64_t v) { so.drop_grace_ms = static_cast<int>(v); }},
        {"max_range_limit", 1, 100000, [&](uint64_t v) { so.max_range_limit = v; }},
        {"dedup_entries", 1, 10000000, [&](uint64_t v) { so.dedup_entries = v; }},
        {"threads", 1, 64, [&](uint64_t v) { so.threads = static_cast<int>(v); }},
        {"line_timeout_ms", 0, 3600000,
         [&](uint64_t v) { so.line_timeout_ms = static_cast<int>(v); }},
        {"idle_timeout_ms", 0, 86400000,
         [&](uint64_t v) { so.idle_timeout_ms = static_cast<int>(v); }},
    };
    std::set<std::string> known = {"path", "mode"};
    for (const Field& f : fields) known.insert(f.key);
    HRC_RETURN_IF_ERROR(CheckKeys(file, s, "socket.", known));
    for (const Field& f : fields) {
      YAML::Node n = s[f.key];
      if (!n) continue;
      const std::string field = std::string("socket.") + f.key;
      auto v = GetUint(file, n, field);
      if (!v.ok()) return v.status();
      if (*v < f.min || *v > f.max) {
        return InvalidArgument(Where(file, n, field) + ": must be " + std::to_string(f.min) +
                               ".." + std::to_string(f.max) + ", got " + std::to_string(*v) +
                               (f.min == 0 && std::string(f.key).find("timeout") !=
                                                  std::string::npos
                                    ? " (0 turns it off)"
                                    : ""));
      }
      f.set(*v);
    }
    if (so.reserved_clients >= so.max_clients) {
      YAML::Node n = s["reserved_clients"] ? s["reserved_clients"] : s["max_clients"];
      return InvalidArgument(Where(file, n, "socket.reserved_clients") + ": " +
                             std::to_string(so.reserved_clients) +
                             " must be below socket.max_clients (" +
                             std::to_string(so.max_clients) +
                             "): the reserved slots are the last of max_clients");
    }
    if (so.max_control_inflight_per_client > so.max_inflight_per_client) {
      YAML::Node n = s["max_control_inflight_per_client"] ? s["max_control_inflight_per_client"]
                                                          : s["max_inflight_per_client"];
      return InvalidArgument(Where(file, n, "socket.max_control_inflight_per_client") + ": " +
                             std::to_string(so.max_control_inflight_per_client) +
                             " must not exceed socket.max_inflight_per_client (" +
                             std::to_string(so.max_inflight_per_client) + ")");
    }
    if (s["path"]) {
      auto v = GetString(file, s, "path", "socket.path");
      if (!v.ok()) return v.status();
      d.socket_path = Resolve(d.file, *v);
    }
    if (s["mode"]) {
      std::string m = s["mode"].as<std::string>();
      if (m.empty() || m.size() > 4 || m.find_first_not_of("01234567") != std::string::npos) {
        return InvalidArgument(Where(file, s["mode"], "socket.mode") +
                               ": expected an octal mode like 0660, got '" + m + "'");
      }
      d.socket_mode = static_cast<uint32_t>(std::stoul(m, nullptr, 8));
    }
  }
  if (YAML::Node u = root["control_uids"]) {
    if (!u.IsSequence()) return InvalidArgument(Where(file, u, "control_uids") +
                                                ": expected a list of uids");
    for (size_t i = 0; i < u.size(); ++i) {
      auto v = GetUint(file, u[i], "control_uids[" + std::to_string(i) + "]");
      if (!v.ok()) return v.status();
      d.control_uids.push_back(static_cast<uint32_t>(*v));
    }
  }
  if (root["durability"]) {
    std::string v = root["durability"].as<std::string>();
    if (v == "always") d.durability = Durability::kAlways;
    else if (v == "batch") d.durability = Durability::kBatch;
    else if (v == "none") d.durability = Durability::kNone;
    else return InvalidArgument(Where(file, root["durability"], "durability") +
                                ": expected always, batch or none, got '" + v + "'");
  }
  if (YAML::Node s = root["snapshot"]) {
    if (!s.IsMap()) return InvalidArgument(Where(file, s, "snapshot") +
                                           ": expected {every_events, every_seconds}");
    HRC_RETURN_IF_ERROR(CheckKeys(file, s, "snapshot.", {"every_events", "every_seconds"}));
    if (s["every_events"]) {
      auto v = GetUint(file, s["every_events"], "snapshot.every_events");
      if (!v.ok()) return v.status();
      d.snapshot_every_events = *v;
    }
    if (s["every_seconds"]) {
      auto v = GetUint(file, s["every_seconds"], "snapshot.every_seconds");
      if (!v.ok()) return v.status();
      d.snapshot_every_seconds = *v;
    }
  }
  if (YAML::Node q = root["queue"]) {
    if (!q.IsMap()) return InvalidArgument(Where(file, q, "queue") +
                                           ": expected {bound, propose_deadline_ms}");
    HRC_RETURN_IF_ERROR(CheckKeys(file, q, "queue.", {"bound", "propose_deadline_ms"}));
    if (q["bound"]) {
      auto v = GetUint(file, q["bound"], "queue.bound");
      if (!v.ok()) return v.status();
      if (*v == 0) return InvalidArgument(Where(file, q["bound"], "queue.bound") + ": must be > 0");
      d.queue_bound = *v;
    }
    if (q["propose_deadline_ms"]) {
      auto v = GetUint(file, q["propose_deadline_ms"], "queue.propose_deadline_ms");
      if (!v.ok()) return v.status();
      d.propose_deadline_ms = *v;
    }
  }
  const bool explicit_control_inflight =
      root["socket"] && root["socket"].IsMap() && root["socket"]["max_control_inflight"];
  if (!explicit_control_inflight && d.socket_options.max_control_inflight >= d.queue_bound) {
    // Not set: half of a small queue.bound (docs/protocol.md "Limits and configuration").
    d.socket_options.max_control_inflight = std::max<uint64_t>(1, d.queue_bound / 2);
  }
  if (d.socket_options.max_control_inflight >= d.queue_bound) {
    YAML::Node n = explicit_control_inflight ? root["socket"]["max_control_inflight"]
                   : root["queue"]           ? root["queue"]["bound"]
                                             : root;
    return InvalidArgument(
        Where(file, n, "socket.max_control_inflight") + ": " +
        std::to_string(d.socket_options.max_control_inflight) + " must be below queue.bound (" +
        std::to_string(d.queue_bound) +
        ") so that socket clients can never fill the core's queue; lower it or raise queue.bound");
  }
  if (YAML::Node p = root["plugin_dirs"]) {
    if (!p.IsSequence()) return InvalidArgument(Where(file, p, "plugin_dirs") +
                                                ": expected a list of directories");
    d.plugin_dirs.clear();
    for (size_t i = 0; i < p.size(); ++i) {
      if (!p[i].IsScalar()) return InvalidArgument(
          Where(file, p[i], "plugin_dirs[" + std::to_string(i) + "]") + ": expected a path");
      d.plugin_dirs.push_back(Resolve(d.file, p[i].as<std::string>()));
    }
  }
  if (YAML::Node w = root["watchdog"]) {
    if (!w.IsMap()) return InvalidArgument(Where(file, w, "watchdog") +
                                           ": expected {hang_ms, max_hangs}");
    HRC_RETURN_IF_ERROR(CheckKeys(file, w, "watchdog.", {"hang_ms", "max_hangs"}));
    if (w["hang_ms"]) {
      auto v = GetUint(file, w["hang_ms"], "watchdog.hang_ms");
      if (!v.ok()) return v.status();
      d.watchdog_hang_ms = *v;
    }
    if (w["max_hangs"]) {
      auto v = GetUint(file, w["max_hangs"], "watchdog.max_hangs");
      if (!v.ok()) return v.status();
      d.watchdog_max_hangs = static_cast<uint32_t>(*v);
    }
  }
  if (YAML::Node fr = root["frames"]) {
    if (!fr.IsMap()) return InvalidArgument(Where(file, fr, "frames") +
                                            ": expected {ring_slots, queue_depth}");
    HRC_RETURN_IF_ERROR(CheckKeys(file, fr, "frames.", {"ring_slots", "queue_depth"}));
    if (fr["ring_slots"]) {
      auto v = GetUint(file, fr["ring_slots"], "frames.ring_slots");
      if (!v.ok()) return v.status();
      if (*v < 2 || *v > 64) {
        return InvalidArgument(Where(file, fr["ring_slots"], "frames.ring_slots") +
                               ": must be 2..64 (frame slots per camera)");
      }
      d.frames_ring_slots = static_cast<uint32_t>(*v);
    }
    if (fr["queue_depth"]) {
      auto v = GetUint(file, fr["queue_depth"], "frames.queue_depth");
      if (!v.ok()) return v.status();
      if (*v < 1 || *v > d.frames_ring_slots) {
        return InvalidArgument(Where(file, fr["queue_depth"], "frames.queue_depth") +
                               ": must be 1..ring_slots (" + std::to_string(d.frames_ring_slots) +
                               ")");
      }
      d.frames_queue_depth = static_cast<uint32_t>(*v);
    }
  }
  if (root["log_level"]) {
    std::string v = root["log_level"].as<std::string>();
    static const std::set<std::string> kLevels = {"trace", "debug", "info", "warn", "error"};
    if (!kLevels.count(v)) return InvalidArgument(Where(file, root["log_level"], "log_level") +
                                                  ": expected trace|debug|info|warn|error");
    d.log_level = v;
  }
  if (root["cell"]) {
    auto v = GetString(file, root, "cell", "cell");
    if (!v.ok()) return v.status();
    d.cell_file = Resolve(d.file, *v);
  }
  if (root["realtime"]) {
    auto v = GetBool(file, root["realtime"], "realtime");
    if (!v.ok()) return v.status();
    d.realtime = *v;
  }
  if (root["time_scale"]) {
    auto v = GetUint(file, root["time_scale"], "time_scale");
    if (!v.ok()) return v.status();
    if (*v < 1 || *v > 1000000) {
      return InvalidArgument(Where(file, root["time_scale"], "time_scale") +
                             ": must be 1..1000000 (virtual seconds per wall second)");
    }
    d.time_scale = *v;
  }
  return d;
}

Result<std::string> LocateConfig(const Overrides& o) {
  if (o.config_file) return *o.config_file;
  std::vector<std::string> tried;
  if (const char* env = std::getenv("HRCD_CONFIG"); env != nullptr && *env != '\0') {
    return std::string(env);
  }
  for (const char* p : {"/etc/hrcd/hrcd.yaml", "config/hrcd.yaml"}) {
    std::error_code ec;
    if (fs::exists(p, ec)) return fs::absolute(p).string();
    tried.emplace_back(p);
  }
  return NotFound("no config file: give --config FILE or set HRCD_CONFIG (looked at "
                  "/etc/hrcd/hrcd.yaml and ./config/hrcd.yaml)");
}

std::string DefaultPluginDir() {
#ifdef HRCD_DEFAULT_PLUGIN_DIR
  return HRCD_DEFAULT_PLUGIN_DIR;  // daemon/core/CMakeLists.txt, from the install prefix
#else
  return "/usr/lib/hrcd/plugins";
#endif
}

Result<DaemonConfig> LoadConfig(const Overrides& o) {
  auto path = LocateConfig(o);
  if (!path.ok()) return path.status();
  auto text = ReadFile(*path);
  if (!text.ok()) return text.status().Prefixed("reading the hrcd config");
  auto d = ParseDaemonConfig(*text, *path);
  if (!d.ok()) return d.status();
  if (o.data_dir) d->data_dir = fs::absolute(*o.data_dir).lexically_normal();
  if (o.socket_path) d->socket_path = fs::absolute(*o.socket_path).lexically_normal();
  if (o.cell_file) d->cell_file = fs::absolute(*o.cell_file).lexically_normal();
  if (o.realtime) d->realtime = *o.realtime;
  if (o.time_scale) {
    if (*o.time_scale < 1 || *o.time_scale > 1000000) {
      return InvalidArgument("--time-scale must be 1..1000000, got " +
                             std::to_string(*o.time_scale));
    }
    d->time_scale = *o.time_scale;
  }
  if (o.log_level) d->log_level = *o.log_level;
  if (!o.plugin_dirs.empty()) {
    d->plugin_dirs.clear();
    for (const auto& p : o.plugin_dirs) d->plugin_dirs.push_back(fs::absolute(p).lexically_normal());
  }
  if (d->socket_path.empty()) d->socket_path = (fs::path(d->data_dir) / "hrcd.sock").string();
  if (d->cell_file.empty()) {
    return InvalidArgument(*path + ": cell: missing; name the cell file (e.g. "
                           "cell: cells/table_script.yaml) or pass --cell FILE");
  }
  auto cell_text = ReadFile(d->cell_file);
  if (!cell_text.ok()) return cell_text.status().Prefixed(*path + ": cell");
  auto cell = ParseCellConfig(*cell_text, d->cell_file);
  if (!cell.ok()) return cell.status();
  d->cell = std::move(*cell);
  return d;
}

nlohmann::json DaemonConfig::ToJson() const {
  nlohmann::json j;
  j["file"] = file;
  j["data_dir"] = data_dir;
  const rpc::ServerOptions& so = socket_options;
  j["socket"] = {{"path", socket_path},
                 {"mode", socket_mode},
                 {"max_line_bytes", so.max_line_bytes},
                 {"max_depth", so.max_depth},
                 {"max_batch", so.max_batch},
                 {"max_clients", so.max_clients},
                 {"reserved_clients", so.reserved_clients},
                 {"max_inflight_per_client", so.max_inflight_per_client},
                 {"max_control_inflight_per_client", so.max_control_inflight_per_client},
                 {"max_control_inflight", so.max_control_inflight},
                 {"subscriber_queue", so.subscriber_queue},
                 {"drop_grace_ms", so.drop_grace_ms},
                 {"max_range_limit", so.max_range_limit},
                 {"dedup_entries", so.dedup_entries},
                 {"threads", so.threads},
                 {"line_timeout_ms", so.line_timeout_ms},
                 {"idle_timeout_ms", so.idle_timeout_ms}};
  j["control_uids"] = control_uids;
  j["durability"] = DurabilityName(durability);
  j["snapshot"] = {{"every_events", snapshot_every_events},
                   {"every_seconds", snapshot_every_seconds}};
  j["queue"] = {{"bound", queue_bound}, {"propose_deadline_ms", propose_deadline_ms}};
  j["plugin_dirs"] = plugin_dirs;
  j["watchdog"] = {{"hang_ms", watchdog_hang_ms}, {"max_hangs", watchdog_max_hangs}};
  j["frames"] = {{"ring_slots", frames_ring_slots}, {"queue_depth", frames_queue_depth}};
  j["log_level"] = log_level;
  j["realtime"] = realtime;
  j["time_scale"] = time_scale;
  nlohmann::json routes = nlohmann::json::array();
  for (const auto& r : cell.routes) routes.push_back({{"match", r.match}, {"plugin", r.plugin}});
  j["cell"] = {{"file", cell.file},
               {"name", cell.name},
               {"model_path", cell.model_path},
               {"actions", routes},
               {"plugins", cell.plugin_config},
               {"worlds", cell.world_plugins},
               {"seeds", cell.seeds},
               {"record_frames", {{"enabled", cell.record_frames.enabled},
                                  {"cameras", cell.record_frames.cameras},
                                  {"every", cell.record_frames.every},
                                  {"max_bytes", cell.record_frames.max_bytes}}},
               {"description", nlohmann::json::parse(cell.DescriptionJson())},
               {"description_sha256", hrc::cell::Sha256Hex(cell.DescriptionJson())}};
  return j;
}

}  // namespace hrc::core
