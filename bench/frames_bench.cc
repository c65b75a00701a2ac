// bench/frames_bench.cc — hrc.frames/1 (issue 10, item 2; docs/plugins.md "Frames"): one
// 640x480 RGB-D frame (rgb8 + depth16, 1.5 MB) from a producer plugin to two consumer
// plugins through the plugin host, beside a bare memcpy of the same frame in the same run.
//
// Real plugin instances, loaded by a real PluginHost: the world bench.camera
// (bench/frames/bench_camera.cc) and two instances of bench.consumer
// (bench/frames/bench_consumer.cc). One handoff is what the core thread does per frame:
// host->Advance(world, t) — the world acquires a slot and publishes it (the host hashes the
// pixels) — then host->NotifyFrames() — each consumer's frames_ready takes the frame
// (next), maps it (frame_get) and releases it. Rendering is not measured: the producer
// writes only 8 bytes (its slot's address) into a frame it filled once.
//
// Rows (p50/p99 of per-frame wall time, over a fixed number of frames):
//   handoff           Advance + NotifyFrames: acquire, publish with the XXH3 hash, two
//                     consumers take, map and release;
//   content_hash      FrameContentHash of the same frame alone (part of handoff);
//   memcpy            a bare memcpy of the frame's 1.5 MB, the baseline;
// and the ratio handoff / memcpy, handoff without the hash, and the CPU share at 30 Hz
// (process CPU time over the handoffs per frame x 30 per second: the world's hooks may
// run on a thread of their own). The consumers check that the
// pointer they read IS the producer's buffer; the bench prints it and exits 1 if not.
// Goals (issue 10): no copy, handoff <= 50 us p99, 30 Hz <= 1 % of a core.
//
// Run: build-dir/bench/frames_bench [--frames N] [Google Benchmark flags]   (figures:
// docs/performance.md, "Frames")
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "daemon/host/frames.h"
#include "daemon/host/plugin_host.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace host = hrc::host;

constexpr uint32_t kW = 640, kH = 480;
constexpr size_t kRgb = size_t{kW} * kH * 3, kDepth = size_t{kW} * kH * 2;

double ProcessCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec / 1e3;
}

class Sink final : public host::HostSink {
 public:
  void OnProposal(host::Proposal) override {}
  void OnCompletion(host::Completion c) override {
    std::lock_guard<std::mutex> l(mu_);
    done_.push_back(std::move(c));
    cv_.notify_all();
  }
  void OnHostNotice(host::Notice n) override {
    if (n.kind != host::NoticeKind::kLog) std::fprintf(stderr, "host: %s\n", n.message.c_str());
  }
  host::VTime NowVtime() const override { return now.load(); }
  host::Completion Wait(host::RequestId id) {
    std::unique_lock<std::mutex> l(mu_);
    while (true) {
      for (auto& c : done_) {
        if (c.request == id) return c;
      }
      cv_.wait(l);
    }
  }
  std::atomic<host::VTime> now{0};

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<host::Completion> done_;
};

struct Stats {
  double p50 = 0, p99 = 0, mean = 0;
};
Stats Of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  Stats s;
  s.p50 = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  return s;
}

// Set up once in main: the host and its plugins, and the baseline's frame.
host::PluginHost* g_host = nullptr;
Sink* g_sink = nullptr;
host::VTime g_t = 0;
std::vector<double> g_handoff, g_hash, g_copy;
double g_cpu_us = 0;
std::vector<uint8_t> g_rgb(kRgb), g_rgb2(kRgb);
std::vector<uint16_t> g_depth(kDepth / 2), g_depth2(kDepth / 2);

void Counters(benchmark::State& state, const std::vector<double>& v) {
  Stats s = Of(v);
  state.counters["p50_us"] = s.p50;
  state.counters["p99_us"] = s.p99;
}

// One handoff per iteration, as the core thread does it per frame.
void BM_Handoff(benchmark::State& state) {
  g_handoff.clear();
  g_cpu_us = 0;
  for (auto _ : state) {
    g_t += 33333333;
    g_sink->now = g_t;
    const double c0 = ProcessCpuUs();
    const auto t0 = Clock::now();
    (void)g_host->Advance("bench.camera", g_t);
    g_host->NotifyFrames();
    const auto t1 = Clock::now();
    g_cpu_us += ProcessCpuUs() - c0;
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    g_handoff.push_back(us);
    state.SetIterationTime(us / 1e6);
  }
  Counters(state, g_handoff);
  state.counters["cpu_us"] = g_cpu_us / static_cast<double>(g_handoff.size());
}

void BM_ContentHash(benchmark::State& state) {
  g_hash.clear();
  uint64_t x = 0;
  int i = 0;
  for (auto _ : state) {
    g_rgb[0] = uint8_t(i++);
    const auto a = Clock::now();
    x ^= host::FrameContentHash(g_rgb.data(), kW * 3, g_depth.data(), kW * 2, kW, kH);
    const auto b = Clock::now();
    const double us = std::chrono::duration<double, std::micro>(b - a).count();
    g_hash.push_back(us);
    state.SetIterationTime(us / 1e6);
  }
  benchmark::DoNotOptimize(x);
  Counters(state, g_hash);
}

void BM_Memcpy(benchmark::State& state) {
  g_copy.clear();
  int i = 0;
  for (auto _ : state) {
    g_rgb[0] = uint8_t(i++);
    const auto a = Clock::now();
    std::memcpy(g_rgb2.data(), g_rgb.data(), kRgb);
    std::memcpy(g_depth2.data(), g_depth.data(), kDepth);
    benchmark::ClobberMemory();
    const auto b = Clock::now();
    const double us = std::chrono::duration<double, std::micro>(b - a).count();
    g_copy.push_back(us);
    state.SetIterationTime(us / 1e6);
  }
  Counters(state, g_copy);
}

