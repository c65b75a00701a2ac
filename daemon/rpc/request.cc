// daemon/rpc/request.cc — parse and validate JSON-RPC 2.0 requests (docs/protocol.md).
//
// Order of checks for a line: length, nesting depth (a pre-scan before nlohmann builds a
// tree, so a hostile "[[[[..." never costs more than one pass), JSON syntax and UTF-8
// (nlohmann rejects ill-formed UTF-8 and unpaired surrogates in strings) and duplicate
// object keys at any level (docs/protocol.md "Requests and answers": nlohmann would keep the
// last silently, so the tree is built through a SAX handler that refuses the second one),
// then the envelope of each request, then the params of its method.
#include "daemon/rpc/request.h"

#include <algorithm>
#include <initializer_list>
#include <string>
#include <unordered_set>

namespace hrc::rpc {
namespace {

using nlohmann::json;

constexpr size_t kMaxRequestIdBytes = 128;
constexpr size_t kMaxSignalNameBytes = 256;
constexpr size_t kMaxReasonBytes = 1024;

RpcError Err(int code, std::string message) { return RpcError{code, std::move(message)}; }

// Deepest nesting of [ and { outside strings; stops counting once past `limit`.
size_t NestingDepth(std::string_view s, size_t limit) {
  size_t depth = 0, max_depth = 0;
  bool in_string = false, escaped = false;
  for (char c : s) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '[':
      case '{':
        max_depth = std::max(max_depth, ++depth);
        if (max_depth > limit) return max_depth;
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      default:
        break;
    }
  }
  return max_depth;
}

// Builds the tree exactly as json::parse does (nlohmann's own DOM builder, which json::parse
// uses too), and refuses the second occurrence of a key in one object, remembering where
// it was. Keys of the open objects live in one flat vector (a frame remembers where its
// keys begin), searched linearly while an object is small and through a hash set once it
// has more than kLinearKeys, so a hostile object of 100k keys stays linear.
class DuplicateKeyRefusingSax {
 public:
  using Dom = nlohmann::detail::json_sax_dom_parser<json>;
  explicit DuplicateKeyRefusingSax(json* root) : dom_(*root, /*allow_exceptions=*/true) {}

  bool null() { return Value() && dom_.null(); }
  bool boolean(bool v) { return Value() && dom_.boolean(v); }
  bool number_integer(json::number_integer_t v) { return Value() && dom_.number_integer(v); }
  bool number_unsigned(json::number_unsigned_t v) { return Value() && dom_.number_unsigned(v); }
  bool number_float(json::number_float_t v, const std::string& s) {
    return Value() && dom_.number_float(v, s);
  }
  bool string(std::string& v) { return Value() && dom_.string(v); }
  bool binary(json::binary_t& v) { return Value() && dom_.binary(v); }
  bool start_object(std::size_t n) {
    if (!Value()) return false;
    frames_.push_back(Frame{true, 0, keys_.size(), nullptr});
    return dom_.start_object(n);
  }
  bool key(std::string& k) {
    Frame& f = frames_.back();
    const size_t count = keys_.size() - f.keys_begin;
    bool seen = false;
    if (f.big) {
      seen = !f.big->insert(k).second;
    } else {
      seen = std::find(keys_.begin() + static_cast<std::ptrdiff_t>(f.keys_begin), keys_.end(), k) !=
             keys_.end();
      if (!seen && count + 1 > kLinearKeys) {
        f.big = std::make_unique<std::unordered_set<std::string>>(
            keys_.begin() + static_cast<std::ptrdiff_t>(f.keys_begin), keys_.end());
        f.big->insert(k);
      }
    }
    if (seen) {
      duplicate_ = k;
      where_ = Path();
      return false;  // sax_parse stops and returns false
    }
    keys_.push_back(k);  // also when `big`: the path reads the current key from here
    return dom_.key(k);
  }
  bool end_object() {
    keys_.resize(frames_.back().keys_begin);
    frames_.pop_back();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) {
    if (!Value()) return false;
    frames_.push_back(Frame{false, 0, keys_.size(), nullptr});
    return dom_.start_array(n);
  }
  bool end_array() {
    frames_.pop_back();
    return dom_.end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t pos, const std::string& token, const Exception& ex) {
    return dom_.parse_error(pos, token, ex);  // throws ex, as json::parse does
  }

  // Set when parsing stopped at a duplicate key.
  const std::optional<std::string>& duplicate() const { return duplicate_; }
  // Where the object holding the duplicate is, e.g. "params.args", "[1].params", "" (the
  // top-level object).
  const std::string& where() const { return where_; }

