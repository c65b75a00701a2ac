// daemon/host/frames.h — the host-owned frame rings behind hrc.frames/1 (api/include/hrc/
// plugin.h; docs/plugins.md, "Frames"; docs/architecture.md, "Large data (camera frames)").
//
// One ring of `ring_slots` slots per camera, allocated once by AddCamera. A slot is free,
// the producer's (Acquire until Publish or Abandon), or published: then it carries one
// reference per subscriber that has it queued (not taken yet) or held (taken, not released),
// and it is free again when the last reference goes. Consumers read the slot's own memory:
// nothing is copied between producer and consumer.
//
// Subscribers are named: a plugin instance by its instance id ("perception"), a subscriber
// inside the host (frame recording) by the name it gives AddInternalSubscriber
// ("host.record"). Plugin subscribers take frames with Next/Get and give them back with
// Release; internal subscribers are handed a FrameRef at publish.
//
// Lockstep (FrameOptions::realtime = false): every subscriber gets every frame; Outstanding()
// counts what is queued or held, and the core does not advance virtual time while it is
// not 0. A frame a plugin keeps past the hang timeout (wall clock) is taken back by Expire,
// for the watchdog to count and log. Realtime: a subscriber's queue of untaken frames holds
// at most `queue_depth`; publishing past it drops its oldest untaken frame, and Acquire on a
// full ring reclaims the oldest published slot nobody holds; each drop is counted per
// camera and subscriber (StatusJson, TakeDrops), never silent.
//
// Frame ids: ((camera index + 1) << 48) | camera_frame; camera_frame counts publishes of the
// camera from 1. The content hash is XXH3-64 (seed 0) of the rgb rows then the depth rows,
// padding excluded (computed at Publish, outside the lock).
//
// [thread-safe]: every method may be called from any thread; one mutex guards the state,
// and no callback runs while it is held.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hrc/plugin.h"
#include "hrc/status.hpp"

namespace hrc::host {

struct FrameOptions {
  // Slots per camera ring (hrcd.yaml `frames.ring_slots`). Default 4; 2..64.
  uint32_t ring_slots = 4;
  // Under --realtime: untaken frames kept per subscriber before the oldest is dropped
  // (hrcd.yaml `frames.queue_depth`). Default 2; 1..ring_slots.
  uint32_t queue_depth = 2;
  // --realtime: drop-oldest for slow consumers. Default false: lockstep (virtual time).
  bool realtime = false;
};

// hrc::Status code → the ABI's status (kAlreadyExists and kFailedPrecondition →
// HRC_E_PERMISSION, kUnavailable and kResourceExhausted → HRC_E_UNAVAILABLE).
hrc_status ToHrcStatus(const Status& s);

// XXH3-64 of a frame's pixels as hrc_frame.content_hash defines it. Exposed for tests and
// for readers of recorded frames.
uint64_t FrameContentHash(const uint8_t* rgb, uint32_t rgb_stride, const uint16_t* depth,
                          uint32_t depth_stride, uint32_t width, uint32_t height);

class FrameService;

// A host-internal subscriber's reference to one published frame (move-only). While it
// lives, frame()'s pointers stay valid and the slot is not reused; in lockstep the clock
// waits for it. Destroying it (or Reset) gives the reference back. The host never takes a
// frame back from a FrameRef (the watchdog only takes back what plugins hold).
class FrameRef {
 public:
  FrameRef() = default;
  FrameRef(FrameRef&& o) noexcept { *this = std::move(o); }
  FrameRef& operator=(FrameRef&& o) noexcept;
  FrameRef(const FrameRef&) = delete;
  FrameRef& operator=(const FrameRef&) = delete;
  ~FrameRef() { Reset(); }

  explicit operator bool() const { return svc_ != nullptr; }
  // The whole frame (size = sizeof(hrc_frame)); camera_id is the camera's id.
  const hrc_frame& frame() const { return *frame_; }
  void Reset();

 private:
  friend class FrameService;
  FrameService* svc_ = nullptr;
  uint64_t sub_ = 0;  // the internal subscription
  uint64_t frame_id_ = 0;
  const hrc_frame* frame_ = nullptr;
};

// Called once per frame published to an internal subscriber's camera, on the publishing
// thread (a world's own thread: worlds publish from advance), after the frame is numbered
// and hashed, with no lock held. It must not block (hand the FrameRef to your own thread)
// and must not call FrameService except through the FrameRef.
using FrameCallback = std::function<void(FrameRef)>;

// A camera as the service knows it.
struct CameraInfo {
  uint32_t index = 0;  // add order, the high bits of its frame ids
  std::string id;
  std::string producer;  // the instance that added it
  uint32_t width = 0, height = 0, streams = 0;
  double rate_hz = 0, fx = 0, fy = 0, cx = 0, cy = 0;
  double distortion[5] = {0, 0, 0, 0, 0};
  uint32_t rgb_stride = 0, depth_stride = 0, ring_slots = 0;
};

// Drops since the last TakeDrops, one entry per (camera, subscriber, reason), sorted.
// reason: "queue_full" (realtime: the subscriber's oldest untaken frame, for a newer one),
// "ring_reclaimed" (realtime: Acquire on a full ring took back the oldest untaken frame),
// "ring_full" (the producer's frame: every slot held; subscriber = the producer),
// "hang" (held or untaken past the hang timeout, taken back by the watchdog).
struct FrameDrop {
  std::string camera;
  std::string subscriber;
  std::string reason;
  uint64_t count = 0;
  uint64_t last_frame_id = 0;  // the newest frame id lost (0 for ring_full: none numbered)
};

// What the watchdog took back from a plugin subscriber (Expire).
struct FrameHang {
  std::string subscriber;
  std::string camera;
  std::vector<uint64_t> frame_ids;  // held or queued past the timeout, now released
};

class FrameService {
 public:
  explicit FrameService(FrameOptions options = {});
  ~FrameService();
  FrameService(const FrameService&) = delete;
  FrameService& operator=(const FrameService&) = delete;

