// daemon/core/events.cc — encode/decode of the payloads in docs/events.md.
#include "daemon/core/events.h"

#include <charconv>

namespace hrc::core {
namespace {

struct TypeEntry {
  uint16_t type;
  std::string_view name;
};
constexpr TypeEntry kTypes[] = {
    {rt::kActionResult, "action_result"}, {rt::kHumanSignal, "human_signal"},
    {rt::kObservation, "observation"},    {rt::kTimerFired, "timer_fired"},
    {rt::kOperatorCommand, "operator_command"}, {rt::kStep, "step"},
    {rt::kRunStart, "run_start"},         {rt::kSnapshotMark, "snapshot_mark"},
    {rt::kShutdown, "shutdown"},          {rt::kOperatorRepair, "operator_repair"},
    {rt::kDiscard, "discard"},            {rt::kPluginHealth, "plugin_health"},
};

// Field readers: every error is "seq N: <type>.<field>: expected ...".
class Reader {
 public:
  Reader(const nlohmann::json& j, uint16_t type, uint64_t seq) : j_(j), type_(type), seq_(seq) {}

  Status Object() const {
    if (!j_.is_object()) return Err("", "expected a JSON object, got " + std::string(j_.type_name()));
    return Status::Ok();
  }
  Status Str(const char* f, std::string* out, bool required = true) const {
    auto it = j_.find(f);
    if (it == j_.end()) return required ? Err(f, "missing") : Status::Ok();
    if (!it->is_string()) return Err(f, "expected a string, got " + std::string(it->type_name()));
    *out = it->get<std::string>();
    return Status::Ok();
  }
  Status I64(const char* f, int64_t* out, bool required = true) const {
    auto it = j_.find(f);
    if (it == j_.end()) return required ? Err(f, "missing") : Status::Ok();
    if (!it->is_number_integer()) return Err(f, "expected an integer, got " + it->dump());
    if (it->is_number_unsigned() && it->get<uint64_t>() > uint64_t(INT64_MAX)) {
      return Err(f, "out of range: " + it->dump());
    }
    *out = it->get<int64_t>();
    return Status::Ok();
  }
  Status U64(const char* f, uint64_t* out, bool required = true) const {
    auto it = j_.find(f);
    if (it == j_.end()) return required ? Err(f, "missing") : Status::Ok();
    if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0)) {
      return Err(f, "expected a non-negative integer, got " + it->dump());
    }
    *out = it->get<uint64_t>();
    return Status::Ok();
  }
  Status Obj(const char* f, nlohmann::json* out, bool required = false) const {
    auto it = j_.find(f);
    if (it == j_.end()) return required ? Err(f, "missing") : Status::Ok();
    if (!it->is_object()) return Err(f, "expected an object, got " + std::string(it->type_name()));
    *out = *it;
    return Status::Ok();
  }
  Status Arr(const char* f, nlohmann::json* out, bool required = true) const {
    auto it = j_.find(f);
    if (it == j_.end()) return required ? Err(f, "missing") : Status::Ok();
    if (!it->is_array()) return Err(f, "expected an array, got " + std::string(it->type_name()));
    *out = *it;
    return Status::Ok();
  }
  Status Err(std::string_view f, const std::string& what) const {
    std::string field(TypeName(type_));
    if (!f.empty()) field += "." + std::string(f);
    return InvalidArgument("seq " + std::to_string(seq_) + ": " + field + ": " + what);
  }

 private:
  const nlohmann::json& j_;
  uint16_t type_;
  uint64_t seq_;
};

}  // namespace

RecordClass ClassOf(uint16_t type) {
  switch (type >> 8) {
    case 1: return RecordClass::kInput;
    case 2: return RecordClass::kDerived;
    case 3: return RecordClass::kMeta;
    default: return RecordClass::kUnknown;
  }
}

std::string_view TypeName(uint16_t type) {
  for (const auto& e : kTypes) {
    if (e.type == type) return e.name;
  }
  return "unknown";
}

std::optional<uint16_t> TypeFromName(std::string_view name) {
  for (const auto& e : kTypes) {
    if (e.name == name) return e.type;
  }
  return std::nullopt;
}

std::string RequestId::ToString() const {
  return std::to_string(seq) + "." + std::to_string(index);
}