int g_frames = 3000;

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      g_frames = std::max(100, std::atoi(argv[++i]));
      continue;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());

  Sink sink;
  host::HostOptions o;
  o.plugin_files = {HRC_BENCH_CAMERA, HRC_BENCH_CONSUMER};
  o.plugin_config["bench.camera"] = {{"width", kW}, {"height", kH}};
  o.plugin_config["consumer.a"] = {{"instance_of", "bench.consumer"}, {"subscribe", "bench"}};
  o.plugin_config["consumer.b"] = {{"instance_of", "bench.consumer"}, {"subscribe", "bench"}};
  o.routes = {{"bench.stats.a", "consumer.a"}, {"bench.stats.b", "consumer.b"}};
  auto h = host::PluginHost::Create(o, &sink);
  if (!h.ok()) {
    std::fprintf(stderr, "frames_bench: %s\n", h.status().ToString().c_str());
    return 2;
  }
  host::PluginHost& ph = **h;
  g_host = &ph;
  g_sink = &sink;
  for (size_t i = 0; i < kRgb; ++i) g_rgb[i] = uint8_t(i * 7);
  for (size_t i = 0; i < g_depth.size(); ++i) g_depth[i] = uint16_t(500 + i % 3000);
  // Warm up: the ring's slots touched, the consumers' code paged in.
  for (int i = 0; i < 100; ++i) {
    g_t += 33333333;
    sink.now = g_t;
    (void)ph.Advance("bench.camera", g_t);
    ph.NotifyFrames();
  }
  benchmark::RegisterBenchmark("handoff_through_host", BM_Handoff)
      ->Iterations(g_frames)
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("content_hash", BM_ContentHash)
      ->Iterations(g_frames)
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("memcpy_baseline", BM_Memcpy)
      ->Iterations(g_frames)
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
  benchmark::RunSpecifiedBenchmarks();
  if (g_handoff.empty() || g_hash.empty() || g_copy.empty()) return 0;  // filtered out
  if (ph.frames().Outstanding() != 0) {
    std::printf("FAIL: %zu frames still held after the run\n", ph.frames().Outstanding());
    return 1;
  }

  // What each consumer saw.
  uint64_t seen = 0, same = 0, other = 0;
  uint64_t seq = 1;
  for (const char* a : {"bench.stats.a", "bench.stats.b"}) {
    host::ActionRequest r;
    r.id = {seq++, 0};
    r.action = a;
    if (!ph.Dispatch(r).ok()) return 2;
    host::Completion c = sink.Wait(r.id);
    seen += c.result.value("frames", uint64_t{0});
    same += c.result.value("same_buffer", uint64_t{0});
    other += c.result.value("other_buffer", uint64_t{0});
  }
  const uint64_t published = static_cast<uint64_t>(g_t / 33333333);

  const Stats H = Of(g_handoff), X = Of(g_hash), M = Of(g_copy);
  const double cpu_per_frame = g_cpu_us / static_cast<double>(g_handoff.size());
  const double share = cpu_per_frame * 30.0 / 1e6 * 100.0;
  std::printf(
      "\nframes_bench: %zu frames of %ux%u rgb8+depth16 (%.2f MB), 1 producer plugin -> 2 "
      "consumer plugins through the host\n",
      g_handoff.size(), kW, kH, (kRgb + kDepth) / 1e6);
  std::printf("%-38s %9s %9s %9s\n", "row", "p50_us", "p99_us", "mean_us");
  std::printf("%-38s %9.1f %9.1f %9.1f\n", "handoff (publish+hash, 2 consumers)", H.p50, H.p99,
              H.mean);
  std::printf("%-38s %9.1f %9.1f %9.1f\n", "content_hash (XXH3, same frame)", X.p50, X.p99, X.mean);
  std::printf("%-38s %9.1f %9s %9.1f\n", "handoff - content_hash", H.p50 - X.p50, "-",
              H.mean - X.mean);
  std::printf("%-38s %9.1f %9.1f %9.1f\n", "memcpy of the frame (baseline)", M.p50, M.p99, M.mean);
  std::printf("ratio handoff/memcpy: p50 %.2f, p99 %.2f; (handoff - hash)/memcpy: p50 %.3f\n",
              H.p50 / M.p50, H.p99 / M.p99, (H.p50 - X.p50) / M.p50);
  std::printf(
      "cpu per frame %.1f us (process CPU time over the handoffs: the world runs on its own "
      "thread); at 30 Hz: %.2f %% of a core\n",
      cpu_per_frame, share);
  const bool ok = other == 0 && same == seen && seen == 2 * published;
  std::printf(
      "consumer pointer == producer buffer: %s (%llu of %llu frames over 2 consumers, "
      "%llu another buffer; %llu published)\n",
      ok ? "yes" : "NO", static_cast<unsigned long long>(same),
      static_cast<unsigned long long>(seen), static_cast<unsigned long long>(other),
      static_cast<unsigned long long>(published));
  std::printf("goals: handoff p99 <= 50 us: %s; 30 Hz <= 1 %% of a core: %s\n",
              H.p99 <= 50 ? "met" : "NOT met", share <= 1.0 ? "met" : "NOT met");
  return ok ? 0 : 1;
}
