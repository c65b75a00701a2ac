// tests/frames_record_e2e_test.cc — frame recording end to end (issue 10, item 2, the
// recording half; docs/log-format.md "Frame segments"): a real Core in process with the toy
// camera world (test.camera, tests/frames/camera_world.cc: 640x480 rgb8 + depth16 at 30 Hz
// virtual) and the toy consumer (test.watcher) of tests/frames/, and `record_frames:
// {cameras: [head], every: 2, max_bytes: ...}` in the cell, room for four frames.
//   - DATA_DIR/frames holds camera frames 1, 3, 5, 7 of `head`: each with the pixels the
//     world wrote (its content hash is the pattern's, and the hash is checked on read), the
//     ids the world's ticks name, and the store's own verifier accepts the segments.
//   - Frame 9 would pass the cap: recording stops, said once in the main log (a discard
//     record of kind frames_recording_stopped naming the cap and the last frame kept) and
//     in daemon.status (frames_recording) — never silently.
//   - The consumer still sees every frame it asked for (recording is one more subscriber).
//   - Two runs of one seed give one log, the stop record at the same place.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "daemon/frames/frames_log.h"
#include "daemon/host/frames.h"
#include "store/record.h"
#include "tests/e2e_log.h"
#include "tests/frames/pattern.h"

