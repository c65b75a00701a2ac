// bench/replay_bench.cc — `hrcctl replay --verify` speed (issue 4): events per second of
// core::ReplayDir over a 1,000,000-record daemon log written with durability `none`, beside
// the bare fold of the same inputs in the same process (model::StepInPlace on in-memory
// inputs, no records, no JSON, no comparison). The ratio is what the record layer costs.
//
// The log is what hrcd writes for the table cell: seeded sessions of paper 000's assembly
// (bench/table_sessions.h), one run per session (run_start, its start step, then input +
// step record pairs), request ids renumbered to the log's seqs, every step record produced
// by core::Fold exactly as the core loop does. Replay must report no divergence.
//
// Run: build/bench/replay_bench   (HRC_BENCH_DIR=DIR picks the disk; default /tmp)
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <sstream>
#include <string>
#include <vector>

#include "bench/table_sessions.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "daemon/model/model.h"
#include "store/store.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace core = hrc::core;
namespace model = hrc::model;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string ReadFile(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Fixture {
  std::string dir;
  uint64_t records = 0;
  std::vector<std::vector<model::Input>> sessions;  // driver numbering (seq 1 = start)
  std::shared_ptr<const model::Model> model;
  std::string error;
};

// Writes the log once per process.
Fixture& Get() {
  static Fixture f = [] {
    Fixture x;
    const char* src = std::getenv("HRC_SOURCE_DIR");
    const std::string path =
        std::string(src ? src : HRC_SOURCE_DIR_DEFAULT) + "/config/models/table_assembly.yaml";
    const std::string text = ReadFile(path);
    auto lm = model::LoadModelText(text, path);
    if (!lm.ok()) {
      x.error = lm.status().ToString();
      return x;
    }
    x.model = *lm;
    // Records per session: run_start + start step + 2 per further input.
    x.sessions = hrc::bench::MakeTableSessions(*x.model, 7, 500000);
    const char* bd = std::getenv("HRC_BENCH_DIR");
    x.dir = std::string(bd ? bd : "/tmp") + "/hrc-replay-bench-" + std::to_string(::getpid());
    std::filesystem::remove_all(x.dir);
    hrc::store::Options o;
    o.dir = x.dir;
    o.durability = hrc::store::Durability::kNone;
    auto st = hrc::store::Store::Open(o);
    if (!st.ok()) {
      x.error = st.status().ToString();
      return x;
    }
    model::StepResult scratch;
    uint64_t seq = 1;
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
    for (const auto& session : x.sessions) {
      if (x.records >= 1000000) break;
      const uint64_t base = seq;  // driver seq q -> base + 2 (q - 1)
      auto remap = [base](uint64_t q) { return base + 2 * (q - 1); };
      core::RunStart rs;
      rs.run = 1;
      rs.daemon_version = "bench";
      rs.config = nlohmann::json::object();
      rs.model_text = text;
      rs.model_hash = model::SourceHash(*x.model);  // as the core records it
      model::State state = model::InitialState(*x.model);
      for (const auto& d : session) {
        if (x.records >= 1000000) break;
        if (d.kind == model::InputKind::kStart) {
          rs.vtime = d.vtime_ns;
          types.push_back(core::rt::kRunStart);
          payloads.push_back(core::Encode(core::ToJson(rs)));
          core::StepRecord s = core::Fold(*x.model, &state, core::StartInput(seq, rs.vtime),
                                          &scratch);
          types.push_back(core::rt::kStep);
          payloads.push_back(core::Encode(core::ToJson(s)));
        } else {
          core::InputEvent e;
          e.type = core::rt::kActionResult;
          e.vtime = d.vtime_ns;
          e.source = "bench";
          e.request = {remap(d.request_id.seq), d.request_id.index};
          e.outcome = d.outcome == model::Outcome::kOk        ? "ok"
                      : d.outcome == model::Outcome::kTimeout ? "timeout"
                                                              : "failure";
          e.result = d.fields.is_object() ? d.fields : nlohmann::json::object();
          types.push_back(e.type);
          payloads.push_back(core::Encode(core::ToJson(e)));
          core::StepRecord s =
              core::Fold(*x.model, &state, core::ToModelInput(e, seq), &scratch);
          types.push_back(core::rt::kStep);
          payloads.push_back(core::Encode(core::ToJson(s)));
        }
        seq += 2;
        x.records += 2;
        if (payloads.size() >= 512) flush();
      }
    }
    flush();
    if (!(*st)->WaitDurable(seq - 1).ok()) std::abort();
    return x;
  }();
  return f;
}

void BM_ReplayVerify(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.error.empty()) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  // Bare baseline: the same inputs folded by the engine alone, in memory.
  model::StepResult scratch;
  uint64_t bare_inputs = 0;
  auto b0 = Clock::now();
  for (const auto& session : f.sessions) {
    model::State s = model::InitialState(*f.model);
    for (const auto& in : session) {
      model::StepInPlace(*f.model, &s, in, &scratch);
      if (++bare_inputs * 2 >= f.records) break;
    }
    if (bare_inputs * 2 >= f.records) break;
  }
  auto b1 = Clock::now();
  for (auto _ : state) {
    auto t0 = Clock::now();
    auto rep = core::ReplayDir(f.dir, core::ReplayOptions{});
    auto t1 = Clock::now();
    if (!rep.ok()) {
      state.SkipWithError(rep.status().ToString().c_str());
      return;
    }
    if (rep->divergence) {
      state.SkipWithError(("divergence: " + rep->divergence->message).c_str());
      return;
    }
    if (rep->records != f.records) state.SkipWithError("record count mismatch");
    const double rate = static_cast<double>(rep->records) / Seconds(t0, t1);
    // The bare loop folds one input per two records (input + step): compare per record.
    const double bare = 2.0 * static_cast<double>(bare_inputs) / Seconds(b0, b1);
    state.counters["records"] = static_cast<double>(rep->records);
    state.counters["runs"] = static_cast<double>(rep->runs);
    state.counters["ev_per_s"] = rate;
    state.counters["bare_fold_ev_per_s"] = bare;
    state.counters["ratio_to_bare_fold"] = rate / bare;
  }
}
BENCHMARK(BM_ReplayVerify)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(Get().dir);
  return 0;
}
