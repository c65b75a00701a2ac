// daemon/host/plugin_host_frames.cc — the host side of hrc.frames/1: the hrc_host_frames
// table each instance gets (its ctx is the instance), hrc_host.frame_get / frame_release,
// frames_ready for hrc.frames-sink/1 and the notice of frame drops. The rings themselves are
// FrameService (daemon/host/frames.h). Contracts: hrc/plugin.h; docs/plugins.md, "Frames".
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "daemon/host/plugin_host.h"
#include "daemon/host/plugin_host_internal.h"

namespace hrc::host {

const hrc_host_frames PluginHost::Impl::kFramesExt = {sizeof(hrc_host_frames),
                                                      &SvcAddCamera,
                                                      &SvcSubscribers,
                                                      &SvcAcquire,
                                                      &SvcPublish,
                                                      &SvcAbandon,
                                                      &SvcSubscribe,
                                                      &SvcUnsubscribe,
                                                      &SvcNext,
                                                      &SvcFrameGet,
                                                      &SvcFrameRelease,
                                                      &SvcCamera,
                                                      &SvcCameraAt};

hrc_status PluginHost::Impl::FramesError(const Loaded& p, const Status& s) {
  Emit(Notice{NoticeKind::kLog,
              p.info.id,
              std::nullopt,
              "hrc.frames/1: " + s.message(),
              {{"level", HRC_LOG_WARN}}});
  return ToHrcStatus(s);
}

hrc_status PluginHost::Impl::SvcAddCamera(void* ctx, const hrc_camera_desc* desc) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  if (desc == nullptr) return HRC_E_INVALID_ARGUMENT;
  Status s = p->impl->frames_.AddCamera(p->info.id, *desc);
  return s.ok() ? HRC_OK : p->impl->FramesError(*p, s);
}

uint32_t PluginHost::Impl::SvcSubscribers(void* ctx, const char* camera) {
  auto* p = static_cast<Loaded*>(ctx);
  if (camera == nullptr) return 0;
  return p->impl->frames_.Subscribers(camera);
}

hrc_status PluginHost::Impl::SvcAcquire(void* ctx, const char* camera, hrc_frame_buffer* out) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  if (camera == nullptr || out == nullptr || out->size < sizeof(size_t)) {
    return HRC_E_INVALID_ARGUMENT;
  }
  auto b = p->impl->frames_.Acquire(p->info.id, camera);
  if (!b.ok()) {
    // A full ring is counted and recorded as a drop; do not log every lost frame.
    if (b.status().code() == Code::kResourceExhausted) return HRC_E_UNAVAILABLE;
    return p->impl->FramesError(*p, b.status());
  }
  const size_t keep = out->size;
  std::memcpy(out, &*b, std::min(keep, sizeof(hrc_frame_buffer)));
  out->size = keep;
  return HRC_OK;
}

hrc_status PluginHost::Impl::SvcPublish(void* ctx, uint64_t slot, hrc_vtime vtime,
                                        const double* pose, uint64_t* frame_id) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  auto id = p->impl->frames_.Publish(p->info.id, slot, vtime, pose);
  if (!id.ok()) return p->impl->FramesError(*p, id.status());
  if (frame_id != nullptr) *frame_id = *id;
  return HRC_OK;
}

hrc_status PluginHost::Impl::SvcAbandon(void* ctx, uint64_t slot) {
  auto* p = static_cast<Loaded*>(ctx);
  Status s = p->impl->frames_.Abandon(p->info.id, slot);
  return s.ok() ? HRC_OK : p->impl->FramesError(*p, s);
}

hrc_status PluginHost::Impl::SvcSubscribe(void* ctx, const char* camera) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  if (camera == nullptr) return HRC_E_INVALID_ARGUMENT;
  Status s = p->impl->frames_.Subscribe(p->info.id, camera);
  return s.ok() ? HRC_OK : p->impl->FramesError(*p, s);
}

hrc_status PluginHost::Impl::SvcUnsubscribe(void* ctx, const char* camera) {
  auto* p = static_cast<Loaded*>(ctx);
  if (camera == nullptr) return HRC_E_INVALID_ARGUMENT;
  Status s = p->impl->frames_.Unsubscribe(p->info.id, camera);
  return s.ok() ? HRC_OK : ToHrcStatus(s);
}

hrc_status PluginHost::Impl::SvcNext(void* ctx, const char* camera, uint64_t* frame_id) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  if (camera == nullptr || frame_id == nullptr) return HRC_E_INVALID_ARGUMENT;
  auto id = p->impl->frames_.Next(p->info.id, camera);
  if (!id.ok()) return ToHrcStatus(id.status());  // none queued: the common answer
  *frame_id = *id;
  return HRC_OK;
}

hrc_status PluginHost::Impl::SvcFrameGet(void* ctx, uint64_t frame_id, hrc_frame* out) {
  auto* p = static_cast<Loaded*>(ctx);
  if (p->impl->closed_) return HRC_E_UNAVAILABLE;
  Status s = p->impl->frames_.Get(p->info.id, frame_id, out);
  if (s.code() == Code::kInvalidArgument) return p->impl->FramesError(*p, s);
  return ToHrcStatus(s);
}

void PluginHost::Impl::SvcFrameRelease(void* ctx, uint64_t frame_id) {
  auto* p = static_cast<Loaded*>(ctx);
  (void)p->impl->frames_.Release(p->info.id, frame_id);
}

hrc_status PluginHost::Impl::SvcCamera(void* ctx, const char* camera, hrc_camera_desc* out) {
  auto* p = static_cast<Loaded*>(ctx);
  if (camera == nullptr) return HRC_E_INVALID_ARGUMENT;
  return ToHrcStatus(p->impl->frames_.Camera(camera, out));
}

const char* PluginHost::Impl::SvcCameraAt(void* ctx, uint32_t index) {
  return static_cast<Loaded*>(ctx)->impl->frames_.CameraAt(index);
}

size_t PluginHost::Impl::NotifyFrames() {
  size_t calls = 0;
  for (const auto& [sub, camera] : frames_.TakeReady()) {
    for (const auto& p : plugins_) {
      if (p->info.id != sub || p->frames_sink == nullptr || p->inst == nullptr) continue;
      p->frames_sink->frames_ready(p->inst, camera.c_str());
      ++calls;
    }
  }
  return calls;
}

uint64_t PluginHost::Impl::FlushFrameDrops() {
  std::vector<FrameDrop> drops = frames_.TakeDrops();
  if (drops.empty()) return 0;
  uint64_t n = 0;
  nlohmann::json list = nlohmann::json::array();
  std::string what;
  for (const FrameDrop& d : drops) {
    n += d.count;
    list.push_back({{"camera", d.camera},
                    {"subscriber", d.subscriber},
                    {"reason", d.reason},
                    {"count", d.count},
                    {"last_frame_id", d.last_frame_id}});
    what += (what.empty() ? "" : "; ") + d.subscriber + " lost " + std::to_string(d.count) +
            " of camera '" + d.camera + "' (" + d.reason + ")";
  }
  Emit(Notice{NoticeKind::kFramesDropped,
              "host",
              std::nullopt,
              std::to_string(n) + " camera frame(s) dropped: " + what,
              {{"drops", list}}});
  return n;
}

}  // namespace hrc::host
