// daemon/frames/frames_log.cc — FramesLog (frames_log.h): index and read a frames log with
// the store's framing checks (docs/log-format.md, "Record" and "Frame segments").
#include "daemon/frames/frames_log.h"

#include <algorithm>
#include <map>

#include "daemon/frames/recorder.h"
#include "store/record.h"
#include "store/segment.h"

namespace hrc::frames {
namespace {

std::string TypeHex(uint16_t t) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%04x", t);
  return buf;
}

}  // namespace

Result<FramesLog> FramesLog::Open(const std::string& dir, store::FileSystem* fs) {
  FramesLog log;
  log.dir_ = dir;
  log.fs_ = fs != nullptr ? fs : store::FileSystem::Posix();
  auto names = log.fs_->List(dir + "/wal");
  std::map<uint64_t, std::string> segments;
  if (names.ok()) {
    for (const auto& n : *names) {
      if (auto first = store::ParseSegmentName(n)) segments[*first] = n;
    }
  }
  if (segments.empty()) {
    return NotFound(dir +
                    ": no frames log here (no wal/*.seg): record_frames: is off in this "
                    "run's cell, or no frame was recorded yet");
  }
  store::ReadBuffer buf;
  store::LogId log_id;
  uint64_t expect = 0;  // the seq the next segment should start at (0: the first segment)
  for (auto seg = segments.begin(); seg != segments.end(); ++seg) {
    const uint64_t first = seg->first;
    const std::string& name = seg->second;
    const auto after = std::next(seg);
    const bool last = after == segments.end();
    // A damaged spot hides the rest of its segment: up to the next segment's first seq.
    const uint64_t until = last ? 0 : after->first;
    const size_t damage_before = log.damage_.size();
    const std::string file = "wal/" + name;
    if (Status s = buf.ReadWholeFile(log.fs_, dir + "/" + file); !s.ok()) {
      log.damage_.push_back({file, 0, first, "cannot read: " + s.message(), false, until});
      continue;
    }
    store::SegmentHeader h;
    if (Status s = store::DecodeSegmentHeader(buf.bytes(), file, &h); !s.ok()) {
      log.damage_.push_back({file, 0, first, s.message(), false, until});
      continue;
    }
    if (expect == 0) {
      log_id = h.log_id;
    } else if (!(h.log_id == log_id)) {
      log.damage_.push_back({file, 16, h.first_seq,
                             "log id " + h.log_id.Hex() + " differs from the first segment's " +
                                 log_id.Hex() + " (a segment of another log)",
                             false, until});
      continue;
    } else if (h.first_seq != expect) {
      log.damage_.push_back({file, 32, expect,
                             "expected first seq " + std::to_string(expect) + ", found " +
                                 std::to_string(h.first_seq) +
                                 " (a segment is missing or the seqs have a gap)",
                             false});
    }
    uint32_t chain = h.prev_chain;
    auto on_record = [&](const store::RecordHeader& rh, std::string_view payload, uint64_t off) {
      ++log.records_;
      const uint32_t before = chain;
      chain = rh.chain_crc;
      if (rh.type == kFrameRecordType) {
        auto v = DecodeFrame(payload, rh.seq);
        if (!v.ok()) {
          log.damage_.push_back({file, off, rh.seq, v.status().message(), false});
          return;
        }
        const bool hash_ok = ContentHashPacked(v->rgb, v->depth) == v->meta.content_hash;
        log.frames_.push_back(
            {rh.seq, std::move(v->meta), payload.size(), hash_ok, file, off, before});
      } else if (rh.type == kFramesStoppedRecordType) {
        log.stops_.emplace_back(payload);
      } else {
        log.damage_.push_back({file, off, rh.seq,
                               "record type " + TypeHex(rh.type) +
                                   " is not a frames-log type (0x0401 frame, 0x0402 "
                                   "frames_stopped): is this the main log's directory?",
                               false});
      }
    };
    store::SegmentScan s = store::ScanSegment(buf.bytes(), h, kMaxFramePayload, last, on_record);
    if (s.damaged) {
      log.damage_.push_back({file, s.damage_offset, s.last_seq + 1,
                             s.damage + (s.corrupt ? " (" + s.why_corrupt + ")" : ""), !s.corrupt});
    }
    expect = s.last_seq + 1;
    for (size_t i = damage_before; i < log.damage_.size(); ++i) log.damage_[i].until = until;
  }
  std::sort(log.frames_.begin(), log.frames_.end(),
            [](const FrameEntry& a, const FrameEntry& b) { return a.seq < b.seq; });
  return log;
}