 private:
  static constexpr size_t kLinearKeys = 32;
  struct Frame {
    bool object;
    size_t index;       // arrays: elements begun so far
    size_t keys_begin;  // objects: first key of this object in keys_
    std::unique_ptr<std::unordered_set<std::string>> big;
  };
  // Counts a new element in an enclosing array (for the path).
  bool Value() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
    return true;
  }
  // The path of the innermost open object (the last frame).
  std::string Path() const {
    std::string p;
    for (size_t i = 0; i + 1 < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      if (f.object) {
        if (!p.empty()) p += '.';
        p += keys_[frames_[i + 1].keys_begin - 1];  // this object's current key
      } else {
        p += "[" + std::to_string(f.index - 1) + "]";
      }
    }
    return p;
  }
  Dom dom_;
  std::vector<Frame> frames_;
  std::vector<std::string> keys_;
  std::optional<std::string> duplicate_;
  std::string where_;
};

// nlohmann's what() starts with "[json.exception.parse_error.101] "; drop that prefix.
std::string CleanMessage(const char* what) {
  std::string m(what);
  if (!m.empty() && m[0] == '[') {
    size_t close = m.find("] ");
    if (close != std::string::npos) m.erase(0, close + 2);
  }
  return m;
}

std::string TypeName(const json& v) {
  if (v.is_number_float()) return "a fractional or out-of-range number";
  if (v.is_number_integer() && !v.is_number_unsigned()) return "a negative integer";
  return std::string("a") + (v.is_object() || v.is_array() ? "n " : " ") + v.type_name();
}

bool AsUint(const json& v, uint64_t* out) {
  if (v.is_number_unsigned()) {
    *out = v.get<uint64_t>();
    return true;
  }
  if (v.is_number_integer() && v.get<int64_t>() >= 0) {
    *out = static_cast<uint64_t>(v.get<int64_t>());
    return true;
  }
  return false;
}

// Checks that `params` has only `allowed` keys.
std::optional<RpcError> OnlyKeys(std::string_view method, const json& params,
                                 std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : params.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return Err(kInvalidParams, std::string(method) + ": unknown param \"" + key +
                                     "\"; allowed: " + (list.empty() ? "none" : list));
    }
  }
  return std::nullopt;
}

std::optional<RpcError> GetUint(std::string_view method, const json& params, const char* key,
                                bool required, uint64_t* out, bool* present = nullptr) {
  auto it = params.find(key);
  if (present) *present = it != params.end();
  if (it == params.end()) {
    if (!required) return std::nullopt;
    return Err(kInvalidParams,
               std::string(method) + ": missing param \"" + key + "\" (a non-negative integer)");
  }
  if (!AsUint(*it, out)) {
    return Err(kInvalidParams, std::string(method) + ": param \"" + key +
                                   "\" must be a non-negative integer below 2^64, got " +
                                   TypeName(*it));
  }
  return std::nullopt;
}

std::optional<RpcError> GetString(std::string_view method, const json& params, const char* key,
                                  size_t max_bytes, bool allow_empty,
                                  std::optional<std::string>* out) {
  auto it = params.find(key);
  if (it == params.end()) return std::nullopt;
  if (!it->is_string()) {
    return Err(kInvalidParams, std::string(method) + ": param \"" + key +
                                   "\" must be a string, got " + TypeName(*it));
  }
  const std::string& s = it->get_ref<const std::string&>();
  if ((!allow_empty && s.empty()) || s.size() > max_bytes) {
    return Err(kInvalidParams, std::string(method) + ": param \"" + key + "\" must be " +
                                   (allow_empty ? "0" : "1") + ".." + std::to_string(max_bytes) +
                                   " bytes, got " + std::to_string(s.size()));
  }
  *out = s;
  return std::nullopt;
}

