// daemon/host/frames.cc — the frame rings of hrc.frames/1 (daemon/host/frames.h;
// docs/plugins.md, "Frames").
#include "daemon/host/frames.h"

#define XXH_STATIC_LINKING_ONLY  // XXH3_state_t on the stack
#include <xxhash.h>
// libxxhash's run-time x86 dispatch (AVX2 where the CPU has it, else SSE2): about 2.3x
// faster on a 640x480 RGB-D frame here than the plain entry points (docs/performance.md).
// The hash value is the same whichever code path computes it.
#if defined(__x86_64__) || defined(__i386__)
#define XXH_DISPATCH_DISABLE_REPLACE
#include <xxh_x86dispatch.h>
#define HRC_XXH3_UPDATE XXH3_64bits_update_dispatch
#else
#define HRC_XXH3_UPDATE XXH3_64bits_update
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <tuple>

namespace hrc::host {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "depth16 is hashed as little-endian bytes (hrc_frame.content_hash)");

namespace {

using Clock = std::chrono::steady_clock;
constexpr uint32_t kMaxSide = 16384;
constexpr size_t kDescMinSize = offsetof(hrc_camera_desc, distortion) + sizeof(double) * 5;

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<uint8_t, FreeDeleter>;

Buffer AllocAligned(size_t bytes) {
  size_t rounded = (bytes + 63) / 64 * 64;
  void* p = std::aligned_alloc(64, rounded == 0 ? 64 : rounded);
  if (p != nullptr) std::memset(p, 0, rounded);
  return Buffer(static_cast<uint8_t*>(p));
}

bool ValidCameraId(const char* id) {
  if (id == nullptr) return false;
  size_t n = std::strlen(id);
  if (n == 0 || n > 64) return false;
  for (size_t i = 0; i < n; ++i) {
    char c = id[i];
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

constexpr double kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

uint32_t CameraIndexOf(uint64_t frame_id) { return static_cast<uint32_t>(frame_id >> 48) - 1; }

}  // namespace

hrc_status ToHrcStatus(const Status& s) {
  switch (s.code()) {
    case Code::kOk:
      return HRC_OK;
    case Code::kInvalidArgument:
      return HRC_E_INVALID_ARGUMENT;
    case Code::kNotFound:
      return HRC_E_NOT_FOUND;
    case Code::kAlreadyExists:
    case Code::kFailedPrecondition:
      return HRC_E_PERMISSION;
    case Code::kUnavailable:
    case Code::kResourceExhausted:
      return HRC_E_UNAVAILABLE;
    default:
      return HRC_E_INTERNAL;
  }
}

uint64_t FrameContentHash(const uint8_t* rgb, uint32_t rgb_stride, const uint16_t* depth,
                          uint32_t depth_stride, uint32_t width, uint32_t height) {
  XXH3_state_t st;
  XXH3_64bits_reset(&st);
  auto rows = [&](const uint8_t* base, uint32_t stride, size_t row_bytes) {
    if (base == nullptr) return;
    if (stride == row_bytes) {
      HRC_XXH3_UPDATE(&st, base, row_bytes * height);
      return;
    }
    for (uint32_t y = 0; y < height; ++y)
      HRC_XXH3_UPDATE(&st, base + size_t{stride} * y, row_bytes);
  };
  rows(rgb, rgb_stride, size_t{width} * 3);
  rows(reinterpret_cast<const uint8_t*>(depth), depth_stride, size_t{width} * 2);
  return XXH3_64bits_digest(&st);
}

struct FrameService::Impl {
  struct Entry {
    uint64_t frame_id;
    Clock::time_point since;
  };
  struct Sub {
    std::string name;
    bool internal = false;
    uint64_t handle = 0;  // internal registrations
    bool subscribed = true;
    std::deque<Entry> queued;
    std::vector<Entry> held;
    uint64_t taken = 0;
    std::map<std::string, uint64_t> dropped;  // by reason, totals
    bool ready = false;
    bool Idle() const { return queued.empty() && held.empty(); }
  };
  struct Slot {
    enum class State { kFree, kProducer, kPublishing, kPublished };
    State state = State::kFree;
    uint32_t refs = 0;
    Buffer rgb, depth;
    hrc_frame frame{};
  };
  struct Cam {
    CameraInfo info;
    std::vector<Slot> slots;
    uint64_t published = 0;
    hrc_vtime last_vtime = INT64_MIN;
    uint64_t ring_full = 0;
    // Every drop of this camera since it was added, by subscriber and reason (kept when
    // the subscriber goes): what daemon.status shows.
    std::map<std::string, std::map<std::string, uint64_t>> drops;
    std::vector<std::unique_ptr<Sub>> subs;  // in subscribe order
  };
  struct Internal {
    uint64_t handle;
    std::string name;
    std::string camera;  // "" = every camera
    FrameCallback cb;
    bool removed = false;
  };

  mutable std::mutex mu;
  std::vector<std::unique_ptr<Cam>> cams;  // by index
  std::map<uint64_t, Internal> internals;
  uint64_t next_handle = 1;
  std::map<std::tuple<uint32_t, std::string, std::string>, FrameDrop> pending_drops;

  Cam* Find(const std::string& id) const {
    for (const auto& c : cams)
      if (c->info.id == id) return c.get();
    return nullptr;
  }
  std::string Known() const {
    if (cams.empty()) return "no camera is declared (a producer declares one with add_camera)";
    std::string s = "known cameras:";
    for (size_t i = 0; i < cams.size(); ++i) s += (i ? ", " : " ") + cams[i]->info.id;
    return s;
  }
  Status UnknownCamera(const std::string& id) const {
    return NotFound("unknown camera '" + id + "'; " + Known());
  }
  Sub* FindSub(Cam& c, const std::string& name, bool internal, uint64_t handle = 0) {
    for (auto& s : c.subs) {
      if (s->internal != internal) continue;
      if (internal ? s->handle == handle : s->name == name) return s.get();
    }
    return nullptr;
  }
  void EraseIfDone(Cam& c, Sub* s) {
    if (s->subscribed || !s->Idle()) return;
    c.subs.erase(
        std::find_if(c.subs.begin(), c.subs.end(), [&](const auto& p) { return p.get() == s; }));
  }
  Slot* SlotOf(Cam& c, uint64_t frame_id) {
    for (auto& sl : c.slots)
      if (sl.state == Slot::State::kPublished && sl.frame.frame_id == frame_id) return &sl;
    return nullptr;
  }
  void Unref(Cam& c, uint64_t frame_id) {
    Slot* sl = SlotOf(c, frame_id);
    if (sl == nullptr || sl->refs == 0) return;
    if (--sl->refs == 0) sl->state = Slot::State::kFree;
  }
  void CountDrop(Cam& c, Sub* s, const std::string& who, const char* reason, uint64_t frame_id) {
    if (s != nullptr) ++s->dropped[reason];
    ++c.drops[who][reason];
    FrameDrop& d = pending_drops[{c.info.index, who, reason}];
    d.camera = c.info.id;
    d.subscriber = who;
    d.reason = reason;
    ++d.count;
    d.last_frame_id = std::max(d.last_frame_id, frame_id);
  }
  void AttachInternal(Cam& c, const Internal& in) {
    auto s = std::make_unique<Sub>();
    s->name = in.name;
    s->internal = true;
    s->handle = in.handle;
    c.subs.push_back(std::move(s));
  }
};

FrameRef& FrameRef::operator=(FrameRef&& o) noexcept {
  if (this != &o) {
    Reset();
    svc_ = o.svc_;
    sub_ = o.sub_;
    frame_id_ = o.frame_id_;
    frame_ = o.frame_;
    o.svc_ = nullptr;
    o.frame_ = nullptr;
  }
  return *this;
}

void FrameRef::Reset() {
  if (svc_ == nullptr) return;
  FrameService* s = svc_;
  svc_ = nullptr;
  frame_ = nullptr;
  s->ReleaseInternal(sub_, frame_id_);
}

namespace {
FrameOptions Clamped(FrameOptions o) {
  o.ring_slots = std::clamp<uint32_t>(o.ring_slots, 2, 64);
  o.queue_depth = std::clamp<uint32_t>(o.queue_depth, 1, o.ring_slots);
  return o;
}
}  // namespace

FrameService::FrameService(FrameOptions options)
    : options_(Clamped(options)), impl_(std::make_unique<Impl>()) {}
FrameService::~FrameService() = default;

Status FrameService::AddCamera(const std::string& producer, const hrc_camera_desc& d) {
  auto bad = [&](const std::string& what) {
    return InvalidArgument("add_camera from '" + producer + "': " + what);
  };
  if (d.size < kDescMinSize) {
    return bad("hrc_camera_desc.size is " + std::to_string(d.size) + ", at least " +
               std::to_string(kDescMinSize) + " (set size = sizeof(hrc_camera_desc))");
  }
  if (!ValidCameraId(d.camera_id)) {
    return bad("camera_id must be 1..64 characters of [A-Za-z0-9_.-]");
  }
  std::string id = d.camera_id;
  if (d.width == 0 || d.width > kMaxSide || d.height == 0 || d.height > kMaxSide) {
    return bad("camera '" + id + "': width and height must be 1.." + std::to_string(kMaxSide) +
               " (got " + std::to_string(d.width) + "x" + std::to_string(d.height) + ")");
  }
  uint32_t all = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH;
  if (d.streams == 0 || (d.streams & ~all) != 0) {
    return bad("camera '" + id +
               "': streams must be HRC_FRAME_STREAM_RGB, HRC_FRAME_STREAM_DEPTH or both (got " +
               std::to_string(d.streams) + ")");
  }
  if (!(std::isfinite(d.fx) && d.fx > 0 && std::isfinite(d.fy) && d.fy > 0)) {
    return bad("camera '" + id + "': fx and fy must be finite and > 0");
  }
  if (!std::isfinite(d.cx) || !std::isfinite(d.cy)) {
    return bad("camera '" + id + "': cx and cy must be finite");
  }
  for (double k : d.distortion) {
    if (!std::isfinite(k)) return bad("camera '" + id + "': distortion must be finite");
  }
  if (!std::isfinite(d.rate_hz) || d.rate_hz < 0) {
    return bad("camera '" + id + "': rate_hz must be finite and >= 0");
  }
  auto cam = std::make_unique<Impl::Cam>();
  CameraInfo& in = cam->info;
  in.id = id;
  in.producer = producer;
  in.width = d.width;
  in.height = d.height;
  in.streams = d.streams;
  in.rate_hz = d.rate_hz;
  in.fx = d.fx;
  in.fy = d.fy;
  in.cx = d.cx;
  in.cy = d.cy;
  std::copy(std::begin(d.distortion), std::end(d.distortion), in.distortion);
  in.rgb_stride = (d.streams & HRC_FRAME_STREAM_RGB) ? d.width * 3 : 0;
  in.depth_stride = (d.streams & HRC_FRAME_STREAM_DEPTH) ? d.width * 2 : 0;
  in.ring_slots = options_.ring_slots;
  // Allocate outside the lock: a ring of 640x480 RGB-D is 6 MB.
  cam->slots.resize(in.ring_slots);
  for (auto& sl : cam->slots) {
    if (in.rgb_stride) sl.rgb = AllocAligned(size_t{in.rgb_stride} * in.height);
    if (in.depth_stride) sl.depth = AllocAligned(size_t{in.depth_stride} * in.height);
    if ((in.rgb_stride && !sl.rgb) || (in.depth_stride && !sl.depth)) {
      return ResourceExhausted("add_camera from '" + producer + "': camera '" + id +
                               "': out of memory for its ring");
    }
  }
  std::lock_guard<std::mutex> l(impl_->mu);
  if (Impl::Cam* other = impl_->Find(id)) {
    return Status(Code::kAlreadyExists, "add_camera from '" + producer + "': camera '" + id +
                                            "' is already declared by '" + other->info.producer +
                                            "' (camera ids are unique)");
  }
  if (impl_->cams.size() >= 0xFFFE) return ResourceExhausted("too many cameras");
  in.index = static_cast<uint32_t>(impl_->cams.size());
  for (const auto& [h, reg] : impl_->internals) {
    if (reg.camera.empty() && !reg.removed) impl_->AttachInternal(*cam, reg);
  }
  impl_->cams.push_back(std::move(cam));
  return Status::Ok();
}

uint32_t FrameService::Subscribers(const std::string& camera) const {
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  if (c == nullptr) return 0;
  uint32_t n = 0;
  for (const auto& s : c->subs) n += s->subscribed ? 1 : 0;
  return n;
}

Result<hrc_frame_buffer> FrameService::Acquire(const std::string& producer,
                                               const std::string& camera) {
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  if (c == nullptr) return impl_->UnknownCamera(camera);
  if (c->info.producer != producer) {
    return FailedPrecondition("acquire from '" + producer + "': camera '" + camera +
                              "' belongs to '" + c->info.producer + "'");
  }
  using State = Impl::Slot::State;
  auto free_slot = [&]() -> int {
    for (size_t i = 0; i < c->slots.size(); ++i)
      if (c->slots[i].state == State::kFree) return static_cast<int>(i);
    return -1;
  };
  int si = free_slot();
  if (si < 0 && options_.realtime) {
    // Reclaim the oldest published frame nobody holds: every subscriber that has it queued
    // loses it (counted).
    Impl::Slot* oldest = nullptr;
    for (auto& sl : c->slots) {
      if (sl.state != State::kPublished) continue;
      bool held = false;
      for (const auto& s : c->subs)
        for (const auto& e : s->held) held |= e.frame_id == sl.frame.frame_id;
      if (held) continue;
      if (oldest == nullptr || sl.frame.camera_frame < oldest->frame.camera_frame) oldest = &sl;
    }
    if (oldest != nullptr) {
      uint64_t id = oldest->frame.frame_id;
      for (auto& s : c->subs) {
        auto it = std::find_if(s->queued.begin(), s->queued.end(),
                               [&](const Impl::Entry& e) { return e.frame_id == id; });
        if (it == s->queued.end()) continue;
        s->queued.erase(it);
        impl_->CountDrop(*c, s.get(), s->name, "ring_reclaimed", id);
        impl_->Unref(*c, id);
      }
      si = free_slot();
    }
  }
  if (si < 0) {
    ++c->ring_full;
    impl_->CountDrop(*c, nullptr, producer, "ring_full", 0);
    std::string holders;
    for (const auto& s : c->subs) {
      if (s->Idle()) continue;
      holders += (holders.empty() ? "" : ", ") + s->name + " (" + std::to_string(s->held.size()) +
                 " held, " + std::to_string(s->queued.size()) + " queued)";
    }
    return ResourceExhausted("camera '" + camera + "': all " + std::to_string(c->slots.size()) +
                             " ring slots are in use" + (holders.empty() ? "" : " by " + holders) +
                             "; the frame is lost");
  }
  Impl::Slot& sl = c->slots[static_cast<size_t>(si)];
  sl.state = State::kProducer;
  hrc_frame_buffer b{};
  b.size = sizeof b;
  b.slot = (uint64_t{c->info.index} + 1) << 32 | static_cast<uint32_t>(si);
  b.width = c->info.width;
  b.height = c->info.height;
  b.rgb = sl.rgb.get();
  b.depth = reinterpret_cast<uint16_t*>(sl.depth.get());
  b.rgb_stride = c->info.rgb_stride;
  b.depth_stride = c->info.depth_stride;
  return b;
}

Result<uint64_t> FrameService::Publish(const std::string& producer, uint64_t slot, hrc_vtime vtime,
                                       const double* pose) {
  using State = Impl::Slot::State;
  uint32_t ci = static_cast<uint32_t>(slot >> 32) - 1;
  uint32_t si = static_cast<uint32_t>(slot);
  Impl::Cam* c = nullptr;
  Impl::Slot* sl = nullptr;
  {
    std::lock_guard<std::mutex> l(impl_->mu);
    if ((slot >> 32) == 0 || ci >= impl_->cams.size() || si >= impl_->cams[ci]->slots.size() ||
        impl_->cams[ci]->info.producer != producer ||
        impl_->cams[ci]->slots[si].state != State::kProducer) {
      return NotFound("publish from '" + producer + "': slot " + std::to_string(slot) +
                      " is not a slot this instance acquired (publish or abandon each acquired "
                      "slot once)");
    }
    c = impl_->cams[ci].get();
    sl = &c->slots[si];
    if (vtime < c->last_vtime) {
      return InvalidArgument("publish from '" + producer + "': camera '" + c->info.id +
                             "': capture time " + std::to_string(vtime) +
                             " ns is before its previous frame's " + std::to_string(c->last_vtime) +
                             " ns");
    }
    if (pose != nullptr) {
      for (int i = 0; i < 16; ++i) {
        if (!std::isfinite(pose[i])) {
          return InvalidArgument("publish from '" + producer + "': camera '" + c->info.id +
                                 "': pose[" + std::to_string(i) + "] is not finite");
        }
      }
    }
    sl->state = State::kPublishing;  // the producer's still; nobody else touches it
  }
  // Hash outside the lock: the slot is the producer's until it is queued.
  const CameraInfo& in = c->info;
  uint64_t hash =
      FrameContentHash(sl->rgb.get(), in.rgb_stride, reinterpret_cast<uint16_t*>(sl->depth.get()),
                       in.depth_stride, in.width, in.height);

  std::vector<std::pair<FrameCallback, FrameRef>> calls;
  uint64_t id = 0;
  {
    std::lock_guard<std::mutex> l(impl_->mu);
    uint64_t n = ++c->published;
    id = (uint64_t{in.index} + 1) << 48 | n;
    hrc_frame& f = sl->frame;
    f = hrc_frame{};
    f.size = sizeof f;
    f.frame_id = id;
    f.vtime = vtime;
    f.width = in.width;
    f.height = in.height;
    f.rgb = sl->rgb.get();
    f.depth = reinterpret_cast<const uint16_t*>(sl->depth.get());
    f.camera_id = in.id.c_str();
    f.rgb_stride = in.rgb_stride;
    f.depth_stride = in.depth_stride;
    f.fx = in.fx;
    f.fy = in.fy;
    f.cx = in.cx;
    f.cy = in.cy;
    std::copy(std::begin(in.distortion), std::end(in.distortion), f.distortion);
    std::copy(pose ? pose : kIdentity, (pose ? pose : kIdentity) + 16, f.pose);
    f.content_hash = hash;
    f.camera_frame = n;
    c->last_vtime = vtime;
    sl->state = State::kPublished;
    sl->refs = 0;
    Clock::time_point now = Clock::now();
    for (auto& s : c->subs) {
      if (!s->subscribed) continue;
      ++sl->refs;
      if (s->internal) {
        s->held.push_back({id, now});
        FrameRef r;
        r.svc_ = this;
        r.sub_ = s->handle;
        r.frame_id_ = id;
        r.frame_ = &sl->frame;
        calls.emplace_back(impl_->internals.at(s->handle).cb, std::move(r));
        continue;
      }
      s->queued.push_back({id, now});
      s->ready = true;
      if (options_.realtime && s->queued.size() > options_.queue_depth) {
        uint64_t old = s->queued.front().frame_id;
        s->queued.pop_front();
        impl_->CountDrop(*c, s.get(), s->name, "queue_full", old);
        impl_->Unref(*c, old);  // may be this very frame only if queue_depth were 0
      }
    }
    if (sl->refs == 0) sl->state = State::kFree;
  }
  for (auto& [cb, ref] : calls) {
    if (cb) cb(std::move(ref));
  }
  return id;
}

Status FrameService::Abandon(const std::string& producer, uint64_t slot) {
  std::lock_guard<std::mutex> l(impl_->mu);
  uint32_t ci = static_cast<uint32_t>(slot >> 32) - 1;
  uint32_t si = static_cast<uint32_t>(slot);
  if ((slot >> 32) == 0 || ci >= impl_->cams.size() || si >= impl_->cams[ci]->slots.size() ||
      impl_->cams[ci]->info.producer != producer ||
      impl_->cams[ci]->slots[si].state != Impl::Slot::State::kProducer) {
    return NotFound("abandon from '" + producer + "': slot " + std::to_string(slot) +
                    " is not a slot this instance acquired");
  }
  impl_->cams[ci]->slots[si].state = Impl::Slot::State::kFree;
  return Status::Ok();
}

Status FrameService::Subscribe(const std::string& subscriber, const std::string& camera) {
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  if (c == nullptr)
    return impl_->UnknownCamera(camera).Prefixed("subscribe from '" + subscriber + "'");
  if (Impl::Sub* s = impl_->FindSub(*c, subscriber, false)) {
    s->subscribed = true;
    return Status::Ok();
  }
  auto s = std::make_unique<Impl::Sub>();
  s->name = subscriber;
  c->subs.push_back(std::move(s));
  return Status::Ok();
}

Status FrameService::Unsubscribe(const std::string& subscriber, const std::string& camera) {
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  Impl::Sub* s = c ? impl_->FindSub(*c, subscriber, false) : nullptr;
  if (s == nullptr || !s->subscribed) {
    return NotFound("unsubscribe from '" + subscriber + "': not subscribed to camera '" + camera +
                    "'");
  }
  for (const auto& e : s->queued) impl_->Unref(*c, e.frame_id);
  s->queued.clear();
  s->subscribed = false;
  s->ready = false;
  impl_->EraseIfDone(*c, s);
  return Status::Ok();
}

Result<uint64_t> FrameService::Next(const std::string& subscriber, const std::string& camera) {
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  Impl::Sub* s = c ? impl_->FindSub(*c, subscriber, false) : nullptr;
  if (s == nullptr || !s->subscribed) {
    return FailedPrecondition("next from '" + subscriber + "': not subscribed to camera '" +
                              camera + "' (subscribe first)");
  }
  if (s->queued.empty()) return NotFound("no frame of camera '" + camera + "' queued");
  Impl::Entry e = s->queued.front();
  s->queued.pop_front();
  e.since = Clock::now();
  s->held.push_back(e);
  ++s->taken;
  return e.frame_id;
}

Status FrameService::Get(const std::string& subscriber, uint64_t frame_id, hrc_frame* out) {
  if (out == nullptr || out->size < offsetof(hrc_frame, camera_id)) {
    return InvalidArgument(
        "frame_get from '" + subscriber +
        "': out is NULL or out->size is below 48 (set size = sizeof(hrc_frame))");
  }
  std::lock_guard<std::mutex> l(impl_->mu);
  uint32_t ci = CameraIndexOf(frame_id);
  Impl::Cam* c = ci < impl_->cams.size() ? impl_->cams[ci].get() : nullptr;
  Impl::Sub* s = c ? impl_->FindSub(*c, subscriber, false) : nullptr;
  auto not_found = [&] {
    return NotFound("frame_get from '" + subscriber + "': frame " + std::to_string(frame_id) +
                    " is not queued for or held by it (subscribe to its camera; released "
                    "and dropped frames are gone)");
  };
  if (s == nullptr) return not_found();
  auto held = std::find_if(s->held.begin(), s->held.end(),
                           [&](const Impl::Entry& e) { return e.frame_id == frame_id; });
  if (held == s->held.end()) {
    auto q = std::find_if(s->queued.begin(), s->queued.end(),
                          [&](const Impl::Entry& e) { return e.frame_id == frame_id; });
    if (q == s->queued.end()) return not_found();
    s->held.push_back({frame_id, Clock::now()});
    s->queued.erase(q);
    ++s->taken;
  }
  Impl::Slot* sl = impl_->SlotOf(*c, frame_id);
  if (sl == nullptr) return Internal("frame " + std::to_string(frame_id) + " has no slot");
  size_t n = std::min(out->size, sizeof(hrc_frame));
  size_t keep = out->size;
  std::memcpy(out, &sl->frame, n);
  out->size = keep;
  return Status::Ok();
}

bool FrameService::Release(const std::string& subscriber, uint64_t frame_id) {
  std::lock_guard<std::mutex> l(impl_->mu);
  uint32_t ci = CameraIndexOf(frame_id);
  if (ci >= impl_->cams.size()) return false;
  Impl::Cam& c = *impl_->cams[ci];
  Impl::Sub* s = impl_->FindSub(c, subscriber, false);
  if (s == nullptr) return false;
  auto it = std::find_if(s->held.begin(), s->held.end(),
                         [&](const Impl::Entry& e) { return e.frame_id == frame_id; });
  if (it == s->held.end()) return false;
  s->held.erase(it);
  impl_->Unref(c, frame_id);
  impl_->EraseIfDone(c, s);
  return true;
}

void FrameService::RemoveSubscriber(const std::string& subscriber) {
  std::lock_guard<std::mutex> l(impl_->mu);
  for (auto& c : impl_->cams) {
    Impl::Sub* s = impl_->FindSub(*c, subscriber, false);
    if (s == nullptr) continue;
    for (const auto& e : s->queued) impl_->Unref(*c, e.frame_id);
    for (const auto& e : s->held) impl_->Unref(*c, e.frame_id);
    s->queued.clear();
    s->held.clear();
    s->subscribed = false;
    impl_->EraseIfDone(*c, s);
  }
}

Result<uint64_t> FrameService::AddInternalSubscriber(const std::string& name,
                                                     const std::string& camera, FrameCallback cb) {
  std::lock_guard<std::mutex> l(impl_->mu);
  if (!camera.empty() && impl_->Find(camera) == nullptr) {
    return impl_->UnknownCamera(camera).Prefixed(name);
  }
  uint64_t h = impl_->next_handle++;
  Impl::Internal& reg = impl_->internals[h];
  reg = Impl::Internal{h, name, camera, std::move(cb)};
  for (auto& c : impl_->cams) {
    if (camera.empty() || c->info.id == camera) impl_->AttachInternal(*c, reg);
  }
  return h;
}

void FrameService::RemoveInternalSubscriber(uint64_t handle) {
  std::lock_guard<std::mutex> l(impl_->mu);
  for (auto& c : impl_->cams) {
    Impl::Sub* s = impl_->FindSub(*c, "", true, handle);
    if (s == nullptr) continue;
    s->subscribed = false;
    impl_->EraseIfDone(*c, s);
  }
  // The callback stays registered while FrameRefs are out: only its subscriptions end.
  auto it = impl_->internals.find(handle);
  if (it != impl_->internals.end()) it->second.removed = true;
}

void FrameService::ReleaseInternal(uint64_t sub, uint64_t frame_id) {
  std::lock_guard<std::mutex> l(impl_->mu);
  uint32_t ci = CameraIndexOf(frame_id);
  if (ci >= impl_->cams.size()) return;
  Impl::Cam& c = *impl_->cams[ci];
  Impl::Sub* s = impl_->FindSub(c, "", true, sub);
  if (s == nullptr) return;
  auto it = std::find_if(s->held.begin(), s->held.end(),
                         [&](const Impl::Entry& e) { return e.frame_id == frame_id; });
  if (it == s->held.end()) return;
  s->held.erase(it);
  impl_->Unref(c, frame_id);
  impl_->EraseIfDone(c, s);
}

Status FrameService::Camera(const std::string& camera, hrc_camera_desc* out) const {
  if (out == nullptr || out->size < sizeof(size_t)) {
    return InvalidArgument("camera: out is NULL or out->size is 0");
  }
  std::lock_guard<std::mutex> l(impl_->mu);
  Impl::Cam* c = impl_->Find(camera);
  if (c == nullptr) return impl_->UnknownCamera(camera);
  const CameraInfo& in = c->info;
  hrc_camera_desc d{};
  d.size = out->size;
  d.camera_id = in.id.c_str();
  d.width = in.width;
  d.height = in.height;
  d.streams = in.streams;
  d.rate_hz = in.rate_hz;
  d.fx = in.fx;
  d.fy = in.fy;
  d.cx = in.cx;
  d.cy = in.cy;
  std::copy(std::begin(in.distortion), std::end(in.distortion), d.distortion);
  d.producer_id = in.producer.c_str();
  d.ring_slots = in.ring_slots;
  std::memcpy(out, &d, std::min(out->size, sizeof d));
  return Status::Ok();
}

const char* FrameService::CameraAt(uint32_t index) const {
  std::lock_guard<std::mutex> l(impl_->mu);
  return index < impl_->cams.size() ? impl_->cams[index]->info.id.c_str() : nullptr;
}

std::vector<CameraInfo> FrameService::Cameras() const {
  std::lock_guard<std::mutex> l(impl_->mu);
  std::vector<CameraInfo> v;
  for (const auto& c : impl_->cams) v.push_back(c->info);
  return v;
}

size_t FrameService::Outstanding() const {
  std::lock_guard<std::mutex> l(impl_->mu);
  size_t n = 0;
  for (const auto& c : impl_->cams)
    for (const auto& s : c->subs) n += s->queued.size() + s->held.size();
  return n;
}

std::vector<std::pair<std::string, std::string>> FrameService::TakeReady() {
  std::lock_guard<std::mutex> l(impl_->mu);
  std::vector<std::pair<std::string, std::string>> v;
  for (auto& c : impl_->cams) {
    for (auto& s : c->subs) {
      if (s->internal || !s->ready) continue;
      s->ready = false;
      v.emplace_back(s->name, c->info.id);
    }
  }
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<FrameHang> FrameService::Expire(Clock::time_point now,
                                            std::chrono::milliseconds timeout) {
  std::lock_guard<std::mutex> l(impl_->mu);
  std::vector<FrameHang> out;
  for (auto& c : impl_->cams) {
    for (size_t i = 0; i < c->subs.size();) {
      Impl::Sub* s = c->subs[i].get();
      FrameHang h;
      if (!s->internal) {
        auto old = [&](const Impl::Entry& e) { return now - e.since >= timeout; };
        for (auto it = s->queued.begin(); it != s->queued.end();) {
          if (!old(*it)) {
            ++it;
            continue;
          }
          h.frame_ids.push_back(it->frame_id);
          impl_->Unref(*c, it->frame_id);
          it = s->queued.erase(it);
        }
        for (auto it = s->held.begin(); it != s->held.end();) {
          if (!old(*it)) {
            ++it;
            continue;
          }
          h.frame_ids.push_back(it->frame_id);
          impl_->Unref(*c, it->frame_id);
          it = s->held.erase(it);
        }
      }
      if (!h.frame_ids.empty()) {
        std::sort(h.frame_ids.begin(), h.frame_ids.end());
        for (uint64_t id : h.frame_ids) impl_->CountDrop(*c, s, s->name, "hang", id);
        h.subscriber = s->name;
        h.camera = c->info.id;
        out.push_back(std::move(h));
      }
      size_t before = c->subs.size();
      impl_->EraseIfDone(*c, s);
      if (c->subs.size() == before) ++i;
    }
  }
  return out;
}

std::vector<FrameDrop> FrameService::TakeDrops() {
  std::lock_guard<std::mutex> l(impl_->mu);
  std::vector<FrameDrop> v;
  for (auto& [k, d] : impl_->pending_drops) v.push_back(std::move(d));
  impl_->pending_drops.clear();
  return v;
}

nlohmann::json FrameService::StatusJson() const {
  std::lock_guard<std::mutex> l(impl_->mu);
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : impl_->cams) {
    const CameraInfo& in = c->info;
    size_t in_use = 0;
    for (const auto& sl : c->slots) in_use += sl.state != Impl::Slot::State::kFree ? 1 : 0;
    nlohmann::json subs = nlohmann::json::array();
    uint64_t dropped = 0;
    nlohmann::json drops = nlohmann::json::object();
    for (const auto& [who, by] : c->drops) {
      for (const auto& [reason, n] : by) {
        drops[who][reason] = n;
        dropped += n;
      }
    }
    for (const auto& s : c->subs) {
      nlohmann::json d = nlohmann::json::object();
      for (const auto& [reason, n] : s->dropped) d[reason] = n;
      subs.push_back({{"name", s->name},
                      {"internal", s->internal},
                      {"subscribed", s->subscribed},
                      {"taken", s->taken},
                      {"queued", s->queued.size()},
                      {"held", s->held.size()},
                      {"dropped", d}});
    }
    std::string streams = (in.streams & HRC_FRAME_STREAM_RGB) ? "rgb8" : "";
    if (in.streams & HRC_FRAME_STREAM_DEPTH) streams += streams.empty() ? "depth16" : "+depth16";
    cams.push_back({{"id", in.id},
                    {"producer", in.producer},
                    {"width", in.width},
                    {"height", in.height},
                    {"streams", streams},
                    {"published", c->published},
                    {"slots_in_use", in_use},
                    {"ring_full", c->ring_full},
                    {"dropped", dropped},
                    {"drops", drops},
                    {"subscribers", subs}});
  }
  return {{"ring_slots", options_.ring_slots},
          {"queue_depth", options_.queue_depth},
          {"mode", options_.realtime ? "realtime" : "lockstep"},
          {"cameras", cams}};
}

}  // namespace hrc::host
