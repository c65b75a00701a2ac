// bench/store_bench.cc — the store against bare system calls on the same disk
// (issue 2, "Benchmarks"). Each benchmark runs its baseline in the same process
// and reports the ratio as a counter:
//   BM_AppendAlways/P  P producers (1, 8, 64), 256-byte events, policy always,
//                      vs a bare pwrite+fdatasync loop doing the same number of
//                      syncs with the batch size the store achieved; batch vs ideal (P).
//                      Five alternating store/bare rounds; the median round's figures.
//   BM_AppendNone      policy none, one producer, one event per Append; goal >= 1e6/s.
//   BM_Replay          read 1,000,000 events (written with policy none) from the
//                      page cache vs a bare sequential read computing the same CRCs.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "store/crc32c.h"
#include "store/record.h"
#include "store/segment.h"
#include "store/store.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace hs = hrc::store;

constexpr size_t kPayload = 256;

std::string BenchDir(const std::string& name) {
  const char* base = std::getenv("HRC_BENCH_DIR");
  std::string d = std::string(base ? base : "/tmp") + "/hrc_store_bench_" + name + "_" +
                  std::to_string(::getpid());
  std::filesystem::remove_all(d);
  return d;
}

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Bare baseline: `syncs` rounds of one pwrite of `batch` records' bytes + fdatasync,
// into a preallocated file on the same disk. Returns events/s.
double BareWriteSync(const std::string& dir, uint64_t syncs, double batch) {
  std::filesystem::create_directories(dir);
  std::string path = dir + "/bare";
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
  size_t bytes = static_cast<size_t>(batch * hs::RecordSize(kPayload) + 0.5);
  if (bytes == 0) bytes = hs::RecordSize(kPayload);
  if (::fallocate(fd, 0, 0, static_cast<off_t>(bytes * (syncs + 1))) != 0) std::abort();
  ::fdatasync(fd);
  std::string buf(bytes, 'b');
  auto t0 = Clock::now();
  for (uint64_t i = 0; i < syncs; ++i) {
    if (::pwrite(fd, buf.data(), bytes, static_cast<off_t>(i * bytes)) !=
        static_cast<ssize_t>(bytes)) {
      std::abort();
    }
    ::fdatasync(fd);
  }
  auto t1 = Clock::now();
  ::close(fd);
  std::filesystem::remove(path);
  return static_cast<double>(syncs) * batch / Seconds(t0, t1);
}

struct AlwaysRound {
  double rate = 0, bare = 0, batch = 0, syncs = 0;
  bool failed = false;
};

// One round: `producers` threads each append `each` events and wait for each to be
// durable; then the bare loop with the same number of syncs and the same batch size.
AlwaysRound RunAlwaysRound(int producers, int each, std::string* error) {
  AlwaysRound r;
  std::string dir = BenchDir("always");
  hs::Options o;
  o.dir = dir;
  auto s = hs::Store::Open(o);
  if (!s.ok()) {
    *error = s.status().ToString();
    r.failed = true;
    return r;
  }
  std::string payload(kPayload, 'p');
  hs::Stats before = (*s)->stats();
  auto t0 = Clock::now();
  std::vector<std::thread> ts;
  std::atomic<int> errors{0};
  for (int p = 0; p < producers; ++p) {
    ts.emplace_back([&] {
      for (int i = 0; i < each; ++i) {
        hs::Event e{1, 1, 0, payload};
        auto t = (*s)->Append({&e, 1});
        if (!t.ok() || !(*s)->WaitDurable(*t).ok()) ++errors;
      }
    });
  }
  for (auto& t : ts) t.join();
  auto t1 = Clock::now();
  hs::Stats after = (*s)->stats();
  double events = static_cast<double>(producers) * each;
  r.rate = events / Seconds(t0, t1);
  uint64_t syncs = after.syncs - before.syncs;
  r.syncs = static_cast<double>(syncs);
  r.batch = static_cast<double>(after.synced_events - before.synced_events) /
            static_cast<double>(syncs ? syncs : 1);
  s->reset();
  r.bare = BareWriteSync(dir, syncs, r.batch);
  std::filesystem::remove_all(dir);
  if (errors) {
    *error = "append or wait failed";
    r.failed = true;
  }
  return r;
}

