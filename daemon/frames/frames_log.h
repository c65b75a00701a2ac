// daemon/frames/frames_log.h — reading a recorded frames log (DATA_DIR/frames; docs/log-format.md,
// "Frame segments") for `hrcctl frames` and for re-running perception on recorded frames.
//
// Open scans every segment once with the store's own framing checks (store/segment.h:
// header CRC, record header CRC, chain CRC, seqs) and indexes every frame record by seq and
// frame id, without taking the lock or changing anything, so it works beside a running hrcd.
// Unlike Store::Open it does not refuse a damaged log as a whole: the frames before and after
// a damaged spot stay readable, and the damage is reported (file, offset, the seq it hit),
// so that one bad frame is an error naming its seq, never a wrong picture or a lost session.
// Read() re-reads one record, checks its framing and chain CRC again, decodes it and checks
// its content hash.
//
// Thread: one thread at a time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon/frames/frame_record.h"
#include "hrc/status.hpp"
#include "store/file_system.h"

namespace hrc::frames {

struct FrameEntry {
  uint64_t seq = 0;
  FrameMeta meta;
  uint64_t payload_bytes = 0;
  bool hash_ok = false;  // the pixels hash to meta.content_hash (checked by Open's scan)
  // Where the record lies, for Read: its segment file, offset, and the chain CRC before it.
  std::string file;
  uint64_t offset = 0;
  uint32_t prev_chain = 0;
};

// A damaged spot: frames from `seq` on in that segment could not be read.
struct FramesDamage {
  std::string file;  // relative to the frames directory, e.g. "wal/0000...0001.seg"
  uint64_t offset = 0;
  uint64_t seq = 0;  // the seq expected there
  std::string what;
  bool torn_tail = false;  // the end of the newest segment (a crash or a write in progress)
  uint64_t until = 0;      // the seqs it hides: [seq, until); 0 = to the end of the log
};

// A frame read back: the record's payload and views into it.
struct RecordedFrame {
  uint64_t seq = 0;
  std::string payload;
  FrameView view;  // views into payload
};

class FramesLog {
 public:
  // `dir` is the frames directory (DATA_DIR/frames). kNotFound when it holds no frames log
  // ("... record_frames: is off for this cell, or no frame was recorded").
  static Result<FramesLog> Open(const std::string& dir, store::FileSystem* fs = nullptr);

  const std::string& dir() const { return dir_; }
  const std::vector<FrameEntry>& frames() const { return frames_; }  // in seq order
  const std::vector<FramesDamage>& damage() const { return damage_; }
  // Payloads of the recorder's `frames_stopped` marker records (recorder.h), in seq order.
  const std::vector<std::string>& stops() const { return stops_; }
  uint64_t records() const { return records_; }

  // The frame at frames-log seq `seq`, hash checked. kNotFound naming what exists ("no frame
  // record at seq 12; frames are seqs 1–340"), kDataLoss naming the seq when it is damaged.
  Result<RecordedFrame> Read(uint64_t seq);
  // The frame with this frame id (the newest such record when a restart re-used an id,
  // or the one of `run` when given).
  Result<RecordedFrame> ReadFrameId(uint64_t frame_id, std::optional<uint64_t> run = {});

  // "seqs 1–340" / "seqs 1–12, 14–340" (the frame records' seqs as ranges) / "none".
  std::string SeqRanges() const;

 private:
  const FramesDamage* DamageAt(uint64_t seq) const;
  std::string dir_;
  store::FileSystem* fs_ = nullptr;
  std::vector<FrameEntry> frames_;
  std::vector<FramesDamage> damage_;
  std::vector<std::string> stops_;
  uint64_t records_ = 0;
};

}  // namespace hrc::frames
