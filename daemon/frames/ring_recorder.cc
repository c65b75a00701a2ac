// daemon/frames/ring_recorder.cc — RingRecorder (ring_recorder.h).
#include "daemon/frames/ring_recorder.h"

#include <algorithm>

namespace hrc::frames {

RingRecorder::RingRecorder(host::FrameService* svc, std::unique_ptr<FrameRecorder> recorder,
                           bool realtime, size_t max_queued)
    : svc_(svc),
      recorder_(std::move(recorder)),
      realtime_(realtime),
      max_queued_(std::max<size_t>(1, max_queued)) {}

Result<std::unique_ptr<RingRecorder>> RingRecorder::Start(host::FrameService* svc,
                                                          std::unique_ptr<FrameRecorder> recorder,
                                                          bool realtime, size_t max_queued) {
  if (svc == nullptr || recorder == nullptr) return InvalidArgument("RingRecorder: null argument");
  std::unique_ptr<RingRecorder> r(new RingRecorder(svc, std::move(recorder), realtime, max_queued));
  std::vector<std::string> cameras = r->recorder_->options().cameras;
  if (cameras.empty()) cameras.push_back("");  // every camera, also those added later
  auto cb = [p = r.get()](host::FrameRef ref) { p->OnFrame(std::move(ref)); };
  for (const auto& cam : cameras) {
    auto h = svc->AddInternalSubscriber(kRecorderSubscriber, cam, cb);
    if (!h.ok()) {
      for (uint64_t done : r->handles_) svc->RemoveInternalSubscriber(done);
      return h.status().Prefixed("record_frames.cameras");
    }
    r->handles_.push_back(*h);
  }
  r->thread_ = std::thread([p = r.get()] { p->Loop(); });
  return r;
}

RingRecorder::~RingRecorder() {
  for (uint64_t h : handles_) svc_->RemoveInternalSubscriber(h);
  {
    std::lock_guard<std::mutex> l(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void RingRecorder::OnFrame(host::FrameRef ref) {
  const hrc_frame& f = ref.frame();
  if (!recorder_->Wants(f.camera_id != nullptr ? f.camera_id : "", f.camera_frame)) {
    return;  // `every:` or the stop leave it out: released at once (ref's destructor)
  }
  host::FrameRef drop;  // released after the lock is let go
  {
    std::lock_guard<std::mutex> l(mu_);
    if (stopping_) return;
    queue_.push_back(std::move(ref));
    if (realtime_ && queue_.size() > max_queued_) {
      drop = std::move(queue_.front());
      queue_.pop_front();
      ++dropped_;
    }
  }
  cv_.notify_one();
}

void RingRecorder::Loop() {
  for (;;) {
    host::FrameRef ref;
    {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait(l, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything queued is written
      ref = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    const hrc_frame& f = ref.frame();
    FrameMeta m;
    m.camera_id = f.camera_id != nullptr ? f.camera_id : "";
    m.frame_id = f.frame_id;
    m.camera_frame = f.camera_frame;
    m.vtime = f.vtime;
    m.content_hash = f.content_hash;
    m.width = f.width;
    m.height = f.height;
    m.has_rgb = f.rgb != nullptr;
    m.has_depth = f.depth != nullptr;
    m.fx = f.fx;
    m.fy = f.fy;
    m.cx = f.cx;
    m.cy = f.cy;
    std::copy(std::begin(f.distortion), std::end(f.distortion), m.distortion.begin());
    std::copy(std::begin(f.pose), std::end(f.pose), m.pose.begin());
    FramePixels px{f.rgb, f.rgb_stride, f.depth, f.depth_stride};
    auto out = recorder_->Record(std::move(m), px);
    {
      std::lock_guard<std::mutex> l(mu_);
      if (!out.ok()) {
        ++errors_;
        last_error_ = out.status().ToString();
      } else if (out->notice) {
        notices_.push_back(std::move(*out->notice));  // before the frame is released
      }
    }
    ref.Reset();  // written (copied into the record): the clock may pass it now
    {
      std::lock_guard<std::mutex> l(mu_);
      busy_ = false;
    }
    idle_cv_.notify_all();
  }
}

void RingRecorder::Drain() {
  std::unique_lock<std::mutex> l(mu_);
  idle_cv_.wait(l, [&] { return queue_.empty() && !busy_; });
}

std::vector<StopNotice> RingRecorder::TakeNotices() {
  std::lock_guard<std::mutex> l(mu_);
  std::vector<StopNotice> out;
  out.swap(notices_);
  return out;
}

void RingRecorder::BeginRun(uint64_t run) { recorder_->BeginRun(run); }

nlohmann::json RingRecorder::StatusJson() const {
  nlohmann::json j = recorder_->status().ToJson();
  std::lock_guard<std::mutex> l(mu_);
  j["dropped"] = dropped_;
  j["queued"] = queue_.size() + (busy_ ? 1 : 0);
  j["errors"] = errors_;
  if (!last_error_.empty()) j["last_error"] = last_error_;
  j["cameras"] = recorder_->options().cameras;
  j["every"] = recorder_->options().every;
  j["mode"] = realtime_ ? "realtime" : "lockstep";
  return j;
}

}  // namespace hrc::frames
