// bench/frames/bench_camera.cc — the producer of bench/frames_bench.cc: a world that
// declares camera "bench" (640x480 rgb8 + depth16, config width/height) through
// hrc.frames/1 and, at every advance, acquires a slot, stamps the slot's own rgb address
// into its first 8 bytes (so a consumer can tell it reads the producer's buffer, not a
// copy), fills the frame once per slot with a fixed pattern (rendering is not what the
// bench measures) and publishes it. Its next time is always the next 30 Hz tick.
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "hrc/plugin.hpp"

namespace {

class BenchCamera final : public hrc::sdk::Plugin {
 public:
  explicit BenchCamera(const hrc_host* h) : Plugin(h) {
    auto c = nlohmann::json::parse(host().Config());
    frames_ = host().Frames();
    if (frames_ == nullptr) return;
    hrc_camera_desc d{};
    d.size = sizeof d;
    d.camera_id = "bench";
    d.width = c.value("width", 640u);
    d.height = c.value("height", 480u);
    d.streams = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH;
    d.rate_hz = 30;
    d.fx = d.fy = 525;
    d.cx = 319.5;
    d.cy = 239.5;
    if (frames_->add_camera(host().ctx(), &d) != HRC_OK) frames_ = nullptr;
  }
  void StartAction(const hrc::sdk::Request& r) override {
    host().Fail(r.id, "no actions", host().Now());
  }
  std::optional<hrc_vtime> NextTime() override { return last_ + 33333333; }
  void Advance(hrc_vtime t) override {
    last_ = t;
    if (frames_ == nullptr) return;
    hrc_frame_buffer b{};
    b.size = sizeof b;
    if (frames_->acquire(host().ctx(), "bench", &b) != HRC_OK) return;
    if (filled_.insert(b.rgb).second) {
      for (size_t i = 0; i < size_t{b.rgb_stride} * b.height; ++i) b.rgb[i] = uint8_t(i * 7);
      for (size_t i = 0; i < size_t{b.width} * b.height; ++i) b.depth[i] = uint16_t(500 + i % 3000);
    }
    const uint8_t* self = b.rgb;
    std::memcpy(b.rgb, &self, sizeof self);
    static const double kPose[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    if (frames_->publish(host().ctx(), b.slot, t, kPose, nullptr) != HRC_OK) {
      (void)frames_->abandon(host().ctx(), b.slot);
    }
  }

 private:
  const hrc_host_frames* frames_ = nullptr;
  hrc_vtime last_ = 0;
  std::set<const uint8_t*> filled_;  // core thread only
};

constexpr const char* kEvents[] = {"observation", nullptr};

}  // namespace

HRC_PLUGIN(BenchCamera, "bench.camera", "1.0.0", HRC_KIND_WORLD, kEvents, nullptr,
           "frames_bench producer")