// fdatasync latency on these shared disks swings several-fold within seconds, so one
// store run against one later bare run says little: kAlwaysRounds alternating pairs, and
// the counters are those of the round with the median ratio (min and max beside it).
constexpr int kAlwaysRounds = 5;

void BM_AppendAlways(benchmark::State& state) {
  const int producers = static_cast<int>(state.range(0));
  const int each = producers == 1 ? 300 : producers == 8 ? 150 : 40;
  for (auto _ : state) {
    std::vector<AlwaysRound> rounds;
    for (int i = 0; i < kAlwaysRounds; ++i) {
      std::string error;
      rounds.push_back(RunAlwaysRound(producers, each, &error));
      if (rounds.back().failed) {
        state.SkipWithError(error.c_str());
        return;
      }
    }
    std::sort(rounds.begin(), rounds.end(), [](const AlwaysRound& a, const AlwaysRound& b) {
      return a.rate / a.bare < b.rate / b.bare;
    });
    const AlwaysRound& m = rounds[rounds.size() / 2];
    state.counters["ev_per_s"] = m.rate;
    state.counters["bare_ev_per_s"] = m.bare;
    state.counters["ratio"] = m.rate / m.bare;
    state.counters["ratio_min"] = rounds.front().rate / rounds.front().bare;
    state.counters["ratio_max"] = rounds.back().rate / rounds.back().bare;
    state.counters["batch"] = m.batch;
    state.counters["ideal_batch"] = producers;
    state.counters["syncs"] = m.syncs;
  }
}
BENCHMARK(BM_AppendAlways)->Arg(1)->Arg(8)->Arg(64)->Iterations(1)->UseRealTime()->Unit(
    benchmark::kMillisecond);

void BM_AppendNone(benchmark::State& state) {
  const uint64_t n = 1000000;
  for (auto _ : state) {
    std::string dir = BenchDir("none");
    hs::Options o;
    o.dir = dir;
    o.durability = hs::Durability::kNone;
    auto s = hs::Store::Open(o);
    if (!s.ok()) {
      state.SkipWithError(s.status().ToString().c_str());
      return;
    }
    std::string payload(kPayload, 'p');
    auto t0 = Clock::now();
    uint64_t last = 0;
    for (uint64_t i = 0; i < n; ++i) {
      hs::Event e{1, 1, static_cast<int64_t>(i), payload};
      auto t = (*s)->Append({&e, 1});
      if (!t.ok()) {
        state.SkipWithError(t.status().ToString().c_str());
        return;
      }
      last = *t;
    }
    auto t_appended = Clock::now();
    if (!(*s)->WaitDurable(last).ok()) state.SkipWithError("wait failed");
    auto t1 = Clock::now();
    s->reset();
    // Bare baseline: the same bytes pwritten in 256 KiB chunks, no sync.
    double bare = 0;
    {
      std::string path = dir + "/bare";
      int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
      std::string chunk(256 * 1024, 'b');
      uint64_t total = n * hs::RecordSize(kPayload);
      auto b0 = Clock::now();
      for (uint64_t off = 0; off < total; off += chunk.size()) {
        if (::pwrite(fd, chunk.data(), chunk.size(), static_cast<off_t>(off)) < 0) std::abort();
      }
      auto b1 = Clock::now();
      ::close(fd);
      bare = static_cast<double>(n) / Seconds(b0, b1);
    }
    state.counters["bare_pwrite_ev_per_s"] = bare;
    state.counters["ratio_to_bare"] = static_cast<double>(n) / Seconds(t0, t1) / bare;
    state.counters["ev_per_s"] = static_cast<double>(n) / Seconds(t0, t1);
    state.counters["append_call_ev_per_s"] = static_cast<double>(n) / Seconds(t0, t_appended);
    state.counters["goal_ev_per_s"] = 1e6;
    state.counters["ratio_to_goal"] = static_cast<double>(n) / Seconds(t0, t1) / 1e6;
    std::filesystem::remove_all(dir);
  }
}
BENCHMARK(BM_AppendNone)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);

