// daemon/host/frames_test.cc — the frame rings of hrc.frames/1 (daemon/host/frames.h):
// cameras, slots and reference counts, ids, hashes, lockstep and realtime drops, the
// watchdog's take-back, and the host-internal subscriber.
#include "daemon/host/frames.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace hrc::host {
namespace {

using std::chrono::milliseconds;

hrc_camera_desc Desc(const char* id, uint32_t w = 8, uint32_t h = 4,
                     uint32_t streams = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH) {
  hrc_camera_desc d{};
  d.size = sizeof d;
  d.camera_id = id;
  d.width = w;
  d.height = h;
  d.streams = streams;
  d.rate_hz = 30;
  d.fx = d.fy = 525;
  d.cx = 319.5;
  d.cy = 239.5;
  d.distortion[0] = 0.1;
  return d;
}

// Acquires a slot of `cam`, fills it with `v` (rgb bytes v, depth v*10) and publishes it.
uint64_t Put(FrameService& fs, const std::string& cam, uint8_t v, hrc_vtime t,
             const std::string& producer = "world") {
  auto b = fs.Acquire(producer, cam);
  EXPECT_TRUE(b.ok()) << b.status().ToString();
  if (!b.ok()) return 0;
  if (b->rgb) std::memset(b->rgb, v, size_t{b->rgb_stride} * b->height);
  if (b->depth) {
    for (size_t i = 0; i < size_t{b->width} * b->height; ++i) b->depth[i] = uint16_t(v * 10);
  }
  auto id = fs.Publish(producer, b->slot, t, nullptr);
  EXPECT_TRUE(id.ok()) << id.status().ToString();
  return id.ok() ? *id : 0;
}

TEST(Frames, AddCameraChecksEveryField) {
  FrameService fs;
  auto d = Desc("head");
  d.camera_id = "bad id";
  EXPECT_EQ(fs.AddCamera("world", d).code(), Code::kInvalidArgument);
  d = Desc("head", 0, 4);
  EXPECT_NE(fs.AddCamera("world", d).message().find("width and height"), std::string::npos);
  d = Desc("head", 8, 4, 0);
  EXPECT_NE(fs.AddCamera("world", d).message().find("streams"), std::string::npos);
  d = Desc("head");
  d.fx = 0;
  EXPECT_NE(fs.AddCamera("world", d).message().find("fx and fy"), std::string::npos);
  d = Desc("head");
  d.size = 16;
  EXPECT_NE(fs.AddCamera("world", d).message().find("size"), std::string::npos);
  ASSERT_TRUE(fs.AddCamera("world", Desc("head")).ok());
  Status dup = fs.AddCamera("other", Desc("head"));
  EXPECT_EQ(dup.code(), Code::kAlreadyExists);
  EXPECT_NE(dup.message().find("already declared by 'world'"), std::string::npos);
  EXPECT_EQ(ToHrcStatus(dup), HRC_E_PERMISSION);
}

TEST(Frames, ConsumerReadsTheProducersBufferNoCopy) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("head")).ok());
  ASSERT_TRUE(fs.Subscribe("perception", "head").ok());
  auto b = fs.Acquire("world", "head");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->rgb_stride, 24u);
  EXPECT_EQ(b->depth_stride, 16u);
  for (uint32_t i = 0; i < 8 * 4 * 3; ++i) b->rgb[i] = uint8_t(i);
  for (uint32_t i = 0; i < 8 * 4; ++i) b->depth[i] = uint16_t(1000 + i);
  double pose[16] = {1, 0, 0, 0.5, 0, 1, 0, 0.25, 0, 0, 1, 1.5, 0, 0, 0, 1};
  auto id = fs.Publish("world", b->slot, 33'333'333, pose);
  ASSERT_TRUE(id.ok()) << id.status().ToString();
  EXPECT_EQ(*id, (uint64_t{1} << 48) | 1);

  auto taken = fs.Next("perception", "head");
  ASSERT_TRUE(taken.ok());
  EXPECT_EQ(*taken, *id);
  hrc_frame f{};
  f.size = sizeof f;
  ASSERT_TRUE(fs.Get("perception", *taken, &f).ok());
  EXPECT_EQ(f.rgb, b->rgb);  // the very bytes the producer wrote
  EXPECT_EQ(f.depth, b->depth);
  EXPECT_EQ(f.size, sizeof f);
  EXPECT_STREQ(f.camera_id, "head");
  EXPECT_EQ(f.vtime, 33'333'333);
  EXPECT_EQ(f.width, 8u);
  EXPECT_EQ(f.camera_frame, 1u);
  EXPECT_EQ(f.fx, 525);
  EXPECT_EQ(f.distortion[0], 0.1);
  EXPECT_EQ(f.pose[3], 0.5);
  EXPECT_EQ(f.pose[11], 1.5);
  EXPECT_EQ(f.depth[5], 1005);
  EXPECT_EQ(f.content_hash, FrameContentHash(b->rgb, 24, b->depth, 16, 8, 4));
  EXPECT_EQ(fs.Outstanding(), 1u);
  EXPECT_TRUE(fs.Release("perception", *taken));
  EXPECT_FALSE(fs.Release("perception", *taken));  // once
  EXPECT_EQ(fs.Outstanding(), 0u);
  EXPECT_EQ(fs.Get("perception", *taken, &f).code(), Code::kNotFound);
}

