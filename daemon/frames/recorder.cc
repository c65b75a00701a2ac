// daemon/frames/recorder.cc — FrameRecorder (recorder.h; docs/log-format.md, "Frame
// segments").
#include "daemon/frames/recorder.h"

#include <algorithm>
#include <chrono>

#include "store/record.h"

namespace hrc::frames {
namespace {

int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

nlohmann::json StopNotice::ToJson() const {
  return {{"reason", reason},
          {"message", message},
          {"run", run},
          {"max_bytes", max_bytes},
          {"bytes", bytes},
          {"frames", frames},
          {"last_seq", last_seq},
          {"last_frame_id", last_frame_id},
          {"last_camera", last_camera},
          {"last_vtime", last_vtime},
          {"refused_frame_id", refused_frame_id},
          {"refused_camera", refused_camera},
          {"vtime", vtime}};
}

nlohmann::json RecorderStatus::ToJson() const {
  nlohmann::json j = {{"run", run},
                      {"recording", !stopped},
                      {"frames", frames},
                      {"skipped", skipped},
                      {"bytes", bytes},
                      {"max_bytes", max_bytes},
                      {"last_seq", last_seq},
                      {"last_frame_id", last_frame_id},
                      {"last_camera", last_camera},
                      {"last_vtime", last_vtime}};
  if (stopped) {
    j["stop_reason"] = stop_reason;
    j["stop_message"] = stop_message;
  }
  return j;
}

FrameRecorder::FrameRecorder(RecorderOptions o) : options_(std::move(o)) {}
FrameRecorder::~FrameRecorder() = default;

Result<std::unique_ptr<FrameRecorder>> FrameRecorder::Open(const RecorderOptions& options) {
  if (options.dir.empty()) return InvalidArgument("frame recorder: no directory");
  if (options.every < 1) return InvalidArgument("frame recorder: every must be >= 1");
  store::Options so;
  so.dir = options.dir;
  so.durability = store::Durability::kNone;  // recorder.h: frames are no evidence
  so.max_payload_bytes = kMaxFramePayload;
  so.segment_bytes = options.segment_bytes;
  so.fs = options.fs;
  auto s = store::Store::Open(so);
  if (!s.ok()) return s.status().Prefixed("opening the frames log " + options.dir);
  std::unique_ptr<FrameRecorder> r(new FrameRecorder(options));
  r->store_ = std::move(*s);
  r->st_.run = options.run;
  r->st_.max_bytes = options.max_bytes;
  // A restart in the same run carries on the run's count (and its stop) from the newest
  // record, so the cap bounds the run, not one process of it.
  const uint64_t last = r->store_->last_seq();
  if (last > 0) {
    auto rd = r->store_->ReadFrom(last);
    if (!rd.ok()) return rd.status().Prefixed("reading the frames log " + options.dir);
    store::Record rec;
    auto more = (*rd)->Next(&rec);
    if (!more.ok()) return more.status().Prefixed("reading the frames log " + options.dir);
    if (*more && rec.type == kFrameRecordType) {
      auto v = DecodeFrame(rec.payload, rec.seq);
      if (v.ok() && v->meta.run == options.run) {
        r->st_.bytes = v->meta.run_bytes;
        r->st_.last_seq = rec.seq;
        r->st_.last_frame_id = v->meta.frame_id;
        r->st_.last_camera = v->meta.camera_id;
        r->st_.last_vtime = v->meta.vtime;
      }
    } else if (*more && rec.type == kFramesStoppedRecordType) {
      nlohmann::json j = nlohmann::json::parse(rec.payload, nullptr, false);
      if (j.is_object() && j.value("run", uint64_t{0}) == options.run) {
        r->st_.stopped = true;
        r->st_.bytes = j.value("bytes", uint64_t{0});
        r->st_.stop_reason = j.value("reason", "");
        r->st_.stop_message = j.value("message", "") + " (before a restart)";
        r->st_.last_seq = j.value("last_seq", uint64_t{0});
        r->st_.last_frame_id = j.value("last_frame_id", uint64_t{0});
        r->st_.last_camera = j.value("last_camera", "");
        r->st_.last_vtime = j.value("last_vtime", int64_t{0});
      }
    }
  }
  return r;
}

bool FrameRecorder::WantsCamera(const std::string& camera) const {
  return options_.cameras.empty() || std::find(options_.cameras.begin(), options_.cameras.end(),
                                               camera) != options_.cameras.end();
}

bool FrameRecorder::Wants(const std::string& camera, uint64_t camera_frame) const {
  if (!WantsCamera(camera)) return false;
  if (camera_frame > 0 && (camera_frame - 1) % options_.every != 0) return false;
  std::lock_guard<std::mutex> l(mu_);
  return !st_.stopped;
}

void FrameRecorder::BeginRun(uint64_t run) {
  std::lock_guard<std::mutex> l(mu_);
  if (run == st_.run) return;
  RecorderStatus fresh;
  fresh.run = run;
  fresh.max_bytes = options_.max_bytes;
  st_ = fresh;
}

RecorderStatus FrameRecorder::status() const {
  std::lock_guard<std::mutex> l(mu_);
  return st_;
}

StopNotice FrameRecorder::Stop(std::string reason, std::string message, const FrameMeta& refused) {
  StopNotice n;
  {
    std::lock_guard<std::mutex> l(mu_);
    st_.stopped = true;
    st_.stop_reason = reason;
    st_.stop_message = message;
    n.run = st_.run;
    n.bytes = st_.bytes;
    n.frames = st_.frames;
    n.last_seq = st_.last_seq;
    n.last_frame_id = st_.last_frame_id;
    n.last_camera = st_.last_camera;
    n.last_vtime = st_.last_vtime;
  }
  n.reason = std::move(reason);
  n.message = std::move(message);
  n.max_bytes = options_.max_bytes;
  n.refused_frame_id = refused.frame_id;
  n.refused_camera = refused.camera_id;
  n.vtime = refused.vtime;
  if (store_->health().state == store::HealthState::kOk) {
    // So that a restart in this run stays stopped. Best effort: the notice in the main log
    // is what tells the operator.
    const std::string payload = n.ToJson().dump();
    store::Event e{kFramesStoppedRecordType, kFrameSchema, WallNs(), payload};
    (void)store_->Append({&e, 1});
  }
  return n;
}

Result<RecordOutcome> FrameRecorder::Record(FrameMeta meta, const FramePixels& px) {
  RecordOutcome out;
  if (!Wants(meta.camera_id, meta.camera_frame)) {
    std::lock_guard<std::mutex> l(mu_);
    ++st_.skipped;
    return out;
  }
  HRC_RETURN_IF_ERROR(CheckMeta(meta).Prefixed("frame " + std::to_string(meta.frame_id)));
  if ((meta.has_rgb && px.rgb == nullptr) || (meta.has_depth && px.depth == nullptr) ||
      (meta.has_rgb && px.rgb_stride < meta.rgb_stride()) ||
      (meta.has_depth && px.depth_stride < meta.depth_stride())) {
    return InvalidArgument("frame " + std::to_string(meta.frame_id) +
                           ": a stream's pixels are missing or its stride is below its row");
  }
  const uint64_t size = store::RecordSize(meta.payload_bytes());
  uint64_t bytes_before = 0, last_seq = 0;
  {
    std::lock_guard<std::mutex> l(mu_);
    bytes_before = st_.bytes;
    last_seq = st_.last_seq;
    meta.run = st_.run;
  }
  if (bytes_before + size > options_.max_bytes) {
    out.kind = RecordOutcome::kStopped;
    out.notice = Stop(
        "max_bytes",
        "frame recording stopped at its size cap (record_frames.max_bytes " +
            std::to_string(options_.max_bytes) + "): " + std::to_string(bytes_before) +
            " bytes of frames kept in this run, " + "the last at frames seq " +
            std::to_string(last_seq) + "; frame " + std::to_string(meta.frame_id) + " of camera " +
            meta.camera_id + " (" + std::to_string(size) + " bytes) and later ones not recorded",
        meta);
    return out;
  }
  meta.run_bytes = bytes_before + size;
  EncodeFrame(meta, px, &buf_);
  store::Event e{kFrameRecordType, kFrameSchema, WallNs(), buf_};
  auto seq = store_->Append({&e, 1});
  if (!seq.ok()) {
    out.kind = RecordOutcome::kStopped;
    out.notice = Stop("store_error",
                      "frame recording stopped: the frames log " + options_.dir +
                          " refused frame " + std::to_string(meta.frame_id) + " of camera " +
                          meta.camera_id + ": " + seq.status().ToString(),
                      meta);
    return out;
  }
  std::lock_guard<std::mutex> l(mu_);
  st_.bytes = meta.run_bytes;
  ++st_.frames;
  st_.last_seq = *seq;
  st_.last_frame_id = meta.frame_id;
  st_.last_camera = meta.camera_id;
  st_.last_vtime = meta.vtime;
  out.kind = RecordOutcome::kRecorded;
  out.seq = *seq;
  return out;
}

}  // namespace hrc::frames