std::optional<RpcError> ValidateParams(const json& params, const ParseLimits& limits, Request* r) {
  const std::string_view m = r->info->name;
  switch (r->info->method) {
    case Method::kDaemonStatus:
    case Method::kStateGet:
    case Method::kPluginsList:
      return OnlyKeys(m, params, {});
    case Method::kStateAt:
      if (auto e = OnlyKeys(m, params, {"seq"})) return e;
      return GetUint(m, params, "seq", true, &r->seq);
    case Method::kEventsRange: {
      if (auto e = OnlyKeys(m, params, {"from", "to", "limit"})) return e;
      if (auto e = GetUint(m, params, "from", false, &r->from)) return e;
      if (auto e = GetUint(m, params, "to", false, &r->to)) return e;
      bool has_limit = false;
      r->limit = limits.max_range_limit;
      if (auto e = GetUint(m, params, "limit", false, &r->limit, &has_limit)) return e;
      if (r->from > r->to) {
        return Err(kInvalidParams, std::string(m) + ": \"from\" (" + std::to_string(r->from) +
                                       ") is after \"to\" (" + std::to_string(r->to) + ")");
      }
      if (r->limit == 0 || r->limit > limits.max_range_limit) {
        return Err(kInvalidParams, std::string(m) + ": \"limit\" must be 1.." +
                                       std::to_string(limits.max_range_limit) + ", got " +
                                       std::to_string(r->limit) +
                                       "; page with \"from\" = last seq + 1");
      }
      return std::nullopt;
    }
    case Method::kEventsSubscribe: {
      if (auto e = OnlyKeys(m, params, {"from"})) return e;
      uint64_t from = 0;
      bool present = false;
      if (auto e = GetUint(m, params, "from", false, &from, &present)) return e;
      if (present) r->subscribe_from = from;
      return std::nullopt;
    }
    case Method::kEventsUnsubscribe:
      if (auto e = OnlyKeys(m, params, {"subscription"})) return e;
      return GetUint(m, params, "subscription", true, &r->subscription);
    case Method::kModelGet: {
      if (auto e = OnlyKeys(m, params, {"format"})) return e;
      auto it = params.find("format");
      if (it == params.end()) return std::nullopt;
      if (*it == "json") {
        r->format = Backend::ModelFormat::kJson;
      } else if (*it == "dot") {
        r->format = Backend::ModelFormat::kDot;
      } else {
        return Err(kInvalidParams, std::string(m) +
                                       ": param \"format\" must be \"json\" or \"dot\", got " +
                                       DumpJson(*it).substr(0, 64));
      }
      return std::nullopt;
    }
    case Method::kHumanSignal: {
      if (auto e = OnlyKeys(m, params, {"name", "args", "request_id"})) return e;
      std::optional<std::string> name;
      if (auto e = GetString(m, params, "name", kMaxSignalNameBytes, false, &name)) return e;
      if (!name) {
        return Err(kInvalidParams,
                   std::string(m) + ": missing param \"name\" (the signal, e.g. \"done\")");
      }
      json args = json::object();
      if (auto it = params.find("args"); it != params.end()) {
        if (!it->is_object()) {
          return Err(kInvalidParams,
                     std::string(m) + ": param \"args\" must be an object, got " + TypeName(*it));
        }
        args = *it;
      }
      if (auto e = GetString(m, params, "request_id", kMaxRequestIdBytes, false, &r->request_id))
        return e;
      r->control_params = json{{"name", *name}, {"args", std::move(args)}};
      return std::nullopt;
    }
    case Method::kCellPause:
    case Method::kCellResume:
    case Method::kCellAbort:
    case Method::kRunNew: {
      if (auto e = OnlyKeys(m, params, {"request_id", "reason"})) return e;
      if (auto e = GetString(m, params, "request_id", kMaxRequestIdBytes, false, &r->request_id))
        return e;
      std::optional<std::string> reason;
      if (auto e = GetString(m, params, "reason", kMaxReasonBytes, true, &reason)) return e;
      r->control_params = json::object();
      if (reason) r->control_params["reason"] = *reason;
      return std::nullopt;
    }
  }
  return Err(kInternalError, "unhandled method");
}

}  // namespace