TEST(Frames, HashCoversEveryPixelButNoPadding) {
  std::vector<uint8_t> rgb(8 * 4 * 3, 7), padded(10 * 4 * 3, 9);
  std::vector<uint16_t> depth(8 * 4, 1200);
  for (int y = 0; y < 4; ++y) std::memcpy(&padded[size_t(y) * 30], &rgb[size_t(y) * 24], 24);
  uint64_t h = FrameContentHash(rgb.data(), 24, depth.data(), 16, 8, 4);
  EXPECT_EQ(h, FrameContentHash(padded.data(), 30, depth.data(), 16, 8, 4));
  depth[31] = 1201;
  EXPECT_NE(h, FrameContentHash(rgb.data(), 24, depth.data(), 16, 8, 4));
  EXPECT_NE(h, FrameContentHash(rgb.data(), 24, nullptr, 0, 8, 4));
}

TEST(Frames, IdsAreCameraIndexAndCounter) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.AddCamera("world", Desc("b", 4, 2, HRC_FRAME_STREAM_DEPTH)).ok());
  EXPECT_EQ(Put(fs, "a", 1, 0), (uint64_t{1} << 48) | 1);
  EXPECT_EQ(Put(fs, "b", 1, 0), (uint64_t{2} << 48) | 1);
  EXPECT_EQ(Put(fs, "a", 1, 10), (uint64_t{1} << 48) | 2);
  // No subscriber: numbered, then free at once.
  EXPECT_EQ(fs.Outstanding(), 0u);
  EXPECT_STREQ(fs.CameraAt(1), "b");
  EXPECT_EQ(fs.CameraAt(2), nullptr);
  hrc_camera_desc d{};
  d.size = sizeof d;
  ASSERT_TRUE(fs.Camera("b", &d).ok());
  EXPECT_EQ(d.streams, HRC_FRAME_STREAM_DEPTH);
  EXPECT_STREQ(d.producer_id, "world");
  EXPECT_EQ(d.ring_slots, 4u);
}

TEST(Frames, AbandonUsesNoNumber) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  auto b = fs.Acquire("world", "a");
  ASSERT_TRUE(b.ok());
  ASSERT_TRUE(fs.Abandon("world", b->slot).ok());
  EXPECT_EQ(fs.Abandon("world", b->slot).code(), Code::kNotFound);
  EXPECT_EQ(fs.Publish("world", b->slot, 0, nullptr).status().code(), Code::kNotFound);
  EXPECT_EQ(Put(fs, "a", 1, 0), (uint64_t{1} << 48) | 1);
}

