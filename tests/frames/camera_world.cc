// tests/frames/camera_world.cc — a toy world camera for the frames scenario
// (tests/frames_e2e_test.cc, docs/plugins.md "Frames"): it declares camera `camera` (config;
// default "head") of width x height (default 640x480, Kinect v1 intrinsics) with rgb8 and
// depth16 through hrc.frames/1, ticks every `period_ns` (default 33,333,333 ns: 30 Hz) up
// to `ticks` ticks (default 30), and at each tick renders a frame — only when someone
// subscribes — with the pixels of tests/frames/pattern.h for its frame number, publishes
// it, and proposes an observation "tick" {"n", "frame"} (frame: the id, 0 when nothing was
// rendered). It answers no action.
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "hrc/plugin.hpp"
#include "tests/frames/pattern.h"

namespace {

using hrc::test_frames::PatternDepth;
using hrc::test_frames::PatternPoseX;
using hrc::test_frames::PatternRgb;

class CameraWorld final : public hrc::sdk::Plugin {
 public:
  explicit CameraWorld(const hrc_host* h) : Plugin(h) {
    auto c = nlohmann::json::parse(host().Config());
    period_ = c.value("period_ns", int64_t{33333333});
    ticks_ = c.value("ticks", int64_t{30});
    camera_ = c.value("camera", std::string("head"));
    frames_ = host().Frames();
    if (frames_ == nullptr) {
      host().Log(HRC_LOG_ERROR, "the host offers no hrc.frames/1");
      return;
    }
    hrc_camera_desc d{};
    d.size = sizeof d;
    d.camera_id = camera_.c_str();
    d.width = c.value("width", 640u);
    d.height = c.value("height", 480u);
    d.streams = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH;
    d.rate_hz = 1e9 / static_cast<double>(period_);
    d.fx = d.fy = 525.0;
    d.cx = 319.5;
    d.cy = 239.5;
    hrc_status s = frames_->add_camera(host().ctx(), &d);
    if (s != HRC_OK) {
      host().Log(HRC_LOG_ERROR, "add_camera returned " + std::to_string(s));
      frames_ = nullptr;
    }
  }
  void StartAction(const hrc::sdk::Request& r) override {
    host().Fail(r.id, "the camera world answers no action", host().Now());
  }
  std::optional<hrc_vtime> NextTime() override {
    if (done_ >= ticks_) return std::nullopt;
    return (done_ + 1) * period_;
  }
  void Advance(hrc_vtime t) override {
    while (done_ < ticks_ && (done_ + 1) * period_ <= t) {
      ++done_;
      uint64_t id = Render(done_ * period_);
      host().Propose("observation",
                     "{\"name\":\"tick\",\"args\":{\"n\":" + std::to_string(done_) +
                         ",\"frame\":" + std::to_string(id) + "}}",
                     done_ * period_);
    }
  }
  void Resume(hrc_vtime last, std::string_view) override {
    done_ = period_ > 0 ? last / period_ : 0;
  }

 private:
  // Renders and publishes one frame if anyone watches; its id, or 0.
  uint64_t Render(hrc_vtime t) {
    if (frames_ == nullptr || frames_->subscribers(host().ctx(), camera_.c_str()) == 0) return 0;
    hrc_frame_buffer b{};
    b.size = sizeof b;
    if (frames_->acquire(host().ctx(), camera_.c_str(), &b) != HRC_OK) return 0;
    const uint64_t n = published_ + 1;  // the camera frame number the host will give it
    for (uint32_t y = 0; y < b.height; ++y) {
      uint8_t* row = b.rgb + size_t{b.rgb_stride} * y;
      auto* drow = reinterpret_cast<uint16_t*>(reinterpret_cast<uint8_t*>(b.depth) +
                                               size_t{b.depth_stride} * y);
      for (uint32_t x = 0; x < b.width; ++x) {
        for (uint32_t c = 0; c < 3; ++c) row[x * 3 + c] = PatternRgb(n, x, y, c);
        drow[x] = PatternDepth(n, x, y);
      }
    }
    double pose[16] = {1, 0, 0, PatternPoseX(n), 0, 1, 0, 0, 0, 0, 1, 1.2, 0, 0, 0, 1};
    uint64_t id = 0;
    if (frames_->publish(host().ctx(), b.slot, t, pose, &id) != HRC_OK) {
      (void)frames_->abandon(host().ctx(), b.slot);
      return 0;
    }
    ++published_;
    return id;
  }

  int64_t period_ = 33333333;
  int64_t ticks_ = 30;
  std::string camera_;
  const hrc_host_frames* frames_ = nullptr;
  int64_t done_ = 0;        // core thread only
  uint64_t published_ = 0;  // core thread only
};

constexpr const char* kEvents[] = {"observation", nullptr};

}  // namespace

HRC_PLUGIN(CameraWorld, "test.camera", "1.0.0", HRC_KIND_WORLD, kEvents, nullptr,
           "a toy 30 Hz RGB-D camera world for the frames test")
