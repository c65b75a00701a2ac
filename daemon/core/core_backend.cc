// daemon/core/core_backend.cc — the core's rpc::Backend: status, the published state,
// state.at, events, the model, plugins, subscriptions and the control methods
// (docs/protocol.md).
#include <algorithm>
#include <filesystem>

#include "daemon/core/core.h"
#include "daemon/core/core_internal.h"
#include "daemon/model/digest.h"
#include "store/scan.h"

namespace hrc::core {
namespace {

// docs/events.md "request_fingerprint": hex SHA-256 of "<method> <canonical params>".
std::string Fingerprint(const std::string& method, const json& params) {
  return model::digest::Hex(model::digest::Sha256Raw(method + " " + Encode(params)));
}

const char* ClassName(uint16_t type) {
  switch (ClassOf(type)) {
    case RecordClass::kInput:
      return "input";
    case RecordClass::kDerived:
      return "derived";
    case RecordClass::kMeta:
      return "meta";
    default:
      return "unknown";
  }
}

}  // namespace

json EventJson(const store::Record& r) {
  json payload = json::parse(r.payload, nullptr, false);
  if (payload.is_discarded()) payload = nullptr;
  return {{"seq", r.seq},
          {"type", std::string(TypeName(r.type))},
          {"class", ClassName(r.type)},
          {"wall_ns", r.wall_time_ns},
          {"payload", payload}};
}

// --- Backend --------------------------------------------------------------
Result<json> Core::Status() {
  Impl& C = *impl_;
  json j;
  j["run"] = {{"id", C.store->log_id().Hex() + "/" + std::to_string(C.run)},
              {"number", C.run},
              {"started_seq", C.run_start_seq},
              {"model_hash", C.model_hash},
              {"cell", C.cfg.cell.name}};
  std::error_code ec;
  j["data_dir"] = std::filesystem::absolute(C.cfg.data_dir, ec).string();
  j["durable_seq"] = C.store->durable_seq();
  {
    std::lock_guard<std::mutex> lock(C.qmu);
    j["queue_depth"] = C.queue.size();
    // What the core waits for before it folds (a world cell), and what the watchdog let go
    // of (hangs: still unanswered, no longer waited for). Per plugin: plugins[].in_flight.
    j["in_flight"] = {{"requests", C.nonworld_in_flight.size()},
                      {"messages", C.messages_in_flight.size()},
                      {"released", C.released_nonworld.size() + C.released_messages.size()},
                      {"starts", C.host ? C.host->starts_in_flight() : 0}};
  }
  std::vector<double> v;
  {
    std::lock_guard<std::mutex> lock(C.pmu);
    v = C.sync_us;
  }
  std::sort(v.begin(), v.end());
  auto pct = [&](double q) {
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, size_t(q * v.size()))];
  };
  j["fsync_latency_us"] = {
      {"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", v.empty() ? 0.0 : v.back()}};
  json plugins = json::array();
  for (const auto& p : C.host->List()) plugins.push_back(p.ToJson());
  j["plugins"] = plugins;
  // hrc.frames/1: cameras, rings, subscribers and drops (docs/protocol.md, daemon.status).
  j["frames"] = C.host ? C.host->frames().StatusJson() : json::object();
  // record_frames: what is recorded, and whether and why it stopped (docs/log-format.md).
  if (C.recorder) j["frames_recording"] = C.recorder->StatusJson();
  auto h = C.store->health();
  j["degraded"] = h.state == store::HealthState::kOk ? json(nullptr)
                  : h.state == store::HealthState::kReadOnly
                      ? json("read-only: " + h.status.message())
                      : json("failed: " + h.status.message());
  j["vtime_ns"] = now_.load();
  j["finished"] = finished_.load();
  j["paused"] = C.paused.load();
  return j;
}

Result<rpc::JsonText> Core::StateGet() {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  if (!impl_->published) return Unavailable("no state published yet");
  return impl_->published;
}

Result<rpc::JsonText> Core::StateAt(uint64_t seq) {
  uint64_t durable = impl_->store->durable_seq();
  if (seq > durable) {
    return NotFound("seq " + std::to_string(seq) + " is past the durable end " +
                    std::to_string(durable));
  }
  auto rd = impl_->store->ReadFrom(1);
  if (!rd.ok()) return rd.status();
  store::Reader* r = rd->get();
  if (seq == 0) {
    // Before any record: the initial state of the model the log's first run recorded
    // (docs/protocol.md, "state.at").
    store::Record first;
    auto more = r->Next(&first);
    if (!more.ok()) return more.status();
    if (!*more || first.type != rt::kRunStart) {
      return NotFound(
          "state.at seq 0: the log does not begin with a run_start record, so it "
          "names no model to take the initial state of");
    }
    auto p = Decode(first.payload, first.type, first.seq);
    if (!p.ok()) return p.status();
    auto rs = RunStartFromJson(*p, first.seq);
    if (!rs.ok()) return rs.status();
    std::shared_ptr<const model::Model> m = impl_->model;
    if (rs->model_hash != impl_->model_hash) {
      auto lm = model::LoadModelText(
          rs->model_text, "run_start@1", "",
          rs->tasks_text.empty() ? std::nullopt : std::optional<std::string>(rs->tasks_text));
      if (!lm.ok()) return lm.status().Prefixed("seq 1: the recorded model does not load");
      m = *lm;
    }
    return rpc::MakeJsonText(StateJson(*m, model::InitialState(*m), 0));
  }
  ReplayOptions o;
  o.until = seq;
  auto rep = Replay([r](store::Record* rec) { return r->Next(rec); }, o);
  if (!rep.ok()) return rep.status();
  if (rep->state.is_null()) {
    return NotFound("state.at seq " + std::to_string(seq) +
                    ": no run_start at or before it, so no model to fold with");
  }
  return rpc::MakeJsonText(rep->state);
}

