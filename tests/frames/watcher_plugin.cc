// tests/frames/watcher_plugin.cc — a toy perception consumer of hrc.frames/1 for the frames
// scenario (tests/frames_e2e_test.cc, docs/plugins.md "Frames"); library test.watcher, up to
// two instances. Actions (streaming, hrc.streaming/1 + hrc.clock/1):
//   perception.watch_frames {camera, frames: N}
//       subscribes to `camera`, waits on the world, and in each advanced(t) takes every
//       queued frame, checks EVERY pixel against tests/frames/pattern.h for the frame's
//       number (and the pose), releases it; after N frames it unsubscribes and answers ok
//       {"frames": [{"camera", "id", "hash", "vtime"}], "pixels": checked}; a wrong pixel
//       fails the request naming the frame and pixel. Subscribing to an unknown camera fails
//       it with the host's status.
//   perception.hold_frame {camera, hold_ms}
//       subscribes, takes the first frame that arrives, unsubscribes, waits on the world
//       again and keeps the frame for `hold_ms` of wall clock on its own thread; then it
//       reads now_vtime, releases the frame and answers at the next advance ok
//       {"frames": [...], "taken_at": vtime when taken, "released_at": vtime before the
//       release, "was_held": whether frame_get still had it}. In virtual time released_at ==
//       taken_at: the clock waited for the frame.
//   perception.ignore_frames {camera, until_ns}
//       subscribes and waits until virtual time `until_ns` without taking a frame (a slow
//       consumer), then unsubscribes and answers ok {"ignored": true}. Under --realtime
//       the host drops its oldest untaken frames, counted and recorded.
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hrc/plugin.hpp"
#include "tests/frames/pattern.h"

namespace {

using nlohmann::json;

struct IdLess {
  bool operator()(const hrc_request_id& a, const hrc_request_id& b) const {
    return a.seq != b.seq ? a.seq < b.seq : a.index < b.index;
  }
};

// "" when the frame holds the pattern of its number, else what is wrong.
std::string Check(const hrc::sdk::HeldFrame& f, uint64_t* pixels) {
  using namespace hrc::test_frames;
  const uint64_t n = f->camera_frame;
  if (f->rgb == nullptr || f->depth == nullptr) return "a stream is missing";
  if (f->pose[3] != PatternPoseX(n)) return "pose x is " + std::to_string(f->pose[3]);
  for (uint32_t y = 0; y < f->height; ++y) {
    for (uint32_t x = 0; x < f->width; ++x) {
      const uint8_t* p = f.Rgb(x, y);
      for (uint32_t c = 0; c < 3; ++c) {
        if (p[c] != PatternRgb(n, x, y, c)) {
          return "rgb at (" + std::to_string(x) + "," + std::to_string(y) + ") channel " +
                 std::to_string(c) + " is " + std::to_string(p[c]);
        }
      }
      if (f.DepthMm(x, y) != PatternDepth(n, x, y)) {
        return "depth at (" + std::to_string(x) + "," + std::to_string(y) + ") is " +
               std::to_string(f.DepthMm(x, y));
      }
    }
  }
  *pixels += uint64_t{f->width} * f->height;
  return "";
}

json Named(const hrc_frame& f) {
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(f.content_hash));
  return {{"camera", f.camera_id}, {"id", f.frame_id}, {"hash", hash}, {"vtime", f.vtime}};
}

class Watcher final : public hrc::sdk::Plugin {
 public:
  static constexpr uint32_t kMaxInstances = 2;
  using Plugin::Plugin;
  ~Watcher() override {
    std::vector<std::thread> ts;
    {
      std::lock_guard<std::mutex> l(mu_);
      ts.swap(threads_);
    }
    for (auto& t : ts) t.join();
  }

  void StartAction(const hrc::sdk::Request& r) override {
    const auto args = json::parse(r.args);
    const auto& h = host();
    const hrc_host_frames* fr = h.Frames();
    if (fr == nullptr) {
      h.Fail(r.id, "the host offers no hrc.frames/1", h.Now());
      return;
    }
    Job j;
    j.camera = args.value("camera", std::string("head"));
    j.want = args.value("frames", 1);
    j.hold_ms = args.value("hold_ms", -1);
    j.until = args.value("until_ns", hrc_vtime{-1});
    hrc_status s = fr->subscribe(h.ctx(), j.camera.c_str());
    if (s != HRC_OK) {
      h.Fail(r.id, "subscribe to camera '" + j.camera + "' returned " + std::to_string(s), h.Now());
      return;
    }
    {
      std::lock_guard<std::mutex> l(mu_);
      jobs_[r.id] = std::move(j);
    }
    const hrc_vtime until = j_until(r.id);
    if (h.Wait(r.id, until) != HRC_OK) h.Fail(r.id, "wait refused", h.Now());
  }

