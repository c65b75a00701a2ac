// bench/frames/bench_consumer.cc — a consumer of bench/frames_bench.cc (library
// bench.consumer, two instances): it subscribes to the camera its config names
// ("subscribe", created after the producer); on frames_ready (hrc.frames-sink/1) it takes
// every queued frame, maps it, checks that the first 8 bytes of rgb hold the rgb pointer
// itself (the producer stamped its slot's address there: the same buffer, no copy), reads
// one pixel and releases it. bench.stats.a and bench.stats.b (one routed to each instance)
// answer {"frames", "same_buffer", "other_buffer"}.
#include <atomic>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "hrc/plugin.hpp"

namespace {

class BenchConsumer final : public hrc::sdk::Plugin {
 public:
  static constexpr uint32_t kMaxInstances = 2;
  explicit BenchConsumer(const hrc_host* h) : Plugin(h) {
    const std::string cam = nlohmann::json::parse(host().Config()).value("subscribe", "bench");
    const hrc_host_frames* f = host().Frames();
    if (f == nullptr || f->subscribe(host().ctx(), cam.c_str()) != HRC_OK) {
      host().Log(HRC_LOG_ERROR, "cannot subscribe to camera '" + cam + "'");
    }
  }
  void StartAction(const hrc::sdk::Request& r) override {
    const auto& h = host();
    nlohmann::json j{{"frames", frames_.load()},
                     {"same_buffer", same_.load()},
                     {"other_buffer", other_.load()},
                     {"sum", sum_.load()}};
    h.Complete(r.id, HRC_OUTCOME_OK, j.dump(), h.Now());
  }
  void FramesReady(std::string_view camera) override {
    const std::string cam(camera);
    while (true) {
      hrc::sdk::HeldFrame f = hrc::sdk::HeldFrame::Next(host(), cam.c_str());
      if (!f) break;
      const uint8_t* stamped = nullptr;
      std::memcpy(&stamped, f->rgb, sizeof stamped);
      (stamped == f->rgb ? same_ : other_)++;
      sum_ += f.Rgb(f->width / 2, f->height / 2)[0] + f.DepthMm(f->width / 2, f->height / 2);
      ++frames_;
    }
  }

 private:
  std::atomic<uint64_t> frames_{0}, same_{0}, other_{0}, sum_{0};
};

constexpr const char* kActions[] = {"bench.stats.a", "bench.stats.b", nullptr};

}  // namespace

HRC_PLUGIN(BenchConsumer, "bench.consumer", "1.0.0", HRC_KIND_PERCEPTION, nullptr, kActions,
           "frames_bench consumer")