// Bare baseline of replay: read each segment sequentially in 1 MiB chunks and
// compute the same two CRCs per record (header; chain over fields + payload).
uint64_t BareReadWithCrc(const std::string& wal, uint32_t* sink) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(wal)) {
    names.push_back(e.path().string());
  }
  std::sort(names.begin(), names.end());
  uint64_t records = 0;
  static std::string file;  // reused: no page faults for fresh memory after the first run
  for (const auto& n : names) {
    int fd = ::open(n.c_str(), O_RDONLY);
    off_t size = ::lseek(fd, 0, SEEK_END);
    file.resize(static_cast<size_t>(size));
    size_t got = 0;
    ssize_t r;
    while (got < file.size() &&
           (r = ::pread(fd, file.data() + got, std::min<size_t>(1 << 20, file.size() - got),
                        static_cast<off_t>(got))) > 0) {
      got += static_cast<size_t>(r);
    }
    ::close(fd);
    const auto* p = reinterpret_cast<const uint8_t*>(file.data());
    size_t off = hs::kSegmentHeaderSize;
    uint32_t chain = 0;
    while (off + hs::kRecordHeaderSize <= file.size()) {
      uint32_t len = hs::Get32(p + off);
      if (len == 0 && hs::Get32(p + off + 4) == 0) break;
      *sink ^= hrc::store::crc32c::Extend(hrc::store::crc32c::Value(p + off + 8, 40), p + off, 4);
      chain = hrc::store::crc32c::Extend(hrc::store::crc32c::Extend(chain, p + off + 8, 32),
                                         p + off + 48, len);
      off += hs::RecordSize(len);
      ++records;
    }
    *sink ^= chain;
  }
  return records;
}

void BM_Replay(benchmark::State& state) {
  const uint64_t n = 1000000;
  std::string dir = BenchDir("replay");
  {
    hs::Options o;
    o.dir = dir;
    o.durability = hs::Durability::kNone;
    auto s = hs::Store::Open(o);
    if (!s.ok()) {
      state.SkipWithError(s.status().ToString().c_str());
      return;
    }
    std::string payload(kPayload, 'r');
    std::vector<hs::Event> batch(100, hs::Event{1, 1, 0, payload});
    for (uint64_t i = 0; i < n / 100; ++i) {
      if (!(*s)->Append(batch).ok()) std::abort();
    }
    if (!(*s)->WaitDurable(n).ok()) std::abort();
  }
  uint32_t sink = 0;
  BareReadWithCrc(dir + "/wal", &sink);  // warm the page cache
  for (auto _ : state) {
    hs::Options o;
    o.dir = dir;
    o.read_only = true;
    auto t0 = Clock::now();
    auto s = hs::Store::Open(o);  // includes the open-time verification scan
    auto t_open = Clock::now();
    if (!s.ok()) {
      state.SkipWithError(s.status().ToString().c_str());
      return;
    }
    auto r = (*s)->ReadFrom(1);
    hs::Record rec;
    uint64_t got = 0;
    while (true) {
      auto more = (*r)->Next(&rec);
      if (!more.ok() || !*more) break;
      ++got;
    }
    auto t1 = Clock::now();
    auto b0 = Clock::now();
    uint64_t bare_n = BareReadWithCrc(dir + "/wal", &sink);
    auto b1 = Clock::now();
    if (got != n || bare_n != n) state.SkipWithError("record count mismatch");
    double rate = static_cast<double>(n) / Seconds(t_open, t1);
    double bare = static_cast<double>(n) / Seconds(b0, b1);
    state.counters["ev_per_s"] = rate;
    state.counters["bare_ev_per_s"] = bare;
    state.counters["ratio"] = rate / bare;
    state.counters["open_scan_s"] = Seconds(t0, t_open);
  }
  benchmark::DoNotOptimize(sink);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Replay)->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