Result<RequestId> RequestId::Parse(std::string_view s) {
  auto dot = s.find('.');
  RequestId id;
  if (dot == std::string_view::npos || dot == 0 || dot + 1 >= s.size()) {
    return InvalidArgument("request id '" + std::string(s) + "': expected seq.index, e.g. 42.0");
  }
  auto r1 = std::from_chars(s.data(), s.data() + dot, id.seq);
  auto r2 = std::from_chars(s.data() + dot + 1, s.data() + s.size(), id.index);
  if (r1.ec != std::errc() || r1.ptr != s.data() + dot || r2.ec != std::errc() ||
      r2.ptr != s.data() + s.size()) {
    return InvalidArgument("request id '" + std::string(s) + "': expected seq.index, e.g. 42.0");
  }
  return id;
}

nlohmann::json ToJson(const InputEvent& e) {
  nlohmann::json j;
  j["vtime"] = e.vtime;
  j["source"] = e.source;
  j["counter"] = e.counter;
  switch (e.type) {
    case rt::kTimerFired:
      j["timer"] = e.request.ToString();
      break;
    case rt::kActionResult:
      j["request"] = e.request.ToString();
      j["outcome"] = e.outcome;
      j["result"] = e.result;
      break;
    default:
      j["name"] = e.name;
      j["args"] = e.args;
      if (!e.client_request_id.empty()) j["client_request_id"] = e.client_request_id;
      if (!e.request_fingerprint.empty()) j["request_fingerprint"] = e.request_fingerprint;
      break;
  }
  return j;
}

Result<InputEvent> InputFromJson(uint16_t type, const nlohmann::json& j, uint64_t seq) {
  Reader r(j, type, seq);
  InputEvent e;
  e.type = type;
  if (ClassOf(type) != RecordClass::kInput) return r.Err("", "not an input record type");
  HRC_RETURN_IF_ERROR(r.Object());
  HRC_RETURN_IF_ERROR(r.I64("vtime", &e.vtime));
  HRC_RETURN_IF_ERROR(r.Str("source", &e.source));
  HRC_RETURN_IF_ERROR(r.U64("counter", &e.counter));
  if (type == rt::kActionResult) {
    std::string id;
    HRC_RETURN_IF_ERROR(r.Str("request", &id));
    auto rid = RequestId::Parse(id);
    if (!rid.ok()) return r.Err("request", rid.status().message());
    e.request = *rid;
    HRC_RETURN_IF_ERROR(r.Str("outcome", &e.outcome));
    if (e.outcome != "ok" && e.outcome != "failure" && e.outcome != "timeout") {
      return r.Err("outcome", "expected ok, failure or timeout, got '" + e.outcome + "'");
    }
    HRC_RETURN_IF_ERROR(r.Obj("result", &e.result, true));
  } else if (type == rt::kTimerFired) {
    std::string id;
    HRC_RETURN_IF_ERROR(r.Str("timer", &id));
    auto rid = RequestId::Parse(id);
    if (!rid.ok()) return r.Err("timer", rid.status().message());
    e.request = *rid;
  } else {
    HRC_RETURN_IF_ERROR(r.Str("name", &e.name));
    if (e.name.empty()) return r.Err("name", "must not be empty");
    HRC_RETURN_IF_ERROR(r.Obj("args", &e.args, true));
    HRC_RETURN_IF_ERROR(r.Str("client_request_id", &e.client_request_id, false));
    HRC_RETURN_IF_ERROR(r.Str("request_fingerprint", &e.request_fingerprint, false));
  }
  return e;
}

nlohmann::json ToJson(const StepRecord& s) {
  nlohmann::json j = s.body.is_object() ? s.body : nlohmann::json::object();
  j["input_seq"] = s.input_seq;
  j["vtime"] = s.vtime;
  j["state_hash"] = s.state_hash;
  j["active"] = s.active;
  return j;
}

Result<StepRecord> StepFromJson(const nlohmann::json& j, uint64_t seq) {
  Reader r(j, rt::kStep, seq);
  StepRecord s;
  HRC_RETURN_IF_ERROR(r.Object());
  HRC_RETURN_IF_ERROR(r.U64("input_seq", &s.input_seq));
  HRC_RETURN_IF_ERROR(r.I64("vtime", &s.vtime));
  HRC_RETURN_IF_ERROR(r.Str("state_hash", &s.state_hash));
  nlohmann::json active = nlohmann::json::array();
  HRC_RETURN_IF_ERROR(r.Arr("active", &active, false));
  for (const auto& a : active) {
    if (!a.is_string()) return r.Err("active", "expected an array of state names");
    s.active.push_back(a.get<std::string>());
  }
  nlohmann::json requests = nlohmann::json::array();
  HRC_RETURN_IF_ERROR(r.Arr("requests", &requests, false));
  for (size_t i = 0; i < requests.size(); ++i) {
    const auto& q = requests[i];
    std::string f = "requests[" + std::to_string(i) + "]";
    if (!q.is_object() || !q.contains("id") || !q["id"].is_string() || !q.contains("action") ||
        !q["action"].is_string()) {
      return r.Err(f, "expected {id: \"seq.index\", action, args, deadline_vtime_ns}");
    }
    if (!RequestId::Parse(q["id"].get<std::string>()).ok()) return r.Err(f + ".id", "bad id");
  }
  s.body = j;
  for (const char* k : {"input_seq", "vtime", "state_hash", "active"}) s.body.erase(k);
  return s;
}