  const FrameOptions& options() const { return options_; }

  // --- producer (hrc_host_frames: add_camera, subscribers, acquire, publish, abandon) ---
  // kInvalidArgument naming the field; kAlreadyExists for a taken id.
  Status AddCamera(const std::string& producer, const hrc_camera_desc& desc);
  uint32_t Subscribers(const std::string& camera) const;
  // A free slot of `producer`'s camera. kResourceExhausted when the ring is full (counted
  // as a ring_full drop), kNotFound, kFailedPrecondition (another producer's camera).
  Result<hrc_frame_buffer> Acquire(const std::string& producer, const std::string& camera);
  // Numbers, hashes and queues the slot to every subscriber; returns the frame id.
  // `pose` = 16 doubles or nullptr (identity). kNotFound (no such acquired slot of this
  // producer), kInvalidArgument (vtime before the camera's previous frame, pose not finite).
  Result<uint64_t> Publish(const std::string& producer, uint64_t slot, hrc_vtime vtime,
                           const double* pose);
  Status Abandon(const std::string& producer, uint64_t slot);

  // --- plugin consumer (subscribe, unsubscribe, next, frame_get, frame_release) ---
  Status Subscribe(const std::string& subscriber, const std::string& camera);
  Status Unsubscribe(const std::string& subscriber, const std::string& camera);
  // The oldest queued frame of `camera` for `subscriber`, now held. kNotFound when none is
  // queued, kFailedPrecondition when not subscribed.
  Result<uint64_t> Next(const std::string& subscriber, const std::string& camera);
  // Fills *out up to out->size (>= 48). A queued frame is taken by it. kNotFound.
  Status Get(const std::string& subscriber, uint64_t frame_id, hrc_frame* out);
  // Returns whether the subscriber held it.
  bool Release(const std::string& subscriber, uint64_t frame_id);
  // Drops every subscription and held frame of `subscriber` (its instance is going away).
  void RemoveSubscriber(const std::string& subscriber);

  // --- host-internal subscriber (frame recording) ---
  // `camera` = "" for every camera, also those added later. Returns a handle.
  // kNotFound for an unknown camera (naming the known ones).
  Result<uint64_t> AddInternalSubscriber(const std::string& name, const std::string& camera,
                                         FrameCallback cb);
  void RemoveInternalSubscriber(uint64_t handle);

  // --- cameras ---
  // Fills *out up to out->size; camera_id/producer_id point into the service (valid while it
  // lives). kNotFound.
  Status Camera(const std::string& camera, hrc_camera_desc* out) const;
  // The id of camera `index` (host-owned C string), or nullptr past the last.
  const char* CameraAt(uint32_t index) const;
  std::vector<CameraInfo> Cameras() const;

  // --- for the core and the watchdog ---
  // Frames queued or held by any subscriber (plugins and internal). Lockstep: the core
  // advances virtual time only when this is 0.
  size_t Outstanding() const;
  // Subscribers (plugin ones) with frames queued since the last call, per camera, in
  // (subscriber, camera) order: for hrc.frames-sink/1 frames_ready. Clears the marks.
  std::vector<std::pair<std::string, std::string>> TakeReady();
  // Takes back every frame a plugin subscriber has had queued or held for longer than
  // `timeout` (by `now`), releasing it, and counts each as a "hang" drop.
  std::vector<FrameHang> Expire(std::chrono::steady_clock::time_point now,
                                std::chrono::milliseconds timeout);
  std::vector<FrameDrop> TakeDrops();
  // For daemon.status: {"ring_slots", "queue_depth", "mode", "cameras": [{id, producer,
  // width, height, streams, published, slots_in_use, ring_full, dropped (all drops of the
  // camera), drops: {subscriber: {reason: n}} (since the camera was added, also of
  // subscribers gone since), subscribers: [{name, internal, subscribed, taken, queued,
  // held, dropped: {reason: n}}] (those subscribed or holding now)}]}.
  nlohmann::json StatusJson() const;

 private:
  struct Impl;
  friend class FrameRef;
  void ReleaseInternal(uint64_t sub, uint64_t frame_id);
  const FrameOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hrc::host
