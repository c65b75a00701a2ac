// daemon/core/core_frames.cc — frame recording in the core (the cell's `record_frames:`;
// docs/log-format.md, "Frame segments"; docs/architecture.md, "Large data (camera frames)"):
// the recorder is started with the plugins, subscribes to the frame rings as "host.record"
// (daemon/frames/ring_recorder.h), and its stop is logged once as a `discard` record of kind
// `frames_recording_stopped`, taken at a point of the core loop where it is the same in
// every run of one seed.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "daemon/core/core_internal.h"

namespace hrc::core {

hrc::Status Core::Impl::StartFrameRecording() {
  const FrameRecordingConfig& rf = cfg.cell.record_frames;
  if (!rf.enabled || host == nullptr) return hrc::Status::Ok();
  frames::RecorderOptions o;
  o.dir = (std::filesystem::path(cfg.data_dir) / "frames").string();
  o.cameras = rf.cameras;
  o.every = rf.every;
  o.max_bytes = rf.max_bytes;
  o.run = run;  // a new run's BeginRun follows in NewRunRecords
  auto rec = frames::FrameRecorder::Open(o);
  if (!rec.ok()) return rec.status().Prefixed(cfg.cell.file + ": record_frames");
  auto rr = frames::RingRecorder::Start(&host->frames(), std::move(*rec), cfg.realtime);
  if (!rr.ok()) return rr.status().Prefixed(cfg.cell.file);
  recorder = std::move(*rr);
  spdlog::info("core: recording camera frames ({}) into {}, at most {} bytes this run",
               rf.cameras.empty() ? std::string("every camera") : nlohmann::json(rf.cameras).dump(),
               o.dir, rf.max_bytes);
  return hrc::Status::Ok();
}

bool Core::Impl::TakeFrameNotices(bool drain) {
  if (recorder == nullptr) return false;
  if (drain) recorder->Drain();
  std::vector<frames::StopNotice> notices = recorder->TakeNotices();
  for (const frames::StopNotice& n : notices) {
    spdlog::warn("core: {}", n.message);
    const int64_t now = self->now_.load();
    Item it;
    it.kind = Item::kNotice;
    it.input.source = frames::kRecorderSubscriber;
    it.input.vtime = now;
    it.notice = {{"kind", "frames_recording_stopped"},
                 {"plugin", frames::kRecorderSubscriber},
                 {"message", n.message},
                 {"detail", n.ToJson()},
                 {"vtime", now}};
    Enqueue(std::move(it), true);
  }
  return !notices.empty();
}

}  // namespace hrc::core