Result<std::vector<rpc::Event>> Core::EventsRange(uint64_t from, uint64_t to, uint64_t limit) {
  std::vector<rpc::Event> out;
  uint64_t durable = impl_->store->durable_seq();
  if (from == 0) from = 1;
  if (from > durable) return out;
  HRC_RETURN_IF_ERROR(store::ForEachRecord(*impl_->store, from, [&](const store::Record& r) {
    if (out.size() >= limit || r.seq > to) return false;
    out.push_back({r.seq, rpc::MakeJsonText(EventJson(r))});
    return out.size() < limit;
  }));
  return out;
}

Result<rpc::JsonText> Core::ModelGet(ModelFormat format) {
  const Impl& C = *impl_;
  json j;
  if (format == ModelFormat::kDot) {
    j = {{"format", "dot"}, {"text", model::ToDot(*C.model)}};
  } else {
    j = {{"format", "json"}, {"model", model::ModelToJson(*C.model)}};
  }
  j["hash"] = C.model_hash;
  j["name"] = model::Summarize(*C.model).name;
  return rpc::MakeJsonText(j);
}

Result<rpc::JsonText> Core::PluginsList() {
  json a = json::array();
  for (const auto& p : impl_->host->List()) a.push_back(p.ToJson());
  return rpc::MakeJsonText(json{{"plugins", a}});
}

Result<rpc::Subscription> Core::Subscribe(std::shared_ptr<rpc::EventSink> sink) {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  rpc::Subscription s;
  s.id = impl_->next_sub++;
  s.after_seq = impl_->published_seq;
  impl_->subs[s.id] = std::move(sink);
  return s;
}

void Core::Unsubscribe(rpc::SubscriptionId id) {
  std::lock_guard<std::mutex> lock(impl_->pmu);
  impl_->subs.erase(id);
}

void Core::Control(rpc::ControlRequest req, rpc::ControlDone done) {
  Item it;
  it.input.source = "socket";
  it.input.vtime = now_.load();
  it.input.client_request_id = req.request_id.value_or("");
  if (!it.input.client_request_id.empty()) {
    // What the request_id is for, in the log itself (docs/events.md "request_fingerprint").
    json params = req.params.is_object() ? req.params : json::object();
    if (req.method == rpc::Method::kHumanSignal && !params.contains("args")) {
      params["args"] = json::object();
    }
    it.input.request_fingerprint = Fingerprint(std::string(rpc::MethodName(req.method)), params);
  }
  it.done = std::move(done);
  switch (req.method) {
    case rpc::Method::kHumanSignal:
      it.input.type = rt::kHumanSignal;
      it.input.name = req.params.value("name", "");
      if (!impl_->human_signals.count(it.input.name)) {
        std::string declared;
        for (const auto& n : impl_->human_signals) declared += (declared.empty() ? "" : ", ") + n;
        (*it.done)(InvalidArgument(
            "human.signal: the model declares no human signal '" + it.input.name +
            "' (declared: " + (declared.empty() ? "none" : declared) + "); nothing was appended"));
        return;
      }
      it.input.args = req.params.contains("args") && req.params["args"].is_object()
                          ? req.params["args"]
                          : json::object();
      break;
    case rpc::Method::kCellPause:
      it.control = "pause";
      break;
    case rpc::Method::kCellResume:
      it.control = "resume";
      break;
    case rpc::Method::kCellAbort:
      it.control = "abort";
      break;
    case rpc::Method::kRunNew:
      it.control = "run.new";
      break;
    default:
      (*it.done)(InvalidArgument("not a control method"));
      return;
  }
  if (!it.control.empty()) {
    it.input.type = rt::kOperatorCommand;
    it.input.name = it.control;
    it.input.args = req.params.is_object() ? req.params : json::object();
    it.input.args["uid"] = static_cast<int64_t>(req.peer.uid);
  }
  if (const size_t bytes = InputBytes(it.input); bytes > kMaxPayload) {
    // Measured after canonical encoding: a line under the socket's limit can grow (1e15
    // is written 1000000000000000.0). Refused here, nothing appended (docs/protocol.md).
    (*it.done)(InvalidArgument(MethodOf(it.input.type, it.input.name) + ": the input encodes to " +
                               std::to_string(bytes) + " bytes, above the log's " +
                               std::to_string(kMaxPayload) +
                               "-byte payload limit (max_payload_bytes); nothing was appended. "
                               "Send smaller args"));
    return;
  }
  impl_->Enqueue(std::move(it), false);
}

}  // namespace hrc::core
