// daemon/frames/ring_recorder.h — frame recording as a host-internal subscriber of the frame
// rings (daemon/host/frames.h; docs/architecture.md, "Large data (camera frames)").
//
// RingRecorder subscribes a FrameRecorder (recorder.h) to the cameras the cell's
// `record_frames.cameras` names (every camera when empty) under the subscriber name
// "host.record". The ring hands it a FrameRef per published frame on the publishing thread;
// the callback only queues the reference (or drops it at once when `every` or the stop leave
// the frame out), and the recorder's own thread copies the frame into a record and then
// releases it. So in lockstep virtual time the clock waits until each frame is written (the
// ring's Outstanding() counts what the recorder holds), and the core thread never waits on
// the disk. Under --realtime the recorder holds at most `max_queued` frames: past that its
// oldest queued frame is released unrecorded and counted (`dropped` in the status), so a slow
// disk never starves the cameras' rings.
//
// A stop (the size cap, a store error) is queued as a StopNotice before the frame that
// caused it is released; the core takes the notices (TakeNotices) when it is about to advance
// virtual time — a point where Outstanding() is 0, so every notice of the frames before it is
// in — and logs each as a `frames_recording_stopped` record: at the same place in every run
// of one seed.
//
// Thread: every public method is [thread-safe].
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/frames/recorder.h"
#include "daemon/host/frames.h"
#include "hrc/status.hpp"

namespace hrc::frames {

inline constexpr char kRecorderSubscriber[] = "host.record";

class RingRecorder {
 public:
  // Subscribes to `svc`'s cameras (recorder->options().cameras; kNotFound naming the known
  // cameras when one is unknown, nothing subscribed then) and starts the recorder thread.
  // `svc` must outlive the RingRecorder.
  static Result<std::unique_ptr<RingRecorder>> Start(host::FrameService* svc,
                                                     std::unique_ptr<FrameRecorder> recorder,
                                                     bool realtime, size_t max_queued = 2);
  // Unsubscribes, records what is queued, and joins the thread.
  ~RingRecorder();
  RingRecorder(const RingRecorder&) = delete;
  RingRecorder& operator=(const RingRecorder&) = delete;

  // The stops since the last call (at most one per run).
  std::vector<StopNotice> TakeNotices();
  // Blocks until every frame handed over so far is written or dropped.
  void Drain();
  // A new run began (run.new).
  void BeginRun(uint64_t run);

  // The recorder's status plus "dropped" (realtime), "queued", "errors", "last_error" and
  // "cameras" (the filter, [] = all): daemon.status's `frames_recording`.
  nlohmann::json StatusJson() const;
  RecorderStatus status() const { return recorder_->status(); }

 private:
  RingRecorder(host::FrameService* svc, std::unique_ptr<FrameRecorder> recorder, bool realtime,
               size_t max_queued);
  void OnFrame(host::FrameRef ref);
  void Loop();

  host::FrameService* const svc_;
  const std::unique_ptr<FrameRecorder> recorder_;
  const bool realtime_;
  const size_t max_queued_;
  std::vector<uint64_t> handles_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::condition_variable idle_cv_;
  std::deque<host::FrameRef> queue_;  // mu_
  bool busy_ = false;                 // mu_: the thread is writing one
  bool stopping_ = false;             // mu_
  uint64_t dropped_ = 0;              // mu_
  uint64_t errors_ = 0;               // mu_: frames refused as malformed
  std::string last_error_;            // mu_
  std::vector<StopNotice> notices_;   // mu_
  std::thread thread_;
};

}  // namespace hrc::frames