namespace {
namespace fs = std::filesystem;
namespace core = hrc::core;
using nlohmann::json;

constexpr int64_t kTick = 33333333;  // 30 Hz
constexpr uint32_t kW = 640, kH = 480;
// One 640x480 RGB-D frame record in the frames log: 48 + the 384-byte header + pixels.
constexpr uint64_t kFrameRecord = 48 + 384 + uint64_t{kW} * kH * 5;

// A fresh directory per process and test (a failed test's survives the next SetUp).
fs::path TestDir(const std::string& prefix) {
  const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::path dir = fs::temp_directory_path() / (prefix + "_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

uint64_t PatternHash(uint64_t n) {
  using namespace hrc::test_frames;
  std::vector<uint8_t> rgb(size_t{kW} * kH * 3);
  std::vector<uint16_t> depth(size_t{kW} * kH);
  for (uint32_t y = 0; y < kH; ++y) {
    for (uint32_t x = 0; x < kW; ++x) {
      for (uint32_t c = 0; c < 3; ++c) rgb[(size_t{y} * kW + x) * 3 + c] = PatternRgb(n, x, y, c);
      depth[size_t{y} * kW + x] = PatternDepth(n, x, y);
    }
  }
  return hrc::host::FrameContentHash(rgb.data(), kW * 3, depth.data(), kW * 2, kW, kH);
}

struct RunResult {
  fs::path data;
  std::vector<std::string> transcript;
  std::vector<json> results;  // action_result payloads
  std::vector<json> stops;    // discard records of kind frames_recording_stopped
  std::vector<json> ticks;    // the world's tick args
  std::vector<uint64_t> tick_seqs, stop_seqs;
  json status;  // Core::Status() at the end
  bool finished = false;
};

class FramesRecordE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TestDir("hrc_frames_rec");
    fs::create_directories(dir_ / "plugins");
    for (const auto& [from, name] :
         {std::pair<const char*, const char*>{HRC_TP_CAMERA, "camera.so"},
          {HRC_TP_WATCHER, "watcher.so"}}) {
      fs::copy_file(from, dir_ / "plugins" / name, fs::copy_options::overwrite_existing);
      fs::permissions(dir_ / "plugins" / name, fs::perms(0755));
    }
    std::string model = Slurp(HRC_FRAMES_MODEL);
    const std::string key = "hold_ms: 300";
    if (auto p = model.find(key); p != std::string::npos)
      model.replace(p, key.size(), "hold_ms: 1");
    std::ofstream(dir_ / "model.yaml") << model;
    std::ofstream(dir_ / "cell.yaml")
        << "name: frames\nmodel: model.yaml\nworld: test.camera\nplugins:\n"
        << "  test.camera: {ticks: 30, period_ns: " << kTick << "}\n"
        << "seeds: {world: 7}\n"
        << "record_frames: {cameras: [head], every: 2, max_bytes: " << 4 * kFrameRecord + 1000
        << "}\n";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  RunResult RunOnce(int n) {
    RunResult out;
    out.data = dir_ / ("data" + std::to_string(n));
    const fs::path yaml = dir_ / ("hrcd" + std::to_string(n) + ".yaml");
    std::ofstream(yaml) << "data_dir: " << out.data.string() << "\n"
                        << "plugin_dirs: [" << (dir_ / "plugins").string() << "]\n"
                        << "durability: none\nlog_level: warn\n"
                        << "cell: " << (dir_ / "cell.yaml").string() << "\n";
    core::Overrides o;
    o.config_file = yaml.string();
    auto cfg = core::LoadConfig(o);
    EXPECT_TRUE(cfg.ok()) << cfg.status().ToString();
    if (!cfg.ok()) return out;
    core::CoreOptions co;
    co.serve = false;
    auto c = core::Core::Open(*cfg, co);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    if (!c.ok()) return out;
    std::unique_ptr<core::Core> cr = std::move(*c);
    std::promise<hrc::Status> done;
    auto result = done.get_future();
    std::thread loop([&] { done.set_value(cr->Run()); });
    // The end: the model finished and the world's last tick is folded. A bound, not a
    // timed assertion.
    for (int i = 0; i < 3000 && !out.finished; ++i) {
      auto st = cr->Status();
      if (st.ok() && (*st)["finished"].get<bool>() &&
          (*st)["vtime_ns"].get<int64_t>() >= 30 * kTick) {
        hrc::e2e::ForEachRecord(out.data, [&](const hrc::store::Record& r, const json& p) {
          if (r.type == core::rt::kObservation && p.dump().find("\"n\":30") != std::string::npos) {
            out.finished = true;
          }
        });
        if (out.finished) out.status = *st;
      }
      if (!out.finished) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(out.finished) << "run " << n << " did not reach the world's last tick";
    cr->Stop();
    loop.join();
    EXPECT_TRUE(result.get().ok());
    cr.reset();
    hrc::e2e::ForEachRecord(out.data, [&](const hrc::store::Record& r, const json& p) {
      out.transcript.push_back(hrc::e2e::TranscriptLine(r, p));
      if (r.type == core::rt::kActionResult) out.results.push_back(p);
      if (r.type == core::rt::kDiscard && p.value("kind", "") == "frames_recording_stopped") {
        out.stops.push_back(p);
        out.stop_seqs.push_back(r.seq);
      }
      if (r.type == core::rt::kObservation && p.value("name", "") == "tick") {
        out.ticks.push_back(p["args"]);
        out.tick_seqs.push_back(r.seq);
      }
    });
    return out;
  }

  fs::path dir_;
};

TEST_F(FramesRecordE2e, RecordsEveryOtherFrameUntilTheCapAndSaysSoOnce) {
  RunResult r = RunOnce(0);
  ASSERT_TRUE(r.finished);
  std::string all;
  for (const auto& l : r.transcript) all += l + "\n";

  // The world rendered a frame at every tick (the recorder subscribes to `head`).
  std::vector<uint64_t> rendered;
  for (const json& t : r.ticks) rendered.push_back(t["frame"].get<uint64_t>());
  ASSERT_EQ(rendered.size(), 30u) << all;

  // The frames log: camera frames 1, 3, 5, 7, with the world's pixels and ids.
  auto v = hrc::store::Verify((r.data / "frames").string());
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->ok());
  auto log = hrc::frames::FramesLog::Open((r.data / "frames").string());
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  EXPECT_TRUE(log->damage().empty());
  ASSERT_EQ(log->frames().size(), 4u) << log->SeqRanges();
  for (size_t i = 0; i < 4; ++i) {
    const uint64_t n = 2 * i + 1;
    auto f = log->Read(log->frames()[i].seq);  // framing, chain CRC and content hash checked
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    const hrc::frames::FrameMeta& m = f->view.meta;
    EXPECT_EQ(m.camera_id, "head");
    EXPECT_EQ(m.camera_frame, n);
    EXPECT_EQ(m.frame_id, rendered[n - 1]);
    EXPECT_EQ(m.vtime, static_cast<int64_t>(n) * kTick);
    EXPECT_EQ(m.content_hash, PatternHash(n)) << "frame " << n;
    EXPECT_EQ(m.width, kW);
    EXPECT_EQ(m.fx, 525.0);
    EXPECT_DOUBLE_EQ(m.pose[3], hrc::test_frames::PatternPoseX(n));
    EXPECT_EQ(m.run, 1u);
  }

  // Frame 9 would pass the cap: one notice in the main log, naming the cap and the last frame.
  ASSERT_EQ(r.stops.size(), 1u) << all;
  const json& d = r.stops[0]["detail"];
  EXPECT_EQ(r.stops[0]["plugin"], "host.record");
  EXPECT_EQ(d["reason"], "max_bytes");
  EXPECT_EQ(d["max_bytes"], 4 * kFrameRecord + 1000);
  EXPECT_EQ(d["bytes"], 4 * kFrameRecord);
  EXPECT_EQ(d["last_frame_id"], rendered[6]);
  EXPECT_EQ(d["refused_frame_id"], rendered[8]);
  EXPECT_NE(r.stops[0]["message"].get<std::string>().find("record_frames.max_bytes"),
            std::string::npos);
  // Logged where the core is about to advance past frame 9's tick: after tick 9, before 10.
  ASSERT_EQ(r.tick_seqs.size(), 30u);
  EXPECT_GT(r.stop_seqs[0], r.tick_seqs[8]) << all;
  EXPECT_LT(r.stop_seqs[0], r.tick_seqs[9]) << all;
  // And in daemon.status.
  const json& fr = r.status["frames_recording"];
  EXPECT_EQ(fr["recording"], false) << r.status.dump();
  EXPECT_EQ(fr["stop_reason"], "max_bytes");
  EXPECT_EQ(fr["frames"], 4);
  EXPECT_EQ(fr["cameras"], json::array({"head"}));

  // The consumer saw its frames whatever the recorder did.
  ASSERT_GE(r.results.size(), 1u) << all;
  EXPECT_EQ(r.results[0]["outcome"], "ok") << all;
  EXPECT_EQ(r.results[0]["result"]["frames"].size(), 10u);
}

TEST_F(FramesRecordE2e, TwoRunsOfOneSeedGiveOneLog) {
  RunResult a = RunOnce(1);
  RunResult b = RunOnce(2);
  ASSERT_TRUE(a.finished && b.finished);
  ASSERT_EQ(a.stops.size(), 1u);
  EXPECT_EQ(a.transcript, b.transcript);
}

}  // namespace
