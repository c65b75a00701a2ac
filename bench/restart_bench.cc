// bench/restart_bench.cc — restart time of the core (issue 9, defect 2): Core::Open on a
// daemon log of 10k, 100k and 1M records, beside what `hrcctl log verify` does on the same
// log in the same process (store::Verify: every segment read, every record framed and
// CRC-checked). Open is what stands between hrcd's start and READY=1.
//
// The log is the table cell's (config/models/table_assembly.yaml): seeded sessions of paper
// 000's assembly (bench/table_sessions.h), one run per session, every step record produced by
// core::Fold as the core loop does; one input in ten is a socket human_signal carrying a
// client request_id and its request_fingerprint — the model declares no such signal, so its
// step record is "ignored", which is what made the old Open quadratic (docs/performance.md,
// "Restart").
//
// Rows, per size:
//   open_whole_log_s   Open of a log without snapshots (a log written by an older daemon, or
//                      one whose snapshots were removed): the whole log is read once;
//   open_checkpoint_s  Open after a clean stop of the core on that log (Run writes the
//                      shutdown record, the snapshot and the checkpoint): a restart;
//   store_open_s       store::Store::Open alone on that log (part of open_checkpoint_s);
//   verify_s           store::Verify of the same log, the baseline;
//   ratio_*            open / verify.
// Goal (issue 9): open_checkpoint_s at 1M records <= 5 s and ratio_checkpoint <= 2.
//
// Run: build-dir/bench/restart_bench   (HRC_BENCH_DIR=DIR picks the disk; default /tmp)
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/table_sessions.h"
#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "daemon/model/model.h"
#include "store/store.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace core = hrc::core;
namespace model = hrc::model;
namespace fs = std::filesystem;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string ReadFile(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ModelPath() {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  return std::string(src ? src : HRC_SOURCE_DIR_DEFAULT) + "/config/models/table_assembly.yaml";
}

// Writes a log of about `records` records to `dir` (durability none); "" or an error.
std::string WriteLog(const std::string& dir, uint64_t records, uint64_t* written,
                     uint64_t* request_ids) {
  const std::string path = ModelPath();
  const std::string text = ReadFile(path);
  auto lm = model::LoadModelText(text, path);
  if (!lm.ok()) return lm.status().ToString();
  std::shared_ptr<const model::Model> m = *lm;
  auto sessions = hrc::bench::MakeTableSessions(*m, 7, records / 2 + 64);
  fs::remove_all(dir);
  hrc::store::Options o;
  o.dir = dir;
  o.durability = hrc::store::Durability::kNone;
  auto st = hrc::store::Store::Open(o);
  if (!st.ok()) return st.status().ToString();
  model::StepResult scratch;
  uint64_t seq = 1, n = 0, ids = 0, run = 0, label = 0;
  std::vector<std::string> payloads;
  std::vector<uint16_t> types;
  auto flush = [&] {
    std::vector<hrc::store::Event> batch;
    for (size_t i = 0; i < payloads.size(); ++i) {
      batch.push_back({types[i], core::kEventSchema, 0, payloads[i]});
    }
    if (!batch.empty() && !(*st)->Append(batch).ok()) std::abort();
    payloads.clear();
    types.clear();
  };
  // One session's records, appended only when the whole session fits: the log ends with a
  // finished run, so the core has nothing in flight to re-issue (no plugins are loaded).
  std::vector<std::pair<uint16_t, std::string>> pending;
  auto add = [&](uint16_t type, std::string payload) {
    pending.emplace_back(type, std::move(payload));
    ++seq;
  };
  for (const auto& session : sessions) {
    for (auto& [t, p] : pending) {
      types.push_back(t);
      payloads.push_back(std::move(p));
      ids += t == core::rt::kHumanSignal;
      ++n;
      if (payloads.size() >= 512) flush();
    }
    pending.clear();
    const uint64_t base = seq;
    std::map<uint64_t, uint64_t> seq_of;  // driver seq -> log seq
    core::RunStart rs;
    rs.run = ++run;
    rs.daemon_version = "bench";
    rs.config = nlohmann::json::object();
    rs.model_text = text;
    rs.model_hash = model::SourceHash(*m);  // as the core records it
    model::State state = model::InitialState(*m);
    uint64_t counter = 0, input_no = 0;
    for (const auto& d : session) {
      if (d.kind == model::InputKind::kStart) {
        rs.vtime = d.vtime_ns;
        seq_of[d.seq] = seq;
        const uint64_t at = seq;
        add(core::rt::kRunStart, core::Encode(core::ToJson(rs)));
        core::StepRecord s = core::Fold(*m, &state, core::StartInput(at, rs.vtime), &scratch);
        add(core::rt::kStep, core::Encode(core::ToJson(s)));
        continue;
      }
      if (++input_no % 9 == 0) {
        // A client's signal with a request_id (one input in ten).
        core::InputEvent e;
        e.type = core::rt::kHumanSignal;
        e.vtime = d.vtime_ns;
        e.source = "socket";
        e.counter = counter++;
        e.name = "bench_button";
        e.client_request_id = "bench-" + std::to_string(++label);
        e.request_fingerprint = std::string(64, 'f');
        const uint64_t at = seq;
        add(e.type, core::Encode(core::ToJson(e)));
        core::StepRecord s = core::Fold(*m, &state, core::ToModelInput(e, at), &scratch);
        add(core::rt::kStep, core::Encode(core::ToJson(s)));
      }
      core::InputEvent e;
      e.type = core::rt::kActionResult;
      e.vtime = d.vtime_ns;
      e.source = "bench";
      e.counter = counter++;
      auto q = seq_of.find(d.request_id.seq);
      e.request = {q == seq_of.end() ? base : q->second, d.request_id.index};
      e.outcome = d.outcome == model::Outcome::kOk        ? "ok"
                  : d.outcome == model::Outcome::kTimeout ? "timeout"
                                                          : "failure";
      e.result = d.fields.is_object() ? d.fields : nlohmann::json::object();
      seq_of[d.seq] = seq;
      const uint64_t at = seq;
      add(e.type, core::Encode(core::ToJson(e)));
      core::StepRecord s = core::Fold(*m, &state, core::ToModelInput(e, at), &scratch);
      add(core::rt::kStep, core::Encode(core::ToJson(s)));
    }
    if (n + pending.size() > records) break;
  }
  if (n + pending.size() <= records) {
    for (auto& [t, p] : pending) {
      types.push_back(t);
      payloads.push_back(std::move(p));
      ids += t == core::rt::kHumanSignal;
      ++n;
    }
  }
  flush();
  if (!(*st)->WaitDurable((*st)->last_seq()).ok()) std::abort();
  *written = n;
  *request_ids = ids;
  return "";
}

// The table cell with no plugins, on `data`.
hrc::Result<core::DaemonConfig> Config(const std::string& dir, const std::string& data) {
  fs::create_directories(dir + "/plugins");
  std::ofstream(dir + "/cell.yaml") << "name: table\nmodel: " << ModelPath() << "\n";
  std::ofstream(dir + "/hrcd.yaml") << "data_dir: " << data << "\n"
                                    << "plugin_dirs: [" << dir << "/plugins]\n"
                                    << "durability: none\n"
                                    << "log_level: warn\n"
                                    << "cell: " << dir << "/cell.yaml\n";
  core::Overrides o;
  o.config_file = dir + "/hrcd.yaml";
  return core::LoadConfig(o);
}

void BM_Restart(benchmark::State& state) {
  spdlog::set_level(spdlog::level::warn);
  const uint64_t want = static_cast<uint64_t>(state.range(0));
  const char* bd = std::getenv("HRC_BENCH_DIR");
  const std::string dir = std::string(bd ? bd : "/tmp") + "/hrc-restart-bench-" +
                          std::to_string(::getpid()) + "-" + std::to_string(want);
  const std::string data = dir + "/data";
  fs::remove_all(dir);
  fs::create_directories(dir);
  uint64_t records = 0, ids = 0;
  if (std::string e = WriteLog(data, want, &records, &ids); !e.empty()) {
    state.SkipWithError(e.c_str());
    return;
  }
  auto cfg = Config(dir, data);
  if (!cfg.ok()) {
    state.SkipWithError(cfg.status().ToString().c_str());
    return;
  }
  core::CoreOptions co;
  co.serve = false;
  for (auto _ : state) {
    // Baseline: hrcctl log verify's work.
    auto v0 = Clock::now();
    auto vr = hrc::store::Verify(data);
    auto v1 = Clock::now();
    if (!vr.ok() || !vr->ok() || vr->records != records) {
      state.SkipWithError("verify failed or counted another number of records");
      return;
    }
    // A log without snapshots: the whole log is read.
    auto w0 = Clock::now();
    auto c1 = core::Core::Open(*cfg, co);
    auto w1 = Clock::now();
    if (!c1.ok()) {
      state.SkipWithError(c1.status().ToString().c_str());
      return;
    }
    // A clean stop: shutdown record, snapshot, checkpoint.
    (*c1)->Stop();
    if (!(*c1)->Run().ok()) {
      state.SkipWithError("Run failed");
      return;
    }
    c1->reset();
    // What the store's own open (lock, recovery of the last segment) costs of a restart.
    auto s0 = Clock::now();
    {
      hrc::store::Options so;
      so.dir = data;
      so.durability = hrc::store::Durability::kNone;
      auto st = hrc::store::Store::Open(so);
      if (!st.ok()) {
        state.SkipWithError(st.status().ToString().c_str());
        return;
      }
    }
    auto s1 = Clock::now();
    // The restart.
    auto r0 = Clock::now();
    auto c2 = core::Core::Open(*cfg, co);
    auto r1 = Clock::now();
    if (!c2.ok()) {
      state.SkipWithError(c2.status().ToString().c_str());
      return;
    }
    c2->reset();
    const double verify = Seconds(v0, v1);
    state.counters["records"] = static_cast<double>(records);
    state.counters["request_ids"] = static_cast<double>(ids);
    state.counters["verify_s"] = verify;
    state.counters["open_whole_log_s"] = Seconds(w0, w1);
    state.counters["open_checkpoint_s"] = Seconds(r0, r1);
    state.counters["store_open_s"] = Seconds(s0, s1);
    state.counters["ratio_whole_log"] = Seconds(w0, w1) / verify;
    state.counters["ratio_checkpoint"] = Seconds(r0, r1) / verify;
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_Restart)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
