// tests/frames_e2e_test.cc — hrc.frames/1 end to end (issue 10, item 2; docs/plugins.md
// "Frames"): a real Core in process with the toy camera world (test.camera,
// tests/frames/camera_world.cc: 640x480 rgb8 + depth16 at 30 Hz virtual) and the toy
// consumer (test.watcher, tests/frames/watcher_plugin.cc).
//   - Lockstep: perception.watch_frames checks every pixel of 10 frames against the pattern
//     the world wrote for each frame number and names {camera, id, hash} of each in its
//     result; the ids are the ones the world's ticks report and each hash is the XXH3 of
//     the pattern. perception.hold_frame then keeps one frame for 300 ms of wall clock
//     while it waits on the world: virtual time does not pass the frame until it is
//     released (released_at == taken_at).
//   - Two runs of one seed give one log.
//   - A consumer that keeps a frame past watchdog.hang_ms: the watchdog takes it back
//     (recorded as a hang), and the clock moves on (the holder's deadline fires).
//   - --realtime: a consumer that takes no frame loses its oldest ones; the drops are in
//     daemon.status and in frames_dropped records, the same count in both.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/core/config.h"
#include "daemon/core/core.h"
#include "daemon/core/events.h"
#include "daemon/host/frames.h"
#include "tests/e2e_log.h"
#include "tests/e2e_util.h"
#include "tests/frames/pattern.h"

