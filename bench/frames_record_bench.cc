// bench/frames_record_bench.cc — issue 10, item 2 (recording half): the cost of recording one
// 640x480 RGB-D frame (daemon/frames/recorder.h: pack it into a `frame` record and append it
// to the frames log, durability none) beside a bare memcpy of the same frame's bytes, in the
// same process. Prints per-frame p50/p99 of each, their ratio, and what 30 Hz costs of a core.
// Run: build/bench/frames_record_bench [--frames N]   (figures: docs/performance.md)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "daemon/frames/recorder.h"

namespace {
using Clock = std::chrono::steady_clock;

double Pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 300;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--frames") frames = std::max(10, std::atoi(argv[i + 1]));
  }
  constexpr uint32_t kW = 640, kH = 480;
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("hrc_frames_record_bench_" + std::to_string(getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<uint8_t> rgb(size_t{kW} * kH * 3);
  std::vector<uint16_t> depth(size_t{kW} * kH);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>(i * 7);
  for (size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<uint16_t>(400 + i % 4000);
  hrc::frames::RecorderOptions o;
  o.dir = dir + "/frames";
  o.max_bytes = uint64_t{1} << 40;
  auto rec = hrc::frames::FrameRecorder::Open(o);
  if (!rec.ok()) {
    std::fprintf(stderr, "%s\n", rec.status().ToString().c_str());
    return 2;
  }
  hrc::frames::FramePixels px{rgb.data(), kW * 3, depth.data(), kW * 2};
  std::vector<uint8_t> copy(rgb.size() + depth.size() * 2);
  std::vector<double> rec_us, copy_us;
  for (int n = 1; n <= frames; ++n) {
    hrc::frames::FrameMeta m;
    m.camera_id = "head";
    m.frame_id = (uint64_t{1} << 48) | static_cast<uint64_t>(n);
    m.camera_frame = static_cast<uint64_t>(n);
    m.vtime = int64_t{n} * 33'333'333;
    m.width = kW;
    m.height = kH;
    m.has_rgb = m.has_depth = true;
    m.fx = m.fy = 525;
    m.pose[0] = m.pose[5] = m.pose[10] = m.pose[15] = 1;
    m.content_hash = static_cast<uint64_t>(n);  // the host's; not recomputed when recording
    auto t0 = Clock::now();
    std::memcpy(copy.data(), rgb.data(), rgb.size());
    std::memcpy(copy.data() + rgb.size(), depth.data(), depth.size() * 2);
    auto t1 = Clock::now();
    auto out = (*rec)->Record(m, px);
    auto t2 = Clock::now();
    if (!out.ok() || out->kind != hrc::frames::RecordOutcome::kRecorded) {
      std::fprintf(stderr, "frame %d not recorded\n", n);
      return 1;
    }
    copy_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    rec_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
  }
  rec->reset();  // waits for the writer: the frames are on their way to the disk
  std::filesystem::remove_all(dir);
  const double r50 = Pct(rec_us, 0.5), r99 = Pct(rec_us, 0.99);
  const double c50 = Pct(copy_us, 0.5), c99 = Pct(copy_us, 0.99);
  std::printf("frames_record_bench: %d frames of %ux%u rgb8+depth16 (%zu bytes)\n", frames, kW, kH,
              copy.size());
  std::printf("  Record (pack + append, durability none): p50 %.1f us  p99 %.1f us\n", r50, r99);
  std::printf("  bare memcpy of the same bytes:           p50 %.1f us  p99 %.1f us\n", c50, c99);
  std::printf("  ratio Record/memcpy: p50 %.2fx  p99 %.2fx\n", r50 / c50, r99 / c99);
  std::printf("  at 30 Hz the recorder thread spends %.2f %% of a core in Record (p50)\n",
              r50 * 30 / 1e6 * 100);
  return 0;
}