  void Cancel(hrc_request_id id) override {
    std::lock_guard<std::mutex> l(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    if (!it->second.unsubscribed) Unsubscribe(it->second.camera);
    jobs_.erase(it);
  }

  void Advanced(hrc_vtime t) override {
    std::lock_guard<std::mutex> l(mu_);
    const auto& h = host();
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      Job& j = it->second;
      const hrc_request_id id = it->first;
      if (j.until >= 0) {
        if (t < j.until) {
          h.Wait(id, j.until);
          ++it;
          continue;
        }
        Unsubscribe(j.camera);
        h.Complete(id, HRC_OUTCOME_OK, json{{"ignored", true}}.dump(), t);
        it = jobs_.erase(it);
        continue;
      }
      if (j.hold_ms >= 0) {
        if (j.finished) {  // the holder thread released the frame: answer now
          h.Complete(id, HRC_OUTCOME_OK, j.result.dump(), t);
          it = jobs_.erase(it);
          continue;
        }
        if (!j.taken) {
          hrc::sdk::HeldFrame f = hrc::sdk::HeldFrame::Next(h, j.camera.c_str());
          if (f) {
            j.taken = true;
            j.unsubscribed = true;
            Unsubscribe(j.camera);
            j.result = {{"frames", json::array({Named(*f)})}, {"taken_at", h.Now()}};
            threads_.emplace_back(&Watcher::Hold, this, id, std::move(f), j.hold_ms);
          }
        }
        h.Wait(id);
        ++it;
        continue;
      }
      std::string bad;
      while (j.got < j.want && bad.empty()) {
        hrc::sdk::HeldFrame f = hrc::sdk::HeldFrame::Next(h, j.camera.c_str());
        if (!f) break;
        bad = Check(f, &j.pixels);
        if (!bad.empty()) bad = "frame " + std::to_string(f->frame_id) + ": " + bad;
        j.frames.push_back(Named(*f));
        ++j.got;
      }  // each frame released as its HeldFrame goes
      if (!bad.empty() || j.got >= j.want) {
        Unsubscribe(j.camera);
        if (bad.empty()) {
          h.Complete(id, HRC_OUTCOME_OK, json{{"frames", j.frames}, {"pixels", j.pixels}}.dump(),
                     t);
        } else {
          h.Fail(id, bad, t);
        }
        it = jobs_.erase(it);
        continue;
      }
      h.Wait(id);
      ++it;
    }
  }

 private:
  struct Job {
    std::string camera;
    int want = 1;
    int got = 0;
    int hold_ms = -1;
    hrc_vtime until = -1;
    uint64_t pixels = 0;
    json frames = json::array();
    bool taken = false, finished = false, unsubscribed = false;
    json result;
  };

  hrc_vtime j_until(hrc_request_id id) {
    std::lock_guard<std::mutex> l(mu_);
    auto it = jobs_.find(id);
    return it != jobs_.end() && it->second.until > 0 ? it->second.until : HRC_VTIME_NONE;
  }
  void Unsubscribe(const std::string& camera) {
    (void)host().Frames()->unsubscribe(host().ctx(), camera.c_str());
  }

  // Keeps `f` for `ms` of wall clock, then notes the virtual time and releases it.
  void Hold(hrc_request_id id, hrc::sdk::HeldFrame f, int ms) {
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    const hrc_vtime at = host().Now();
    hrc_frame again{};
    again.size = sizeof again;
    const bool still = host().Frames()->frame_get(host().ctx(), f->frame_id, &again) == HRC_OK;
    f.Release();
    std::lock_guard<std::mutex> l(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    it->second.result["released_at"] = at;
    it->second.result["was_held"] = still;
    it->second.finished = true;
  }

  std::mutex mu_;
  std::map<hrc_request_id, Job, IdLess> jobs_;  // guarded by mu_
  std::vector<std::thread> threads_;            // guarded by mu_
};

constexpr const char* kActions[] = {"perception.watch_frames", "perception.hold_frame",
                                    "perception.ignore_frames", nullptr};

}  // namespace

HRC_PLUGIN(Watcher, "test.watcher", "1.0.0", HRC_KIND_PERCEPTION, nullptr, kActions,
           "a toy frames consumer that checks every pixel it reads")
