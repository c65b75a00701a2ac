// daemon/core/core_open.cc — Core::Open: the model, the plugins' checks, the store, the scan
// of the log after the checkpoint, the fold of the current run from the newest snapshot,
// the run start or the resumption of the worlds and of in-flight requests; the run start
// records; the snapshot and checkpoint writer (docs/architecture.md, docs/events.md
// "Checkpoint").
#include <spdlog/spdlog.h>
#include <sys/un.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "daemon/core/core.h"
#include "daemon/core/core_internal.h"
#include "daemon/core/rerun.h"

namespace hrc::core {

std::string SnapshotKey(const std::string& model_hash) {
  return model_hash + "/HRCMS1/" + HRCD_VERSION;
}

std::string CheckpointKey() { return std::string("core-checkpoint/1/") + HRCD_VERSION; }

host::HostOptions HostOptionsOf(const DaemonConfig& config) {
  host::HostOptions ho;
  for (const auto& d : config.plugin_dirs) ho.plugin_dirs.emplace_back(d);
  ho.plugin_config = config.cell.plugin_config;
  for (const auto& r : config.cell.routes) {
    std::string rule = r.match;
    if (!rule.empty() && rule.back() == '*') rule.pop_back();
    ho.routes[rule] = r.plugin;
  }
  ho.hang_timeout = std::chrono::milliseconds(config.watchdog_hang_ms);
  ho.max_hangs = static_cast<int>(config.watchdog_max_hangs);
  // hrc.frames/1: lockstep in virtual time, drop-oldest under --realtime (docs/plugins.md).
  ho.frames.realtime = config.realtime;
  ho.frames.ring_slots = config.frames_ring_slots;
  ho.frames.queue_depth = config.frames_queue_depth;
  // hrc.cell/1: the description loaded once with the cell file, as the run start records it.
  ho.cell_json = config.cell.DescriptionJson();
  return ho;
}

Result<std::vector<host::PluginInfo>> ValidatePlugins(const DaemonConfig& config) {
  auto infos = host::PluginHost::Validate(HostOptionsOf(config));
  if (!infos.ok()) return infos.status().Prefixed("loading plugins");
  for (const std::string& w : config.cell.world_plugins) {
    if (std::none_of(infos->begin(), infos->end(), [&](const host::PluginInfo& i) {
          return i.id == w && i.kind == HRC_KIND_WORLD;
        })) {
      return FailedPrecondition(config.cell.file + ": worlds: plugin '" + w +
                                "' is not a loaded hrc.world/1 plugin (check plugin_dirs)");
    }
  }
  return infos;
}

void Core::Impl::Remember(const std::string& rid, DedupEntry e) {
  auto old = dedup.find(rid);
  if (old != dedup.end()) dedup_order.erase(old->second.seq);
  dedup_order[e.seq] = rid;
  dedup[rid] = std::move(e);
  while (dedup.size() > kDedupRetention) {
    dedup.erase(dedup_order.begin()->second);
    dedup_order.erase(dedup_order.begin());
  }
}

// The answer for a request whose request_id is remembered: the first answer when it is
// the same request, else -32602 naming what the request_id was used for.
Result<rpc::ControlReply> Core::Impl::DedupAnswer(const InputEvent& in, const DedupEntry& d) const {
  const bool same = !d.fingerprint.empty() && !in.request_fingerprint.empty()
                        ? d.fingerprint == in.request_fingerprint
                        : d.type == in.type && d.name == in.name;
  if (!same) {
    return InvalidArgument("request_id \"" + in.client_request_id + "\" was already used for " +
                           MethodOf(d.type, d.name) + " at seq " + std::to_string(d.seq) +
                           "; use a fresh request_id (nothing was appended)");
  }
  rpc::ControlReply r;
  r.seq = d.seq;
  r.outcome =
      d.accepted ? rpc::ControlReply::Outcome::kAccepted : rpc::ControlReply::Outcome::kIgnored;
  r.reason = d.reason;
  return r;
}

RunStart Core::Impl::MakeRunStart() {
  RunStart rs;
  rs.run = run + 1;
  rs.daemon_version = HRCD_VERSION;
  rs.config = cfg.ToJson();
  rs.model_text = cfg.cell.model_text;
  rs.tasks_text = model::TasksText(*model);
  rs.model_hash = model_hash;
  rs.plugins = json::array();
  if (host) {
    for (const auto& p : host->List()) {
      json entry = {{"id", p.id},
                    {"version", p.version},
                    {"kind", p.kind},
                    {"file", p.file},
                    {"sha256", p.sha256}};
      // hrc.replay/1: what replay re-runs through this file (docs/plugins.md).
      const auto rerun = DeclaredRerunActions(*host, p);
      if (!rerun.empty()) entry["rerun"] = rerun;
      rs.plugins.push_back(std::move(entry));
    }
  }
  rs.seeds = cfg.cell.seeds;
  rs.vtime = self->now_.load();
  rs.wall_ns = WallNs();
  return rs;
}

// Appends a run start (and its step) to `recs`.
hrc::Status Core::Impl::NewRunRecords(std::vector<std::pair<uint16_t, std::string>>* recs,
                                      std::vector<Effects>* effects, uint64_t* next_seq) {
  for (const auto& p : state.pending)
    Cancel({p.id.seq, p.id.index}, host::Outcome::kFailure, "a new run began");
  RunStart rs = MakeRunStart();
  run = rs.run;
  if (recorder) recorder->BeginRun(run);  // the frame recording cap counts per run
  run_start_seq = *next_seq;
  counters.clear();  // each run numbers its inputs from 0 (a restart resumes from the log)
  run_vtime = rs.vtime;
  run_model_hash = rs.model_hash;
  last_input_seq = *next_seq;
  last_vtime = rs.vtime;
  world_events.clear();
  requests_by_id.clear();
  recs->emplace_back(rt::kRunStart, Encode(ToJson(rs)));
  state = model::InitialState(*model);
  StepRecord s = Fold(*model, &state, StartInput(*next_seq, rs.vtime), &scratch);
  TrackStep(s.body);
  recs->emplace_back(rt::kStep, Encode(ToJson(s)));
  *next_seq += 2;
  effects->push_back(EffectsOf(s));
  return hrc::Status::Ok();
}

// The checkpoint (docs/events.md, "Checkpoint"): everything Open learns from the log
// up to `seq` besides the model state, which is the snapshot of the same seq. Requests no
// longer pending are dropped first, here and in memory alike, so that a resumed core
// holds what an uninterrupted one would.
json Core::Impl::CheckpointJson(uint64_t seq) {
  std::map<std::string, json> live;
  for (const auto& p : state.pending) {
    auto q = requests_by_id.find(model::ToString(p.id));
    if (q != requests_by_id.end()) live.insert(*q);
  }
  requests_by_id.swap(live);
  json d = json::array();
  for (const auto& [s, rid] : dedup_order) {
    const DedupEntry& e = dedup.at(rid);
    d.push_back(json::array({rid, e.seq, e.accepted, e.reason, e.type, e.name, e.fingerprint}));
  }
  return {{"version", 1},
          {"seq", seq},
          {"run", run},
          {"run_start_seq", run_start_seq},
          {"run_model_hash", run_model_hash},
          {"run_vtime", run_vtime},
          {"last_input_seq", last_input_seq},
          {"last_vtime", last_vtime},
          {"counters", counters},
          {"paused", paused.load()},
          {"dedup", d},
          {"world_events", world_events},
          {"requests", requests_by_id}};
}

void Core::Impl::MaybeSnapshot(bool force) {
  if (store->health().state != store::HealthState::kOk) return;  // state may be ahead
  bool due = force ||
             (cfg.snapshot_every_events > 0 && since_snapshot >= cfg.snapshot_every_events) ||
             (cfg.snapshot_every_seconds > 0 &&
              Clock::now() - last_snapshot >= std::chrono::seconds(cfg.snapshot_every_seconds));
  if (!due || store->last_seq() == 0) return;
  store::Snapshot snap;
  snap.key = SnapshotKey(model_hash);
  snap.seq = store->durable_seq();
  std::string h = model::StateHash(*model, state);
  for (size_t i = 0; i < 32 && 2 * i + 1 < h.size(); ++i) {
    snap.state_hash[i] = static_cast<uint8_t>(std::stoi(h.substr(2 * i, 2), nullptr, 16));
  }
  snap.bytes = model::EncodeState(*model, state);
  hrc::Status st = store->WriteSnapshot(snap);
  if (!st.ok()) spdlog::warn("core: snapshot at seq {} failed: {}", snap.seq, st.ToString());
  if (st.ok() && snap.seq == store->last_seq()) {
    store::Snapshot cp;
    cp.key = CheckpointKey();
    cp.seq = snap.seq;
    cp.state_hash = snap.state_hash;
    cp.bytes = Encode(CheckpointJson(snap.seq));
    st = store->WriteSnapshot(cp);
    if (!st.ok()) spdlog::warn("core: checkpoint at seq {} failed: {}", cp.seq, st.ToString());
  }
  since_snapshot = 0;
  last_snapshot = Clock::now();
}

// ---------------------------------------------------------------------------
Core::Core(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) { impl_->self = this; }

Core::~Core() {
  if (impl_->server) impl_->server->Stop();
  impl_->recorder.reset();  // subscribed to the host's frame rings
  impl_->host.reset();
}

Result<std::unique_ptr<Core>> Core::Open(const DaemonConfig& config, const CoreOptions& options) {
  auto impl = std::make_unique<Impl>();
  Impl& I = *impl;
  I.cfg = config;
  I.opts = options;
  auto m = model::LoadModelText(config.cell.model_text, config.cell.model_path,
                                std::filesystem::path(config.cell.model_path).parent_path());
  if (!m.ok()) return m.status();
  I.model = *m;
  for (const auto& in : model::ModelToJson(*I.model).value("inputs", json::array())) {
    if (in.value("kind", "") == "human_signal") I.human_signals.insert(in.value("name", ""));
  }
  // The model's own hash covers its tasks_file text: editing tasks.yaml is a new model.
  I.model_hash = model::SourceHash(*I.model);
  I.state = model::InitialState(*I.model);

  // Everything that can refuse the start is checked before the store creates anything on
  // disk (a refused start leaves no data dir behind): the model (above), the plugins — each
  // file, descriptor, ABI and route, without creating an instance — the world plugin and
  // the socket path.
  const host::HostOptions ho = HostOptionsOf(config);
  HRC_RETURN_IF_ERROR(ValidatePlugins(config).status());
  if (options.serve) {
    const std::filesystem::path sp(config.socket_path);
    std::error_code ec;
    if (config.socket_path.size() >= sizeof(sockaddr_un{}.sun_path)) {
      return InvalidArgument(
          "socket.path " + config.socket_path + " is " + std::to_string(config.socket_path.size()) +
          " bytes; a Unix socket path must be under " +
          std::to_string(sizeof(sockaddr_un{}.sun_path)) + " bytes. Choose a shorter path");
    }
    // The default socket lives in the data dir, which the store creates.
    const bool in_data_dir = std::filesystem::absolute(sp.parent_path(), ec).lexically_normal() ==
                             std::filesystem::absolute(config.data_dir, ec).lexically_normal();
    if (sp.has_parent_path() && !in_data_dir &&
        !std::filesystem::is_directory(sp.parent_path(), ec)) {
      return InvalidArgument("socket.path " + config.socket_path + ": the directory " +
                             sp.parent_path().string() +
                             " does not exist; create it or choose another path");
    }
  }

  store::Options so;
  so.dir = config.data_dir;
  so.durability = config.durability == Durability::kAlways  ? store::Durability::kAlways
                  : config.durability == Durability::kBatch ? store::Durability::kBatch
                                                            : store::Durability::kNone;
  auto st = store::Store::Open(so);
  if (!st.ok()) return st.status().Prefixed("opening the log in " + config.data_dir);
  I.store = std::move(*st);
  if (!I.store->recovery().cut.empty()) spdlog::warn("store: {}", I.store->recovery().cut);

  std::unique_ptr<Core> core(new Core(std::move(impl)));
  Impl& C = *core->impl_;

  // The newest checkpoint (docs/events.md, "Checkpoint"): what the scan below learnt
  // from the log up to its seq, so that only the records after it are read.
  C.worlds = config.cell.world_plugins;
  std::optional<json> cp;
  {
    auto c = C.store->LatestSnapshot(CheckpointKey());
    if (c.ok() && c->has_value()) {
      json j = json::parse((*c)->bytes, nullptr, false);
      if (j.is_object() && j.value("version", 0) == 1 && j.value("seq", uint64_t{0}) == (*c)->seq) {
        cp = std::move(j);
      } else {
        spdlog::warn("core: the checkpoint at seq {} does not decode; reading the whole log",
                     (*c)->seq);
      }
    }
  }

  // Scan the log (after the checkpoint): the last run start and the dedup table, O(1) per
  // record (a step record is decoded only when its input carried a request_id).
  std::optional<RunStart> last_rs;
  uint64_t scan_from = 1;
  if (cp) {
    try {
      const json& j = *cp;
      for (const auto& e : j.at("dedup")) {
        C.Remember(
            e.at(0).get<std::string>(),
            {e.at(1).get<uint64_t>(), e.at(2).get<bool>(), e.at(3).get<std::string>(),
             e.at(4).get<uint16_t>(), e.at(5).get<std::string>(), e.at(6).get<std::string>()});
      }
      if (j.at("run").get<uint64_t>() > 0) {
        RunStart rs;
        rs.run = j.at("run").get<uint64_t>();
        rs.model_hash = j.at("run_model_hash").get<std::string>();
        rs.vtime = j.at("run_vtime").get<int64_t>();
        last_rs = rs;
        C.run_start_seq = j.at("run_start_seq").get<uint64_t>();
      }
      C.last_input_seq = j.at("last_input_seq").get<uint64_t>();
      C.last_vtime = j.at("last_vtime").get<int64_t>();
      scan_from = j.at("seq").get<uint64_t>() + 1;
    } catch (const json::exception& ex) {
      spdlog::warn("core: the checkpoint does not decode ({}); reading the whole log", ex.what());
      C.dedup.clear();
      C.dedup_order.clear();
      last_rs.reset();
      C.run_start_seq = C.last_input_seq = 0;
      C.last_vtime = 0;
      cp.reset();
    }
  }
  {
    auto rd = C.store->ReadFrom(scan_from);
    if (!rd.ok()) return rd.status();
    store::Record r;
    // The request_id of input last_input_seq when its outcome is its step record's.
    std::string outcome_of;
    while (true) {
      auto more = (*rd)->Next(&r);
      if (!more.ok()) return more.status();
      if (!*more) break;
      if (r.type == rt::kRunStart) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        auto rs = RunStartFromJson(*p, r.seq);
        if (!rs.ok()) return rs.status();
        last_rs = *rs;
        C.run_start_seq = r.seq;
        C.last_input_seq = r.seq;
        C.last_vtime = rs->vtime;
        outcome_of.clear();
      } else if (ClassOf(r.type) == RecordClass::kInput) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        auto e = InputFromJson(r.type, *p, r.seq);
        if (!e.ok()) return e.status();
        C.last_input_seq = r.seq;
        C.last_vtime = e->vtime;
        outcome_of.clear();
        if (!e->client_request_id.empty()) {
          // Controls carry their own outcome (args.ignored); other inputs take the
          // model's, from the step record that follows.
          const bool ctl = r.type == rt::kOperatorCommand;
          const bool ign = ctl && e->args.contains("ignored") && e->args["ignored"].is_string();
          C.Remember(e->client_request_id,
                     {r.seq, !ign, ign ? e->args["ignored"].get<std::string>() : "", r.type,
                      e->name, e->request_fingerprint});
          if (!ctl) outcome_of = e->client_request_id;
        }
      } else if (r.type == rt::kStep && r.seq == C.last_input_seq + 1 && !outcome_of.empty()) {
        auto p = Decode(r.payload, r.type, r.seq);
        auto d = C.dedup.find(outcome_of);
        if (p.ok() && p->value("ignored", false) && d != C.dedup.end() &&
            d->second.seq == C.last_input_seq) {
          d->second.accepted = false;
          d->second.reason = p->value("reason", "");
        }
        outcome_of.clear();
      }
    }
  }
  const int64_t last_vtime = C.last_vtime;
  core->now_.store(last_vtime);
  C.vtime_start = last_vtime;

  if (last_rs && last_rs->model_hash != C.model_hash && !options.new_run) {
    return FailedPrecondition(
        "the log in " + config.data_dir + " was recorded with model hash " + last_rs->model_hash +
        " (run " + std::to_string(last_rs->run) + ", seq " + std::to_string(C.run_start_seq) +
        ") but the cell configures " + config.cell.model_path + " with hash " + C.model_hash +
        "; to begin a new run with the configured model start `hrcd --new-run` (or "
        "call run.new / `hrcctl run new` on a daemon running the recorded model)");
  }
  // The run's plugins saw the recorded cell description (hrc.cell/1) and replay serves that
  // record: a resumed run must see the same one (docs/cell.md).
  if (last_rs && !options.new_run) {
    json recorded_config = last_rs->config;
    if (!recorded_config.is_object() && C.run_start_seq > 0) {
      // Resumed from a checkpoint, which keeps the run's hashes but not its config: read
      // the run start itself (one record).
      auto rd = C.store->ReadFrom(C.run_start_seq);
      if (!rd.ok()) return rd.status();
      store::Record r;
      auto more = (*rd)->Next(&r);
      if (!more.ok()) return more.status();
      if (*more && r.type == rt::kRunStart) {
        auto p = Decode(r.payload, r.type, r.seq);
        if (!p.ok()) return p.status();
        recorded_config = p->value("config", json::object());
      }
    }
    const json rc = recorded_config.is_object() ? recorded_config.value("cell", json::object())
                                                : json::object();
    const std::string now_sha = cell::Sha256Hex(config.cell.DescriptionJson());
    if (rc.contains("description_sha256") && rc["description_sha256"].is_string() &&
        rc["description_sha256"].get<std::string>() != now_sha) {
      return FailedPrecondition(
          "the log in " + config.data_dir + " was recorded with a cell description of hash " +
          rc["description_sha256"].get<std::string>() + " (run " + std::to_string(last_rs->run) +
          ", seq " + std::to_string(C.run_start_seq) + ") but " + config.cell.file +
          "'s description: (agents, objects, tasks, robots, scene, cameras) now hashes to " +
          now_sha +
          ": a resumed run must see the cell its run start recorded; restore the files, or "
          "start `hrcd --new-run` to begin a new run with the changed cell");
    }
  }
  if (last_rs) {
    C.run = last_rs->run;
    C.run_model_hash = last_rs->model_hash;
    C.run_vtime = last_rs->vtime;
  }

  // Fold the current run: from the checkpoint when it is in this run (with the snapshot of
  // its seq), else from the newest valid snapshot, else from its start.
  if (last_rs && !options.new_run) {
    uint64_t from = C.run_start_seq;       // the first record folded
    uint64_t read_from = C.run_start_seq;  // the first record read
    auto snap = C.store->LatestSnapshot(SnapshotKey(C.model_hash));
    const bool have_snap = snap.ok() && snap->has_value();
    if (cp && have_snap && (*snap)->seq + 1 == scan_from &&
        cp->value("run_start_seq", uint64_t{0}) == C.run_start_seq) {
      auto s = model::DecodeState(*C.model, (*snap)->bytes);
      if (s.ok()) {
        try {
          C.counters = (*cp).at("counters").get<std::map<std::string, uint64_t>>();
          C.paused = (*cp).at("paused").get<bool>();
          C.world_events = (*cp).at("world_events").get<std::vector<json>>();
          C.requests_by_id = (*cp).at("requests").get<std::map<std::string, json>>();
          C.state = *s;
          from = read_from = scan_from;
          spdlog::info("core: resuming from the checkpoint and snapshot at seq {}", (*snap)->seq);
        } catch (const json::exception& ex) {
          spdlog::warn("core: the checkpoint's run state does not decode ({})", ex.what());
          C.counters.clear();
          C.paused = false;
          C.world_events.clear();
          C.requests_by_id.clear();
        }
      }
    }
    if (read_from == C.run_start_seq && have_snap && (*snap)->seq >= C.run_start_seq) {
      auto s = model::DecodeState(*C.model, (*snap)->bytes);
      if (s.ok()) {
        C.state = *s;
        from = (*snap)->seq + 1;
        spdlog::info("core: resuming from snapshot at seq {}", (*snap)->seq);
      }
    }
    auto rd = C.store->ReadFrom(read_from);
    if (!rd.ok()) return rd.status();
    store::Record r;
    std::optional<uint64_t> unstepped;  // an input whose step record was lost
    StepRecord last_step;
    while (true) {
      auto more = (*rd)->Next(&r);
      if (!more.ok()) return more.status();
      if (!*more) break;
      auto p = Decode(r.payload, r.type, r.seq);
      if (!p.ok()) return p.status();
      if (r.type == rt::kStep) {
        unstepped.reset();
        C.TrackStep(*p);
        continue;
      }
      const bool folds = r.type == rt::kRunStart || ClassOf(r.type) == RecordClass::kInput;
      if (!folds) continue;
      model::Input in;
      if (r.type == rt::kRunStart) {
        in = StartInput(r.seq, last_rs->vtime);
      } else {
        auto e = InputFromJson(r.type, *p, r.seq);
        if (!e.ok()) return e.status();
        in = ToModelInput(*e, r.seq);
        // Counters number a source's inputs within the run: continue after the log's.
        uint64_t& next_counter = C.counters[e->source];
        next_counter = std::max(next_counter, e->counter + 1);
        // The pause flag is the core's, not the model's: rebuilt from the log.
        if (r.type == rt::kOperatorCommand && (e->name == "pause" || e->name == "resume")) {
          C.paused = e->name == "pause";
        }
        C.TrackInput(*e, r.seq);
      }
      if (r.seq >= from) {
        last_step = Fold(*C.model, &C.state, in, &C.scratch);
        unstepped = r.seq;
      }
    }
    if (unstepped) {
      // The crash cut a batch between an input and its step record (a torn
      // tail): nothing of it was released, so write the step now and release
      // its effects below like any other.
      spdlog::warn("core: input {} has no step record (torn tail); writing it", *unstepped);
      C.TrackStep(last_step.body);
      auto first = C.AppendDurable({{rt::kStep, Encode(ToJson(last_step))}});
      if (!first.ok()) return first.status();
    }
  }

  // Plugins (checked above, before the store was opened).
  auto h = host::PluginHost::Create(ho, core.get());
  if (!h.ok()) return h.status().Prefixed("loading plugins");
  C.host = std::move(*h);
  C.worlds = config.cell.world_plugins;
  {
    auto ws = C.host->Worlds();
    for (const auto& w : C.worlds) {
      if (std::find(ws.begin(), ws.end(), w) == ws.end()) {
        return FailedPrecondition(config.cell.file + ": worlds: plugin '" + w +
                                  "' is not a loaded hrc.world/1 plugin (check plugin_dirs)");
      }
    }
  }
  // The cameras exist now (added in create()); no frame is published before Run.
  HRC_RETURN_IF_ERROR(C.StartFrameRecording());

  {
    // No subscriber exists before the server starts (below): the first Publish need not
    // read the log to notify anyone (it read every record from seq 1 — the whole log again).
    std::lock_guard<std::mutex> lock(C.pmu);
    C.published_seq = C.store->last_seq();
  }
  if (!last_rs || options.new_run) {
    std::vector<std::pair<uint16_t, std::string>> recs;
    std::vector<Impl::Effects> effects;
    uint64_t next = C.store->last_seq() + 1;
    HRC_RETURN_IF_ERROR(C.NewRunRecords(&recs, &effects, &next));
    auto first = C.AppendDurable(recs);
    if (!first.ok()) return first.status();
    C.Publish(C.store->last_seq());
    for (auto& e : effects) C.Release(e);
  } else {
    C.Publish(C.store->last_seq());
    // Each world, in the cell's order, gets its own recorded events.
    for (const auto& w : C.worlds) (void)C.host->Resume(w, last_vtime, C.OwnEvents(w));
    // Re-issue what was in flight; the model's deadlines still hold.
    for (const auto& p : C.state.pending) {
      std::string id = model::ToString(p.id);
      auto q = C.requests_by_id.find(id);
      if (q == C.requests_by_id.end()) continue;
      StepRecord s;
      s.input_seq = p.id.seq;
      s.vtime = last_vtime;
      s.body = {{"requests", json::array({q->second})}};
      // The world learns the issue time from the original step record.
      auto rd = C.store->ReadFrom(p.id.seq + 1);
      if (rd.ok()) {
        store::Record r;
        auto more = (*rd)->Next(&r);
        if (more.ok() && *more && r.type == rt::kStep) {
          auto pj = Decode(r.payload, r.type, r.seq);
          if (pj.ok()) s.vtime = pj->value("vtime", last_vtime);
        }
      }
      Impl::Effects e = C.EffectsOf(s);
      e.say.clear();
      spdlog::info("core: re-issuing in-flight request {} {}", id, q->second.value("action", ""));
      C.Release(e);
    }
  }

  if (options.serve) {
    rpc::ServerOptions so2 = config.socket_options;  // every `socket:` limit and timeout
    so2.path = config.socket_path;
    so2.mode = config.socket_mode;
    for (auto u : config.control_uids) so2.allowed_uids.push_back(u);
    auto srv = rpc::Server::Start(so2, core.get());
    if (!srv.ok()) return srv.status().Prefixed("starting the socket server");
    C.server = std::move(*srv);
  }
  spdlog::info("core: run {} open at seq {}, vtime {} ns, model {}", C.run, C.store->last_seq(),
               core->now_.load(), C.model_hash.substr(0, 12));
  return core;
}

}  // namespace hrc::core