std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_object() && b.is_object()) {
    auto ia = a.begin();
    auto ib = b.begin();
    // Both key-sorted: walk them together.
    while (ia != a.end() || ib != b.end()) {
      if (ia == a.end()) return ib.key();
      if (ib == b.end()) return ia.key();
      if (ia.key() != ib.key()) return ia.key() < ib.key() ? ia.key() : ib.key();
      if (ia.value().dump() != ib.value().dump()) return ia.key();
      ++ia;
      ++ib;
    }
    return "";
  }
  return a.dump() == b.dump() ? "" : "(whole payload)";
}

nlohmann::json ToJson(const RunStart& r) {
  return {{"run", r.run},           {"daemon_version", r.daemon_version},
          {"config", r.config},     {"model_text", r.model_text},
          {"tasks_text", r.tasks_text},
          {"model_hash", r.model_hash}, {"plugins", r.plugins},
          {"seeds", r.seeds},       {"vtime", r.vtime},
          {"wall_ns", r.wall_ns}};
}

Result<RunStart> RunStartFromJson(const nlohmann::json& j, uint64_t seq) {
  Reader rd(j, rt::kRunStart, seq);
  RunStart r;
  HRC_RETURN_IF_ERROR(rd.Object());
  HRC_RETURN_IF_ERROR(rd.U64("run", &r.run));
  HRC_RETURN_IF_ERROR(rd.Str("daemon_version", &r.daemon_version));
  HRC_RETURN_IF_ERROR(rd.Obj("config", &r.config, true));
  HRC_RETURN_IF_ERROR(rd.Str("model_text", &r.model_text));
  HRC_RETURN_IF_ERROR(rd.Str("tasks_text", &r.tasks_text, false));
  HRC_RETURN_IF_ERROR(rd.Str("model_hash", &r.model_hash));
  HRC_RETURN_IF_ERROR(rd.Arr("plugins", &r.plugins));
  HRC_RETURN_IF_ERROR(rd.Obj("seeds", &r.seeds, true));
  HRC_RETURN_IF_ERROR(rd.I64("vtime", &r.vtime));
  HRC_RETURN_IF_ERROR(rd.I64("wall_ns", &r.wall_ns, false));
  return r;
}

std::string Encode(const nlohmann::json& j) { return j.dump(); }

Result<nlohmann::json> Decode(std::string_view bytes, uint16_t type, uint64_t seq) {
  nlohmann::json j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded()) {
    return InvalidArgument("seq " + std::to_string(seq) + ": " + std::string(TypeName(type)) +
                           ": payload is not valid JSON (" + std::to_string(bytes.size()) +
                           " bytes)");
  }
  return j;
}

nlohmann::json CanonicalForDump(uint16_t type, const nlohmann::json& payload) {
  nlohmann::json j = payload;
  if (!j.is_object()) return j;
  j.erase("wall_ns");
  if (type == rt::kRunStart && j.contains("config") && j["config"].is_object()) {
    auto& c = j["config"];
    for (const char* k : {"file", "data_dir", "socket", "plugin_dirs"}) c.erase(k);
    if (c.contains("cell") && c["cell"].is_object()) {
      auto& cell = c["cell"];
      cell.erase("file");
      cell.erase("model_path");
      if (cell.contains("plugins") && cell["plugins"].is_object()) {
        for (auto& [id, sec] : cell["plugins"].items()) {
          if (sec.is_object()) sec.erase("cell_dir");
        }
      }
    }
    if (j.contains("plugins") && j["plugins"].is_array()) {
      for (auto& p : j["plugins"]) {
        if (p.is_object()) p.erase("file");
      }
    }
  }
  return j;
}

}  // namespace hrc::core