TEST(Frames, ProducerChecks) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  EXPECT_EQ(fs.Acquire("thief", "a").status().code(), Code::kFailedPrecondition);
  EXPECT_EQ(fs.Acquire("world", "nope").status().code(), Code::kNotFound);
  Put(fs, "a", 1, 100);
  auto b = fs.Acquire("world", "a");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(fs.Publish("thief", b->slot, 200, nullptr).status().code(), Code::kNotFound);
  EXPECT_EQ(fs.Publish("world", b->slot, 99, nullptr).status().code(), Code::kInvalidArgument);
  double bad[16] = {};
  bad[4] = std::nan("");
  EXPECT_EQ(fs.Publish("world", b->slot, 200, bad).status().code(), Code::kInvalidArgument);
  EXPECT_TRUE(fs.Publish("world", b->slot, 100, nullptr).ok());  // same time is fine
}

TEST(Frames, SlotIsFreeOnlyWhenEverySubscriberReleased) {
  FrameOptions o;
  o.ring_slots = 2;
  FrameService fs(o);
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("p1", "a").ok());
  ASSERT_TRUE(fs.Subscribe("p2", "a").ok());
  ASSERT_TRUE(fs.Subscribe("p2", "a").ok());  // twice is once
  EXPECT_EQ(fs.Subscribers("a"), 2u);
  uint64_t f1 = Put(fs, "a", 1, 0);
  uint64_t f2 = Put(fs, "a", 2, 1);
  EXPECT_EQ(fs.Outstanding(), 4u);  // two frames queued to two subscribers
  // Lockstep: the ring is full until a slot's last reference goes.
  EXPECT_EQ(fs.Acquire("world", "a").status().code(), Code::kResourceExhausted);
  ASSERT_EQ(*fs.Next("p1", "a"), f1);
  EXPECT_TRUE(fs.Release("p1", f1));
  EXPECT_EQ(fs.Acquire("world", "a").status().code(), Code::kResourceExhausted);
  ASSERT_EQ(*fs.Next("p2", "a"), f1);
  EXPECT_TRUE(fs.Release("p2", f1));
  auto b = fs.Acquire("world", "a");
  ASSERT_TRUE(b.ok());
  ASSERT_TRUE(fs.Abandon("world", b->slot).ok());
  EXPECT_EQ(*fs.Next("p2", "a"), f2);
  EXPECT_EQ(fs.Next("p2", "a").status().code(), Code::kNotFound);  // none left
  auto drops = fs.TakeDrops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].reason, "ring_full");
  EXPECT_EQ(drops[0].subscriber, "world");
  EXPECT_EQ(drops[0].count, 2u);
  EXPECT_TRUE(fs.TakeDrops().empty());
  EXPECT_EQ(fs.StatusJson()["cameras"][0]["ring_full"], 2);
}

TEST(Frames, RealtimeDropsTheOldestUntakenFrame) {
  FrameOptions o;
  o.realtime = true;
  o.queue_depth = 2;
  FrameService fs(o);
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("slow", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 0);
  uint64_t f2 = Put(fs, "a", 2, 1);
  uint64_t f3 = Put(fs, "a", 3, 2);
  EXPECT_EQ(fs.Outstanding(), 2u);
  auto drops = fs.TakeDrops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].reason, "queue_full");
  EXPECT_EQ(drops[0].subscriber, "slow");
  EXPECT_EQ(drops[0].camera, "a");
  EXPECT_EQ(drops[0].last_frame_id, f1);
  EXPECT_EQ(*fs.Next("slow", "a"), f2);
  EXPECT_EQ(*fs.Next("slow", "a"), f3);
  EXPECT_EQ(fs.StatusJson()["cameras"][0]["subscribers"][0]["dropped"]["queue_full"], 1);
  // The count outlives the subscription (daemon.status after the consumer is done).
  fs.Release("slow", f2);
  fs.Release("slow", f3);
  ASSERT_TRUE(fs.Unsubscribe("slow", "a").ok());
  nlohmann::json st = fs.StatusJson()["cameras"][0];
  EXPECT_TRUE(st["subscribers"].empty());
  EXPECT_EQ(st["drops"]["slow"]["queue_full"], 1);
  EXPECT_EQ(st["dropped"], 1);
}