namespace {
namespace fs = std::filesystem;
namespace core = hrc::core;
using nlohmann::json;

constexpr int64_t kTick = 33333333;  // 30 Hz
constexpr uint32_t kW = 640, kH = 480;

std::string Hex(uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

// The content hash of the world's frame number n (tests/frames/pattern.h).
std::string PatternHash(uint64_t n) {
  using namespace hrc::test_frames;
  std::vector<uint8_t> rgb(size_t{kW} * kH * 3);
  std::vector<uint16_t> depth(size_t{kW} * kH);
  for (uint32_t y = 0; y < kH; ++y) {
    for (uint32_t x = 0; x < kW; ++x) {
      for (uint32_t c = 0; c < 3; ++c) rgb[(size_t{y} * kW + x) * 3 + c] = PatternRgb(n, x, y, c);
      depth[size_t{y} * kW + x] = PatternDepth(n, x, y);
    }
  }
  return Hex(hrc::host::FrameContentHash(rgb.data(), kW * 3, depth.data(), kW * 2, kW, kH));
}

struct RunResult {
  std::vector<std::string> transcript;
  std::vector<json> results;   // action_result payloads, in log order
  std::vector<json> discards;  // discard payloads
  std::vector<json> ticks;     // the world's tick args
  json status;                 // Core::Status() at the end, before Stop
  bool finished = false;
};

class FramesE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = hrc::e2e::TestDir("hrc_frames");
    fs::create_directories(dir_ / "plugins");
    for (const auto& [from, name] :
         {std::pair<const char*, const char*>{HRC_TP_CAMERA, "camera.so"},
          {HRC_TP_WATCHER, "watcher.so"}}) {
      fs::copy_file(from, dir_ / "plugins" / name, fs::copy_options::overwrite_existing);
      fs::permissions(dir_ / "plugins" / name, fs::perms(0755));
    }
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  std::string extra_yaml_;  // more hrcd.yaml lines for the next RunOnce

  // One run of `model` (its text, with `hold_ms: 300` replaced by `hold`) on a fresh data
  // dir, to the world's 30th tick.
  RunResult RunOnce(int n, const char* model, bool realtime = false, int hang_ms = 5000,
                    const std::string& hold = "300") {
    RunResult out;
    std::string text = hrc::e2e::Slurp(model);
    const std::string key = "hold_ms: 300";
    if (auto p = text.find(key); p != std::string::npos)
      text.replace(p, key.size(), "hold_ms: " + hold);
    std::ofstream(dir_ / "model.yaml") << text;
    std::ofstream(dir_ / "cell.yaml") << "name: frames\n"
                                      << "model: model.yaml\n"
                                      << "world: test.camera\n"
                                      << "plugins:\n"
                                      << "  test.camera: {ticks: 30, period_ns: " << kTick << "}\n"
                                      << "seeds: {world: 7}\n";
    const fs::path data = dir_ / ("data" + std::to_string(n));
    const fs::path yaml = dir_ / ("hrcd" + std::to_string(n) + ".yaml");
    std::ofstream(yaml) << "data_dir: " << data.string() << "\n"
                        << "socket: {path: " << (dir_ / "s.sock").string() << "}\n"
                        << "plugin_dirs: [" << (dir_ / "plugins").string() << "]\n"
                        << "durability: none\n"
                        << "log_level: warn\n"
                        << "watchdog: {hang_ms: " << hang_ms << "}\n"
                        << extra_yaml_
                        << (realtime ? "realtime: true\ntime_scale: 5\n" : "")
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
        hrc::e2e::ForEachRecord(data, [&](const hrc::store::Record& r, const json& p) {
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
    hrc::e2e::ForEachRecord(data, [&](const hrc::store::Record& r, const json& p) {
      out.transcript.push_back(hrc::e2e::TranscriptLine(r, p));
      if (r.type == core::rt::kActionResult) out.results.push_back(p);
      if (r.type == core::rt::kDiscard) out.discards.push_back(p);
      if (r.type == core::rt::kObservation && p.value("name", "") == "tick") {
        out.ticks.push_back(p["args"]);
      }
    });
    return out;
  }

  static std::string All(const RunResult& r) {
    std::string s;
    for (const auto& l : r.transcript) s += l + "\n";
    return s;
  }

  fs::path dir_;
};

TEST_F(FramesE2e, ConsumerSeesTheWorldsPixelsAndAHeldFrameStopsTheClock) {
  RunResult r = RunOnce(0, HRC_FRAMES_MODEL);
  ASSERT_TRUE(r.finished);
  ASSERT_EQ(r.results.size(), 2u) << All(r);
  // watch_frames: 10 frames, every pixel checked, each named by camera, id and hash.
  const json& w = r.results[0];
  ASSERT_EQ(w["outcome"], "ok") << All(r);
  const json& frames = w["result"]["frames"];
  ASSERT_EQ(frames.size(), 10u) << All(r);
  EXPECT_EQ(w["result"]["pixels"], uint64_t{10} * kW * kH);
  // The world's ticks name the frames it rendered; the consumer took exactly those, in order.
  std::vector<uint64_t> rendered;
  for (const json& t : r.ticks) {
    if (t["frame"].get<uint64_t>() != 0) rendered.push_back(t["frame"].get<uint64_t>());
  }
  ASSERT_GE(rendered.size(), 11u) << All(r);
  for (size_t i = 0; i < 10; ++i) {
    const uint64_t id = frames[i]["id"].get<uint64_t>();
    EXPECT_EQ(id, rendered[i]);
    EXPECT_EQ(id, (uint64_t{1} << 48) | (i + 1));  // camera 0, its frame i+1
    EXPECT_EQ(frames[i]["camera"], "head");
    EXPECT_EQ(frames[i]["hash"], PatternHash(i + 1)) << "frame " << i + 1;
  }
  // hold_frame: the frame (the 11th) was held 300 ms of wall clock while the request waited
  // on the world, and virtual time did not move past it.
  const json& h = r.results[1];
  ASSERT_EQ(h["outcome"], "ok") << All(r);
  EXPECT_EQ(h["result"]["frames"][0]["id"].get<uint64_t>(), rendered[10]);
  EXPECT_EQ(h["result"]["released_at"], h["result"]["taken_at"]) << All(r);
  EXPECT_EQ(h["result"]["was_held"], true);
  EXPECT_EQ(h["result"]["taken_at"], 11 * kTick);
  // No frame was dropped or taken back in lockstep.
  for (const json& d : r.discards) EXPECT_NE(d["kind"], "frames_dropped") << d.dump();
  EXPECT_NE(All(r).find("\"done\""), std::string::npos) << All(r);
}

TEST_F(FramesE2e, SameSeedSameLog) {
  const RunResult first = RunOnce(0, HRC_FRAMES_MODEL);
  ASSERT_TRUE(first.finished);
  for (int n = 1; n < 3; ++n) {
    const RunResult again = RunOnce(n, HRC_FRAMES_MODEL);
    ASSERT_EQ(again.transcript.size(), first.transcript.size()) << "run " << n;
    for (size_t i = 0; i < first.transcript.size(); ++i) {
      ASSERT_EQ(again.transcript[i], first.transcript[i]) << "run " << n << ", record " << i;
    }
  }
}

TEST_F(FramesE2e, AFrameKeptPastTheHangTimeoutIsTakenBack) {
  RunResult r = RunOnce(0, HRC_FRAMES_MODEL, false, /*hang_ms=*/200, /*hold=*/"1500");
  ASSERT_TRUE(r.finished);
  bool hang = false;
  for (const json& d : r.discards) {
    if (d["kind"] == "hang" && d["detail"].contains("frames")) {
      hang = true;
      EXPECT_EQ(d["plugin"], "test.watcher");
      EXPECT_EQ(d["detail"]["camera"], "head");
      EXPECT_EQ(d["detail"]["frames"].size(), 1u);
    }
  }
  EXPECT_TRUE(hang) << All(r);
  // Once the frame was taken back the clock moved on: the world ticked to its end and the
  // holding request's 2 s deadline fired in virtual time (a timer_fired, no result) while
  // its plugin still slept.
  EXPECT_EQ(r.results.size(), 1u) << All(r);
  EXPECT_NE(All(r).find("hold_timed_out"), std::string::npos) << All(r);
  EXPECT_NE(All(r).find(" timer_fired "), std::string::npos) << All(r);
}

TEST_F(FramesE2e, RealtimeSlowConsumerDropsAreCountedAndRecorded) {
  extra_yaml_ = "frames: {ring_slots: 6, queue_depth: 3}\n";  // hrcd.yaml sizes the rings
  RunResult r = RunOnce(0, HRC_FRAMES_RT_MODEL, /*realtime=*/true);
  ASSERT_TRUE(r.finished);
  ASSERT_EQ(r.results.size(), 1u) << All(r);
  EXPECT_EQ(r.results[0]["outcome"], "ok");
  EXPECT_EQ(r.status["frames"]["ring_slots"], 6) << r.status.dump();
  EXPECT_EQ(r.status["frames"]["queue_depth"], 3) << r.status.dump();
  // daemon.status: drops per camera and subscriber.
  const json& cams = r.status["frames"]["cameras"];
  ASSERT_EQ(cams.size(), 1u) << r.status.dump();
  const uint64_t shown = cams[0]["drops"]["test.watcher"]["queue_full"].get<uint64_t>();
  EXPECT_GT(shown, 0u) << r.status.dump();
  // The log: frames_dropped records, the same count.
  uint64_t logged = 0;
  for (const json& d : r.discards) {
    if (d["kind"] != "frames_dropped") continue;
    for (const json& e : d["detail"]["drops"]) {
      EXPECT_EQ(e["camera"], "head");
      EXPECT_EQ(e["subscriber"], "test.watcher");
      EXPECT_EQ(e["reason"], "queue_full");
      logged += e["count"].get<uint64_t>();
    }
  }
  EXPECT_EQ(logged, shown) << All(r);
}

}  // namespace
