// bench/model_bench.cc — inputs per second of the task-model engine on the table model
// (config/models/table_assembly.yaml), replaying 100,000 recorded inputs of seeded
// sessions back to back, against the hand-written switch of bench/table_switch.h over the
// same inputs in the same process. Goal (issue 3): >= 1,000,000 inputs/s. Prints both
// rates and the ratio; also the cost of the per-step state hash the core adds.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench/table_sessions.h"
#include "bench/table_switch.h"

namespace {

using hrc::model::Input;

struct Fixture {
  std::shared_ptr<const hrc::model::Model> model;
  std::vector<std::vector<Input>> sessions;
  size_t inputs = 0;
};

const Fixture& Get() {
  static Fixture f = [] {
    Fixture x;
    const char* src = std::getenv("HRC_SOURCE_DIR");
    std::string dir = src ? src : HRC_SOURCE_DIR_DEFAULT;
    auto lm = hrc::model::LoadModelFile(dir + "/config/models/table_assembly.yaml");
    if (!lm.ok()) {
      std::fprintf(stderr, "%s\n", lm.status().ToString().c_str());
      std::exit(2);
    }
    x.model = *lm;
    x.sessions = hrc::bench::MakeTableSessions(*x.model, 7, 100000);
    for (const auto& s : x.sessions) x.inputs += s.size();
    return x;
  }();
  return f;
}

void BM_Engine(benchmark::State& st) {
  const Fixture& f = Get();
  hrc::model::StepResult r;
  hrc::model::State s;
  for (auto _ : st) {
    for (const auto& sess : f.sessions) {
      s = hrc::model::InitialState(*f.model);
      for (const Input& in : sess) hrc::model::StepInPlace(*f.model, &s, in, &r);
    }
    benchmark::DoNotOptimize(s.values.data());
  }
  st.SetItemsProcessed(static_cast<int64_t>(st.iterations() * f.inputs));
}

void BM_Switch(benchmark::State& st) {
  const Fixture& f = Get();
  hrc::model::StepResult r;
  hrc::bench::TableSwitch sw;
  for (auto _ : st) {
    for (const auto& sess : f.sessions) {
      sw = hrc::bench::TableSwitch();
      for (const Input& in : sess) sw.Step(in, &r);
    }
    benchmark::DoNotOptimize(sw.attached);
  }
  st.SetItemsProcessed(static_cast<int64_t>(st.iterations() * f.inputs));
}

void BM_EngineWithHash(benchmark::State& st) {
  const Fixture& f = Get();
  hrc::model::StepResult r;
  hrc::model::State s;
  std::string h;
  for (auto _ : st) {
    for (const auto& sess : f.sessions) {
      s = hrc::model::InitialState(*f.model);
      for (const Input& in : sess) {
        hrc::model::StepInPlace(*f.model, &s, in, &r);
        h = hrc::model::StateHash(*f.model, s);
      }
    }
    benchmark::DoNotOptimize(h.data());
  }
  st.SetItemsProcessed(static_cast<int64_t>(st.iterations() * f.inputs));
}

BENCHMARK(BM_Engine)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_Switch)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_EngineWithHash)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Collects the rates to print the ratio after the run.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      auto it = r.counters.find("items_per_second");
      if (it != r.counters.end()) rates_[r.benchmark_name()] = it->second;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    double e = rates_["BM_Engine/min_time:1.000"], w = rates_["BM_Switch/min_time:1.000"];
    double h = rates_["BM_EngineWithHash/min_time:1.000"];
    std::printf("\ninputs per replay: %zu (%zu sessions)\n", Get().inputs, Get().sessions.size());
    std::printf("engine:        %.0f inputs/s (goal >= 1,000,000: %s)\n", e,
                e >= 1e6 ? "met" : "NOT met");
    std::printf("switch:        %.0f inputs/s\n", w);
    std::printf("engine/switch: %.3f\n", w > 0 ? e / w : 0.0);
    std::printf("engine + SHA-256 state hash per input: %.0f inputs/s\n", h);
  }

 private:
  std::map<std::string, double> rates_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();
  return 0;
}