TEST(Frames, RealtimeFullRingReclaimsTheOldestNobodyHolds) {
  FrameOptions o;
  o.realtime = true;
  o.ring_slots = 2;
  o.queue_depth = 2;
  FrameService fs(o);
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("slow", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 0);
  uint64_t f2 = Put(fs, "a", 2, 1);
  uint64_t f3 = Put(fs, "a", 3, 2);  // reclaims f1's slot
  auto drops = fs.TakeDrops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].reason, "ring_reclaimed");
  EXPECT_EQ(drops[0].last_frame_id, f1);
  // Held frames are never reclaimed: with both slots held the producer loses its frame.
  EXPECT_EQ(*fs.Next("slow", "a"), f2);
  EXPECT_EQ(*fs.Next("slow", "a"), f3);
  EXPECT_EQ(fs.Acquire("world", "a").status().code(), Code::kResourceExhausted);
  drops = fs.TakeDrops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].reason, "ring_full");
}

TEST(Frames, UnsubscribeReleasesQueuedButNotHeld) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("p", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 0);
  Put(fs, "a", 2, 1);
  ASSERT_EQ(*fs.Next("p", "a"), f1);
  ASSERT_TRUE(fs.Unsubscribe("p", "a").ok());
  EXPECT_EQ(fs.Unsubscribe("p", "a").code(), Code::kNotFound);
  EXPECT_EQ(fs.Subscribers("a"), 0u);
  EXPECT_EQ(fs.Outstanding(), 1u);  // f1, still held
  hrc_frame f{};
  f.size = sizeof f;
  ASSERT_TRUE(fs.Get("p", f1, &f).ok());
  EXPECT_EQ(f.rgb[0], 1);
  EXPECT_EQ(fs.Next("p", "a").status().code(), Code::kFailedPrecondition);
  EXPECT_TRUE(fs.Release("p", f1));
  EXPECT_EQ(fs.Outstanding(), 0u);
  // After unsubscribing, new frames are not queued to it.
  Put(fs, "a", 3, 2);
  EXPECT_EQ(fs.Outstanding(), 0u);
}

TEST(Frames, SubscribingToAnUnknownCameraNamesTheKnownOnes) {
  FrameService fs;
  Status none = fs.Subscribe("p", "head");
  EXPECT_NE(none.message().find("no camera is declared"), std::string::npos);
  ASSERT_TRUE(fs.AddCamera("world", Desc("head")).ok());
  ASSERT_TRUE(fs.AddCamera("world", Desc("wrist")).ok());
  Status s = fs.Subscribe("p", "hed");
  EXPECT_EQ(s.code(), Code::kNotFound);
  EXPECT_NE(s.message().find("unknown camera 'hed'; known cameras: head, wrist"), std::string::npos)
      << s.message();
}

TEST(Frames, GetTakesAQueuedFrameAndWritesNothingPastSize) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("p", "a").ok());
  ASSERT_TRUE(fs.Subscribe("q", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 5);
  uint64_t f2 = Put(fs, "a", 2, 6);
  // A 1.0 reader: 48 bytes; the rest of its struct untouched.
  hrc_frame old;
  std::memset(&old, 0xAB, sizeof old);
  old.size = 48;
  ASSERT_TRUE(fs.Get("p", f2, &old).ok());  // out of order: takes f2
  EXPECT_EQ(old.size, 48u);
  EXPECT_EQ(old.frame_id, f2);
  EXPECT_EQ(old.vtime, 6);
  EXPECT_NE(old.rgb, nullptr);
  EXPECT_EQ(old.camera_frame, 0xABABABABABABABABull);
  old.size = 40;
  EXPECT_EQ(fs.Get("p", f2, &old).code(), Code::kInvalidArgument);
  EXPECT_EQ(*fs.Next("p", "a"), f1);  // f2 is no longer queued
  EXPECT_EQ(fs.Next("p", "a").status().code(), Code::kNotFound);
  hrc_frame f{};
  f.size = sizeof f;
  EXPECT_EQ(fs.Get("stranger", f1, &f).code(), Code::kNotFound);
  EXPECT_EQ(fs.Get("p", (uint64_t{9} << 48) | 1, &f).code(), Code::kNotFound);
}