Item ParseItem(const json& value, const ParseLimits& limits) {
  Item item;
  if (!value.is_object()) {
    item.error = Err(kInvalidRequest, "a request must be a JSON object, got " + TypeName(value));
    return item;
  }
  auto id = value.find("id");
  if (id == value.end()) {
    item.notification = true;
  } else if (id->is_null() || id->is_string() || id->is_number_integer()) {
    item.id = *id;
  } else {
    item.error =
        Err(kInvalidRequest, "\"id\" must be a string, an integer or null, got " + TypeName(*id));
    return item;
  }
  for (const auto& [key, v] : value.items()) {
    if (key != "jsonrpc" && key != "id" && key != "method" && key != "params") {
      item.notification = false;  // answer, so the client learns of its mistake
      item.error = Err(kInvalidRequest,
                       "unknown member \"" + key + "\"; a request has jsonrpc, id, method, params");
      return item;
    }
  }
  auto version = value.find("jsonrpc");
  if (version == value.end() || *version != "2.0") {
    item.notification = false;
    item.error = Err(kInvalidRequest, "\"jsonrpc\" must be the string \"2.0\"");
    return item;
  }
  auto method = value.find("method");
  if (method == value.end() || !method->is_string()) {
    item.notification = false;
    item.error = Err(kInvalidRequest,
                     "\"method\" must be a string, got " +
                         (method == value.end() ? std::string("nothing") : TypeName(*method)));
    return item;
  }
  const std::string& name = method->get_ref<const std::string&>();
  const MethodInfo* info = FindMethod(name);
  if (info == nullptr) {
    std::string shown = name.substr(0, 128);
    if (name.rfind(kReservedPrefix, 0) == 0) {
      item.error = Err(kMethodNotFound, "method \"" + shown +
                                            "\" is reserved for the allocation API and not "
                                            "implemented yet");
    } else {
      item.error = Err(kMethodNotFound,
                       "unknown method \"" + shown + "\"; see docs/protocol.md for the list");
    }
    return item;
  }
  static const json kEmpty = json::object();
  const json* params = &kEmpty;
  if (auto p = value.find("params"); p != value.end()) {
    if (p->is_array()) {
      item.error = Err(kInvalidParams, std::string(info->name) +
                                           ": params must be an object (by name), not an array");
      return item;
    }
    if (!p->is_object()) {
      item.notification = false;
      item.error = Err(kInvalidRequest, "\"params\" must be an object, got " + TypeName(*p));
      return item;
    }
    params = &*p;
  }
  Request r;
  r.info = info;
  if (auto e = ValidateParams(*params, limits, &r)) {
    item.error = *e;
    return item;
  }
  item.request = std::move(r);
  return item;
}

ParsedMessage ParseMessage(std::string_view line, const ParseLimits& limits) {
  ParsedMessage msg;
  auto fail = [&](int code, std::string message) {
    Item item;
    item.error = Err(code, std::move(message));
    msg.items.push_back(std::move(item));
    return msg;
  };
  if (line.size() > limits.max_line_bytes) {
    return fail(kLimitExceeded, "request line of " + std::to_string(line.size()) +
                                    " bytes exceeds the limit of " +
                                    std::to_string(limits.max_line_bytes) + " bytes");
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (NestingDepth(line, limits.max_depth) > limits.max_depth) {
    return fail(kParseError, "nesting deeper than " + std::to_string(limits.max_depth) +
                                 " levels of arrays/objects");
  }
  json value;
  try {
    DuplicateKeyRefusingSax sax(&value);
    if (!json::sax_parse(line.begin(), line.end(), &sax) && sax.duplicate()) {
      std::string key = DumpJson(json(*sax.duplicate())).substr(0, 200);
      std::string where = sax.where().empty() ? "the request object" : sax.where().substr(0, 200);
      return fail(kInvalidRequest, "duplicate key " + key + " in " + where +
                                       "; each key may appear once per object");
    }
  } catch (const json::exception& e) {
    return fail(kParseError, "parse error: " + CleanMessage(e.what()));
  }
  if (value.is_array()) {
    msg.batch = true;
    if (value.empty()) {
      msg.batch = false;
      return fail(kInvalidRequest, "empty batch array");
    }
    if (value.size() > limits.max_batch) {
      msg.batch = false;
      return fail(kInvalidRequest, "batch of " + std::to_string(value.size()) +
                                       " requests exceeds the limit of " +
                                       std::to_string(limits.max_batch));
    }
    for (const json& v : value) msg.items.push_back(ParseItem(v, limits));
    return msg;
  }
  msg.items.push_back(ParseItem(value, limits));
  return msg;
}

std::string DumpJson(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string EncodeResult(const json& id, std::string_view result_json) {
  std::string out = "{\"jsonrpc\":\"2.0\",\"id\":";
  out += DumpJson(id);
  out += ",\"result\":";
  out += result_json;
  out += '}';
  return out;
}

std::string EncodeError(const json& id, const RpcError& error) {
  json e = {{"code", error.code}, {"message", error.message}};
  return "{\"jsonrpc\":\"2.0\",\"id\":" + DumpJson(id) + ",\"error\":" + DumpJson(e) + "}";
}

std::string EncodeNotification(std::string_view method, std::string_view params_json) {
  std::string out = "{\"jsonrpc\":\"2.0\",\"method\":";
  out += DumpJson(json(std::string(method)));
  out += ",\"params\":";
  out += params_json;
  out += '}';
  return out;
}

json ControlReplyJson(const ControlReply& reply) {
  json j = {
      {"seq", reply.seq},
      {"outcome", reply.outcome == ControlReply::Outcome::kAccepted ? "accepted" : "ignored"}};
  if (!reply.reason.empty()) j["reason"] = reply.reason;
  return j;
}

}  // namespace hrc::rpc
