// daemon/frames/ring_recorder_test.cc — frame recording as a host-internal subscriber of the
// frame rings (ring_recorder.h): a producer publishes through daemon/host/frames.h, the
// recorder writes what it is handed, releases it, and the frames come back from the frames
// log with the ring's metadata and hash. (No e2e camera world existed when this was
// written, so the ring is driven directly.)
#include "daemon/frames/ring_recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "daemon/frames/frames_log.h"
#include "store/record.h"

namespace hrc::frames {
namespace {
namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    static int n = 0;
    path_ = (fs::temp_directory_path() /
             ("hrc_ring_rec_test_" + std::to_string(getpid()) + "_" + std::to_string(n++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

hrc_camera_desc Desc(const char* id, uint32_t w, uint32_t h,
                     uint32_t streams = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH) {
  hrc_camera_desc d{};
  d.size = sizeof d;
  d.camera_id = id;
  d.width = w;
  d.height = h;
  d.streams = streams;
  d.rate_hz = 30;
  d.fx = 525;
  d.fy = 526;
  d.cx = 319.5;
  d.cy = 239.5;
  d.distortion[0] = 0.1;
  d.distortion[4] = -0.01;
  return d;
}

// Fills a slot of `cam` with a pattern of `n` and publishes it at n/30 s with a pose that
// moves with n. Returns the frame id.
uint64_t Put(host::FrameService& svc, const std::string& cam, uint32_t n) {
  auto b = svc.Acquire("world", cam);
  EXPECT_TRUE(b.ok()) << b.status().ToString();
  if (!b.ok()) return 0;
  if (b->rgb) {
    for (uint32_t y = 0; y < b->height; ++y) {
      for (uint32_t x = 0; x < b->width * 3; ++x) {
        b->rgb[size_t{y} * b->rgb_stride + x] = static_cast<uint8_t>(x * 7 + y * 3 + n);
      }
    }
  }
  if (b->depth) {
    for (uint32_t y = 0; y < b->height; ++y) {
      auto* row = reinterpret_cast<uint16_t*>(reinterpret_cast<uint8_t*>(b->depth) +
                                              size_t{y} * b->depth_stride);
      for (uint32_t x = 0; x < b->width; ++x) row[x] = static_cast<uint16_t>(500 + x + y * n);
    }
  }
  double pose[16] = {1, 0, 0, 0.1 * n, 0, 1, 0, 0.2, 0, 0, 1, 1.5, 0, 0, 0, 1};
  auto id = svc.Publish("world", b->slot, int64_t{n} * 33'333'333, pose);
  EXPECT_TRUE(id.ok()) << id.status().ToString();
  return id.ok() ? *id : 0;
}

std::unique_ptr<FrameRecorder> Recorder(const std::string& dir, RecorderOptions o = {}) {
  o.dir = dir + "/frames";
  o.segment_bytes = 1 << 20;
  auto r = FrameRecorder::Open(o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? std::move(*r) : nullptr;
}

TEST(RingRecorder, RecordsWhatTheRingPublishesAndReleasesIt) {
  TempDir t;
  host::FrameService svc;
  ASSERT_TRUE(svc.AddCamera("world", Desc("head", 64, 48)).ok());
  std::vector<uint64_t> ids;
  {
    auto rr = RingRecorder::Start(&svc, Recorder(t.path()), /*realtime=*/false);
    ASSERT_TRUE(rr.ok()) << rr.status().ToString();
    EXPECT_EQ(svc.Subscribers("head"), 1u);  // a world renders the camera for the recorder
    for (uint32_t n = 1; n <= 6; ++n) {
      ids.push_back(Put(svc, "head", n));
      // Lockstep: the frame is outstanding until the recorder has written it.
      (*rr)->Drain();
      EXPECT_EQ(svc.Outstanding(), 0u);
    }
    EXPECT_EQ((*rr)->status().frames, 6u);
    EXPECT_TRUE((*rr)->TakeNotices().empty());
    nlohmann::json st = (*rr)->StatusJson();
    EXPECT_EQ(st["recording"], true);
    EXPECT_EQ(st["frames"], 6);
    EXPECT_EQ(st["dropped"], 0);
  }
  EXPECT_EQ(svc.Subscribers("head"), 0u);
  auto log = FramesLog::Open(t.path() + "/frames");
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  ASSERT_EQ(log->frames().size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    auto got = log->Read(i + 1);
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    const FrameMeta& m = got->view.meta;
    EXPECT_EQ(m.frame_id, ids[i]);
    EXPECT_EQ(m.camera_id, "head");
    EXPECT_EQ(m.camera_frame, i + 1);
    EXPECT_EQ(m.vtime, int64_t(i + 1) * 33'333'333);
    EXPECT_EQ(m.width, 64u);
    EXPECT_EQ(m.height, 48u);
    EXPECT_EQ(m.fx, 525);
    EXPECT_EQ(m.fy, 526);
    EXPECT_EQ(m.distortion[4], -0.01);
    EXPECT_DOUBLE_EQ(m.pose[3], 0.1 * double(i + 1));
    // The ring's hash (daemon/host/frames.h) is the recorder's: the pixels came through.
    const auto* depth = reinterpret_cast<const uint16_t*>(got->view.depth.data());
    EXPECT_EQ(m.content_hash,
              host::FrameContentHash(got->view.rgb.data(), 64 * 3, depth, 64 * 2, 64, 48));
    EXPECT_EQ(got->view.rgb[5 * 64 * 3 + 10], static_cast<uint8_t>(10 * 7 + 5 * 3 + (i + 1)));
  }
}

TEST(RingRecorder, CameraFilterSubscribesOnlyTheListedCameras) {
  TempDir t;
  host::FrameService svc;
  ASSERT_TRUE(svc.AddCamera("world", Desc("head", 8, 8)).ok());
  ASSERT_TRUE(svc.AddCamera("world", Desc("side", 8, 8, HRC_FRAME_STREAM_DEPTH)).ok());
  RecorderOptions o;
  o.cameras = {"side"};
  auto rr = RingRecorder::Start(&svc, Recorder(t.path(), o), false);
  ASSERT_TRUE(rr.ok());
  EXPECT_EQ(svc.Subscribers("head"), 0u);
  EXPECT_EQ(svc.Subscribers("side"), 1u);
  Put(svc, "side", 1);
  (*rr)->Drain();
  EXPECT_EQ((*rr)->status().frames, 1u);
  EXPECT_EQ((*rr)->status().last_camera, "side");

  RecorderOptions unknown;
  unknown.cameras = {"side", "tabletop"};
  TempDir t2;
  auto bad = RingRecorder::Start(&svc, Recorder(t2.path(), unknown), false);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Code::kNotFound);
  EXPECT_NE(bad.status().message().find("record_frames.cameras"), std::string::npos);
  EXPECT_NE(bad.status().message().find("tabletop"), std::string::npos);
  EXPECT_EQ(svc.Subscribers("side"), 1u);  // the failed start left nothing subscribed
}

TEST(RingRecorder, CapStopIsANoticeTakenOnceAndLaterFramesAreReleasedAtOnce) {
  TempDir t;
  host::FrameService svc;
  ASSERT_TRUE(svc.AddCamera("world", Desc("head", 16, 16)).ok());
  RecorderOptions o;
  o.max_bytes = 2 * store::RecordSize(kFrameHeaderBytes + 16 * 16 * 5);
  auto rr = RingRecorder::Start(&svc, Recorder(t.path(), o), false);
  ASSERT_TRUE(rr.ok());
  for (uint32_t n = 1; n <= 5; ++n) {
    Put(svc, "head", n);
    (*rr)->Drain();
    EXPECT_EQ(svc.Outstanding(), 0u);
  }
  auto notices = (*rr)->TakeNotices();
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_EQ(notices[0].reason, "max_bytes");
  EXPECT_EQ(notices[0].last_seq, 2u);
  EXPECT_EQ(notices[0].refused_frame_id, (uint64_t{1} << 48) | 3);
  EXPECT_TRUE((*rr)->TakeNotices().empty());
  nlohmann::json st = (*rr)->StatusJson();
  EXPECT_EQ(st["recording"], false);
  EXPECT_EQ(st["stop_reason"], "max_bytes");
  EXPECT_EQ(st["frames"], 2);
}

TEST(RingRecorder, RealtimeDropsAreCountedNeverSilent) {
  TempDir t;
  host::FrameOptions fo;
  fo.realtime = true;
  fo.ring_slots = 8;
  host::FrameService svc(fo);
  ASSERT_TRUE(svc.AddCamera("world", Desc("head", 320, 240)).ok());
  auto rr = RingRecorder::Start(&svc, Recorder(t.path()), /*realtime=*/true, 1);
  ASSERT_TRUE(rr.ok());
  uint32_t published = 0;
  for (uint32_t n = 1; n <= 40; ++n) {
    auto b = svc.Acquire("world", "head");
    if (!b.ok()) continue;  // every slot held: the ring counts it as the producer's drop
    ASSERT_TRUE(svc.Publish("world", b->slot, int64_t{n} * 1000, nullptr).ok());
    ++published;
  }
  (*rr)->Drain();
  nlohmann::json st = (*rr)->StatusJson();
  EXPECT_EQ(st["frames"].get<uint64_t>() + st["dropped"].get<uint64_t>(), published);
  EXPECT_EQ(svc.Outstanding(), 0u);
}

}  // namespace
}  // namespace hrc::frames