std::string FramesLog::SeqRanges() const {
  if (frames_.empty()) return "none";
  std::string out;
  size_t i = 0;
  while (i < frames_.size()) {
    size_t j = i;
    while (j + 1 < frames_.size() && frames_[j + 1].seq == frames_[j].seq + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(frames_[i].seq);
    if (j > i) out += "\u2013" + std::to_string(frames_[j].seq);
    i = j + 1;
  }
  return (frames_.size() == 1 ? "seq " : "seqs ") + out;
}

const FramesDamage* FramesLog::DamageAt(uint64_t seq) const {
  for (const auto& d : damage_) {
    if (seq == d.seq || (seq > d.seq && (d.until == 0 || seq < d.until))) return &d;
  }
  return nullptr;
}

Result<RecordedFrame> FramesLog::Read(uint64_t seq) {
  auto it = std::lower_bound(frames_.begin(), frames_.end(), seq,
                             [](const FrameEntry& e, uint64_t s) { return e.seq < s; });
  if (it == frames_.end() || it->seq != seq) {
    if (const FramesDamage* d = DamageAt(seq); d != nullptr) {
      // A torn tail is the end of the newest segment: a crash's, or a record hrcd is
      // writing right now. Either way there is no whole frame there to show.
      return DataLoss("seq " + std::to_string(seq) + " is damaged" +
                      (d->torn_tail ? " (a torn tail: cut at hrcd's next start, or still being "
                                      "written)"
                                    : "") +
                      ": " + dir_ + "/" + d->file + " offset " + std::to_string(d->offset) + ": " +
                      d->what + "; frames readable: " + SeqRanges());
    }
    return NotFound("no frame record at seq " + std::to_string(seq) + "; frames are " +
                    SeqRanges());
  }
  const FrameEntry& e = *it;
  auto f = fs_->Open(dir_ + "/" + e.file, store::OpenMode::kRead);
  if (!f.ok()) return f.status().Prefixed("seq " + std::to_string(seq));
  const uint64_t size = store::RecordSize(e.payload_bytes);
  std::string bytes(size, '\0');
  auto got = (*f)->PRead(e.offset, bytes.data(), size);
  if (!got.ok()) return got.status().Prefixed("seq " + std::to_string(seq));
  const std::string where = "seq " + std::to_string(seq) + " (" + dir_ + "/" + e.file + " offset " +
                            std::to_string(e.offset) + ")";
  if (*got != size) return DataLoss(where + ": the file ends inside the record");
  // The file may have changed since Open (a repair, a live writer cannot touch it): check
  // the framing again.
  std::span<const uint8_t> span(reinterpret_cast<const uint8_t*>(bytes.data()), size);
  store::RecordHeader rh;
  store::DecodeError de = store::DecodeHeader(span, kMaxFramePayload, &rh);
  if (de == store::DecodeError::kOk && (rh.seq != seq || rh.payload_len != e.payload_bytes)) {
    return DataLoss(where + ": the record there is no longer seq " + std::to_string(seq));
  }
  if (de == store::DecodeError::kOk) de = store::CheckBody(span, rh, e.prev_chain);
  if (de != store::DecodeError::kOk) {
    return DataLoss(where + ": " + std::string(store::DecodeErrorName(de)));
  }
  RecordedFrame out;
  out.seq = seq;
  out.payload.assign(store::PayloadOf(span, rh));
  auto v = DecodeFrame(out.payload, seq);
  if (!v.ok()) return v.status();
  out.view = std::move(*v);
  HRC_RETURN_IF_ERROR(CheckHash(out.view, seq));
  return out;
}

Result<RecordedFrame> FramesLog::ReadFrameId(uint64_t frame_id, std::optional<uint64_t> run) {
  for (auto it = frames_.rbegin(); it != frames_.rend(); ++it) {
    if (it->meta.frame_id == frame_id && (!run || it->meta.run == *run)) return Read(it->seq);
  }
  // Frame ids are ((camera index + 1) << 48) | camera frame (api/include/hrc/plugin.h):
  // name each camera's range.
  std::map<std::string, std::pair<uint64_t, uint64_t>> by_camera;
  for (const auto& e : frames_) {
    auto [it, fresh] = by_camera.try_emplace(e.meta.camera_id, e.meta.frame_id, e.meta.frame_id);
    if (!fresh) {
      it->second.first = std::min(it->second.first, e.meta.frame_id);
      it->second.second = std::max(it->second.second, e.meta.frame_id);
    }
  }
  std::string ids;
  for (const auto& [cam, r] : by_camera) {
    ids += (ids.empty() ? "; recorded: camera " : ", camera ") + cam + " ids " +
           std::to_string(r.first) + "\u2013" + std::to_string(r.second);
  }
  return NotFound("no recorded frame has id " + std::to_string(frame_id) +
                  (run ? " in run " + std::to_string(*run) : "") + ids);
}

}  // namespace hrc::frames