TEST(Frames, WatchdogTakesBackWhatAPluginKeeps) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("hog", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 0);
  uint64_t f2 = Put(fs, "a", 2, 1);
  ASSERT_EQ(*fs.Next("hog", "a"), f1);
  auto now = std::chrono::steady_clock::now();
  EXPECT_TRUE(fs.Expire(now, milliseconds(60'000)).empty());  // not yet
  auto hangs = fs.Expire(now + milliseconds(60'001), milliseconds(60'000));
  ASSERT_EQ(hangs.size(), 1u);
  EXPECT_EQ(hangs[0].subscriber, "hog");
  EXPECT_EQ(hangs[0].camera, "a");
  EXPECT_EQ(hangs[0].frame_ids, (std::vector<uint64_t>{f1, f2}));
  EXPECT_EQ(fs.Outstanding(), 0u);
  EXPECT_FALSE(fs.Release("hog", f1));  // already taken back
  auto drops = fs.TakeDrops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].reason, "hang");
  EXPECT_EQ(drops[0].count, 2u);
  EXPECT_EQ(fs.Subscribers("a"), 1u);  // still subscribed: only the frames were taken back
}

TEST(Frames, InternalSubscriberGetsEveryFrameAndHoldsTheClock) {
  FrameService fs;
  std::vector<FrameRef> got;
  auto h =
      fs.AddInternalSubscriber("host.record", "", [&](FrameRef r) { got.push_back(std::move(r)); });
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(fs.AddInternalSubscriber("host.record", "nope", nullptr).status().code(),
            Code::kNotFound);
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());  // added later: attached too
  EXPECT_EQ(fs.Subscribers("a"), 1u);
  uint64_t f1 = Put(fs, "a", 4, 0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].frame().frame_id, f1);
  EXPECT_EQ(got[0].frame().rgb[0], 4);
  EXPECT_EQ(got[0].frame().size, sizeof(hrc_frame));
  EXPECT_EQ(fs.Outstanding(), 1u);  // the clock waits for the recorder too
  // The watchdog never takes a frame back from the host's own subscriber.
  EXPECT_TRUE(fs.Expire(std::chrono::steady_clock::now() + milliseconds(1'000'000), milliseconds(1))
                  .empty());
  FrameRef moved = std::move(got[0]);
  EXPECT_FALSE(got[0]);
  EXPECT_TRUE(moved);
  moved.Reset();
  EXPECT_EQ(fs.Outstanding(), 0u);
  fs.RemoveInternalSubscriber(*h);
  EXPECT_EQ(fs.Subscribers("a"), 0u);
  Put(fs, "a", 5, 1);
  EXPECT_EQ(got.size(), 1u);
  ASSERT_TRUE(fs.AddCamera("world", Desc("b")).ok());
  EXPECT_EQ(fs.Subscribers("b"), 0u);
}

TEST(Frames, ReadyMarksForFramesSink) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.AddCamera("world", Desc("b")).ok());
  ASSERT_TRUE(fs.Subscribe("z", "a").ok());
  ASSERT_TRUE(fs.Subscribe("y", "b").ok());
  ASSERT_TRUE(fs.Subscribe("y", "a").ok());
  EXPECT_TRUE(fs.TakeReady().empty());
  Put(fs, "a", 1, 0);
  Put(fs, "b", 1, 0);
  auto r = fs.TakeReady();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0], (std::pair<std::string, std::string>{"y", "a"}));
  EXPECT_EQ(r[1], (std::pair<std::string, std::string>{"y", "b"}));
  EXPECT_EQ(r[2], (std::pair<std::string, std::string>{"z", "a"}));
  EXPECT_TRUE(fs.TakeReady().empty());
}

TEST(Frames, RemoveSubscriberReleasesEverything) {
  FrameService fs;
  ASSERT_TRUE(fs.AddCamera("world", Desc("a")).ok());
  ASSERT_TRUE(fs.Subscribe("p", "a").ok());
  uint64_t f1 = Put(fs, "a", 1, 0);
  Put(fs, "a", 2, 1);
  ASSERT_EQ(*fs.Next("p", "a"), f1);
  fs.RemoveSubscriber("p");
  EXPECT_EQ(fs.Outstanding(), 0u);
  EXPECT_EQ(fs.Subscribers("a"), 0u);
  EXPECT_EQ(fs.StatusJson()["cameras"][0]["slots_in_use"], 0);
}

}  // namespace
}  // namespace hrc::host
