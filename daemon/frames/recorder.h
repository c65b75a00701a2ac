// daemon/frames/recorder.h — frame recording into DATA_DIR/frames (the cell's
// `record_frames:`; docs/log-format.md, "Frame segments"; docs/architecture.md, "Large data
// (camera frames)").
//
// The recorder writes each frame it is given as one `frame` record (frame_record.h) into a
// store log of its own in DATA_DIR/frames: segments framed and checksummed like the main
// log, so `hrcctl log verify DATA_DIR/frames` checks them and a torn tail is cut at the next
// open. Durability kNone: a frame is never the evidence of anything (the main log is), so the
// recorder does not pay an fdatasync per frame; the store still syncs at every segment roll
// (64 MiB, about 43 frames of 640x480 RGB-D) and at close, so a power failure loses at most
// the newest segment's frames.
//
// Size cap: `max_bytes` bounds the log bytes of this run's frame records (48 + align8(payload)
// each). The frame that would pass it is not written; recording stops for the rest of the run
// and Record returns the StopNotice once (the daemon logs it in the main log and in
// daemon.status). A `frames_stopped` marker record goes into the frames log too, so that a
// daemon restarted in the same run stays stopped. A new run starts counting from zero.
// A store error (disk full, I/O) stops recording the same way, with the error as reason:
// never silently, and never the daemon.
//
// Thread: Record/BeginRun from one thread at a time; status() and Wants() [thread-safe].
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/frames/frame_record.h"
#include "hrc/status.hpp"
#include "store/store.h"

namespace hrc::frames {

struct RecorderOptions {
  std::string dir;                   // DATA_DIR/frames. Required
  std::vector<std::string> cameras;  // record only these; empty = every camera
  uint64_t every = 1;                // record camera frames 1, 1+every, 1+2*every, ...
  uint64_t max_bytes = 1ull << 30;   // the run's cap in log bytes (see above)
  uint64_t run = 1;                  // the main log's run the first frames belong to
  uint64_t segment_bytes = 64ull << 20;
  store::FileSystem* fs = nullptr;  // tests; nullptr = POSIX
};

// The frames log's max_payload_bytes: the largest frame CheckMeta admits (16384x16384
// rgb8 + depth16 and the header, 1.25 GiB). A 640x480 RGB-D frame is 1,536,384 bytes.
inline constexpr uint32_t kMaxFramePayload =
    static_cast<uint32_t>(kFrameHeaderBytes + uint64_t{kMaxFrameSide} * kMaxFrameSide * 5);

// Why and where recording stopped; Record returns it once, the daemon logs it.
struct StopNotice {
  std::string reason;   // "max_bytes" | "store_error"
  std::string message;  // for people: what was reached and what was kept
  uint64_t run = 0;
  uint64_t max_bytes = 0;
  uint64_t bytes = 0;   // this run's recorded frame bytes when it stopped
  uint64_t frames = 0;  // this run's recorded frames (this process)
  // The last frame recorded in this run (0 / "" when none), and the one refused.
  uint64_t last_seq = 0, last_frame_id = 0;
  std::string last_camera;
  int64_t last_vtime = 0;
  uint64_t refused_frame_id = 0;
  std::string refused_camera;
  int64_t vtime = 0;  // the refused frame's capture time
  nlohmann::json ToJson() const;
};

struct RecordOutcome {
  enum Kind { kRecorded, kSkipped, kStopped } kind = kSkipped;
  uint64_t seq = 0;                  // kRecorded: its seq in the frames log
  std::optional<StopNotice> notice;  // the first kStopped only
};

struct RecorderStatus {
  uint64_t run = 0;
  bool stopped = false;
  std::string stop_reason;  // "" while recording
  std::string stop_message;
  uint64_t frames = 0;   // recorded by this process in this run
  uint64_t skipped = 0;  // given but not recorded (`every`, after the stop)
  uint64_t bytes = 0;    // this run's frame bytes (also those before a restart)
  uint64_t max_bytes = 0;
  uint64_t last_seq = 0, last_frame_id = 0;
  std::string last_camera;
  int64_t last_vtime = 0;
  nlohmann::json ToJson() const;
};

class FrameRecorder {
 public:
  // Opens (or creates) the frames log in options.dir. If its newest record belongs to
  // options.run, the run's byte count (and a stop) carry on from it.
  static Result<std::unique_ptr<FrameRecorder>> Open(const RecorderOptions& options);
  ~FrameRecorder();
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  // Whether a frame of `camera` is one the filter takes (`cameras:`). [thread-safe]
  bool WantsCamera(const std::string& camera) const;
  // Whether frame number `camera_frame` of a wanted camera is recorded (`every:`), and
  // recording has not stopped. A caller may skip copying a frame this says no to.
  bool Wants(const std::string& camera, uint64_t camera_frame) const;

  // Records one frame (copied into the record before returning: the caller may release its
  // buffer then). `meta.run` and `meta.run_bytes` are set here. kSkipped for a frame the
  // filter or `every` leaves out, or after the stop; kStopped (with the notice, once) for the
  // frame that would pass the cap or meet a store error. kInvalidArgument for bad metadata
  // (nothing written; recording goes on).
  Result<RecordOutcome> Record(FrameMeta meta, const FramePixels& px);

  // A new run began (run.new): the cap counts from zero, a stop is lifted.
  void BeginRun(uint64_t run);

  RecorderStatus status() const;  // [thread-safe]
  const RecorderOptions& options() const { return options_; }

 private:
  explicit FrameRecorder(RecorderOptions o);
  StopNotice Stop(std::string reason, std::string message, const FrameMeta& refused);

  RecorderOptions options_;
  std::unique_ptr<store::Store> store_;
  std::string buf_;  // one record's payload, reused
  mutable std::mutex mu_;
  RecorderStatus st_;  // mu_
};

}  // namespace hrc::frames
