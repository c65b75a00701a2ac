// hrc/plugin.hpp — header-only C++ SDK over the C plugin ABI (hrc/plugin.h).
//
// A plugin author derives from hrc::sdk::Plugin, overrides StartAction (and the world
// hooks for kind "hrc.world/1"), and writes one HRC_PLUGIN(...) line. The macro
// generates the exported C entry `hrc_plugin_entry`, a static descriptor, and
// trampolines that catch every exception at the line: an exception from StartAction is
// logged (with its what()) and returned as HRC_E_INTERNAL, which the host records as a
// failure {"error": "... exception in StartAction ...: <what()>"} and counts in the
// plugin's health; one from any other hook is logged and swallowed. No C++ object, exception or STL
// type crosses the line.
//
//   class Echo final : public hrc::sdk::Plugin {
//    public:
//     using Plugin::Plugin;
//     void StartAction(const hrc::sdk::Request& r) override {
//       host().Complete(r.id, HRC_OUTCOME_OK, r.args, host().Now());
//     }
//   };
//   inline constexpr const char* kEchoActions[] = {"echo.say", nullptr};
//   HRC_PLUGIN(Echo, "example.echo", "0.1.0", HRC_KIND_SPEECH, nullptr, kEchoActions,
//              "answers every request with its arguments")
//
// ABI 1.1 (docs/plugins.md, "ABI 1.1"): override Extension(id) to offer extensions (the
// SDK itself offers HRC_EXT_CLOCK, calling Advanced, and HRC_EXT_FRAMES_SINK, calling
// FramesReady); ask the host for one with
// host().Extension<T>(id) (nullptr when it has none) or the helpers Info(), Wait(),
// CellDescription() and Frames() (with HeldFrame for camera frames, docs/plugins.md "Frames").
// Optional per-library hooks and instance count, found on the class when declared:
//   static hrc_status Init(const char* plugin_path);   // once per load, before any create
//   static void Deinit();                              // once, after the last destroy
//   static constexpr uint32_t kMaxInstances = 4;       // default 1
//
// Build it with hrc_add_plugin() (the CMake package), which applies the version script
// that exports only hrc_plugin_entry. Rules and walkthrough: docs/plugins.md.
// C++17, std only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "hrc/plugin.h"

namespace hrc::sdk {

// A typed view of the host services. Cheap to copy; valid while the instance lives.
// Every method is [any-thread] (see hrc/plugin.h).
class Host {
 public:
  explicit Host(const hrc_host* h) : h_(h) {}
  Host(const Host&) = default;
  Host& operator=(const Host&) = default;

  hrc_status Propose(const char* event_type, std::string_view json, hrc_vtime vtime) const {
    return h_->propose(h_->ctx, event_type, json.data(), json.size(), vtime);
  }
  hrc_status Complete(hrc_request_id id, hrc_outcome outcome, std::string_view json,
                      hrc_vtime vtime) const {
    return h_->complete(h_->ctx, id, outcome, json.data(), json.size(), vtime);
  }
  // Convenience: a failure completion {"error": message}.
  hrc_status Fail(hrc_request_id id, std::string_view message, hrc_vtime vtime) const {
    std::string json = "{\"error\":" + JsonString(message) + "}";
    return Complete(id, HRC_OUTCOME_FAILURE, json, vtime);
  }
  void Log(hrc_log_level level, std::string_view msg) const {
    h_->log(h_->ctx, level, msg.data(), msg.size());
  }
  // This plugin's config section, a JSON object ("{}" when none).
  std::string_view Config() const {
    size_t len = 0;
    const char* p = h_->config(h_->ctx, &len);
    return std::string_view(p, len);
  }
  hrc_vtime Now() const { return h_->now_vtime(h_->ctx); }
  bool IsCancelled(hrc_request_id id) const { return h_->is_cancelled(h_->ctx, id) != 0; }
  const hrc_host* raw() const { return h_; }

  // ABI 1.1: the host's extension `id` ("name/revision") as a T, or nullptr when the host
  // does not offer it (or is a 1.0 host, whose hrc_host ends before get_extension).
  const void* RawExtension(const char* id) const {
    constexpr size_t kEnd = offsetof(hrc_host, get_extension) + sizeof(void*);
    if (h_->size < kEnd || h_->get_extension == nullptr) return nullptr;
    return h_->get_extension(h_->ctx, id);
  }
  template <typename T>
  const T* Extension(const char* id) const {
    const T* e = static_cast<const T*>(RawExtension(id));
    return e != nullptr && e->size >= sizeof(size_t) ? e : nullptr;
  }
  // HRC_EXT_HOST_INFO, or nullptr.
  const hrc_host_info* Info() const { return Extension<hrc_host_info>(HRC_EXT_HOST_INFO); }
  // HRC_EXT_STREAMING's wait (hrc/plugin.h); HRC_E_UNSUPPORTED when the host lacks it.
  hrc_status Wait(hrc_request_id id, hrc_vtime until = HRC_VTIME_NONE) const {
    const auto* s = Extension<hrc_host_streaming>(HRC_EXT_STREAMING);
    constexpr size_t kEnd = offsetof(hrc_host_streaming, wait) + sizeof(void*);
    if (s == nullptr || s->size < kEnd || s->wait == nullptr) return HRC_E_UNSUPPORTED;
    return s->wait(h_->ctx, id, until);
  }

  // HRC_EXT_FRAMES (docs/plugins.md, "Frames"), or nullptr when the host lacks it. Call
  // its functions with ctx() first; HeldFrame below takes and releases frames for you.
  const hrc_host_frames* Frames() const {
    const auto* f = Extension<hrc_host_frames>(HRC_EXT_FRAMES);
    return f != nullptr && f->size >= sizeof(hrc_host_frames) ? f : nullptr;
  }
  // HRC_EXT_CELL (docs/plugins.md, "The cell description"): true, with the description's
  // canonical JSON in *json (parse it with cell/cell.h's FromJsonText), when the host
  // offers it; false from an older host, which leaves the plugin to read its own files.
  bool CellDescription(std::string_view* json) const {
    const auto* c = Extension<hrc_host_cell>(HRC_EXT_CELL);
    constexpr size_t kEnd = offsetof(hrc_host_cell, description) + sizeof(void*);
    if (c == nullptr || c->size < kEnd || c->description == nullptr) return false;
    size_t len = 0;
    const char* p = c->description(h_->ctx, &len);
    if (p == nullptr) return false;
    *json = std::string_view(p, len);
    return true;
  }
  void* ctx() const { return h_->ctx; }

  // `s` as a JSON string literal, quotes included (UTF-8 passes through; control
  // characters, '"' and '\\' are escaped).
  static std::string JsonString(std::string_view s) {
    std::string out;
    out.reserve(s.size() + 2);
    out.push_back('"');
    for (char c : s) {
      switch (c) {
        case '"':
          out += "\\\"";
          break;
        case '\\':
          out += "\\\\";
          break;
        case '\n':
          out += "\\n";
          break;
        case '\r':
          out += "\\r";
          break;
        case '\t':
          out += "\\t";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
            out += buf;
          } else {
            out.push_back(c);
          }
      }
    }
    out.push_back('"');
    return out;
  }

 private:
  const hrc_host* h_;  // not owned; outlives the instance
};

// A frame this instance holds (hrc.frames/1), released when the HeldFrame goes: take one
// with Next (the oldest queued frame of a camera this instance subscribes to) or Get (by
// id). Empty (false) when there is none, the host has no frames, or the id is not ours;
// status() says why. Move-only; [any-thread] like the services it calls. Hold a frame only
// while you read it: in virtual time the clock waits for its release (docs/plugins.md).
class HeldFrame {
 public:
  HeldFrame() = default;
  static HeldFrame Next(const Host& h, const char* camera_id) {
    const hrc_host_frames* fr = h.Frames();
    if (fr == nullptr) return Failed(HRC_E_UNSUPPORTED);
    uint64_t id = 0;
    hrc_status s = fr->next(h.ctx(), camera_id, &id);
    if (s != HRC_OK) return Failed(s);
    return Get(h, id);
  }
  static HeldFrame Get(const Host& h, uint64_t frame_id) {
    HeldFrame f;
    const hrc_host_frames* fr = h.Frames();
    if (fr == nullptr) return Failed(HRC_E_UNSUPPORTED);
    f.frame_ = hrc_frame{};
    f.frame_.size = sizeof(hrc_frame);
    hrc_status s = fr->frame_get(h.ctx(), frame_id, &f.frame_);
    if (s != HRC_OK) {
      fr->frame_release(h.ctx(), frame_id);  // taken by next(), not mapped: give it back
      return Failed(s);
    }
    f.frames_ = fr;
    f.ctx_ = h.ctx();
    return f;
  }
  HeldFrame(HeldFrame&& o) noexcept { *this = static_cast<HeldFrame&&>(o); }
  HeldFrame& operator=(HeldFrame&& o) noexcept {
    if (this != &o) {
      Release();
      frames_ = o.frames_;
      ctx_ = o.ctx_;
      frame_ = o.frame_;
      status_ = o.status_;
      o.frames_ = nullptr;
    }
    return *this;
  }
  HeldFrame(const HeldFrame&) = delete;
  HeldFrame& operator=(const HeldFrame&) = delete;
  ~HeldFrame() { Release(); }

  explicit operator bool() const { return frames_ != nullptr; }
  hrc_status status() const { return status_; }
  const hrc_frame& operator*() const { return frame_; }
  const hrc_frame* operator->() const { return &frame_; }
  // Pixel (x, y) of the rgb stream (3 bytes) and the depth in mm (0 = none).
  const uint8_t* Rgb(uint32_t x, uint32_t y) const {
    return frame_.rgb + size_t{frame_.rgb_stride} * y + size_t{x} * 3;
  }
  uint16_t DepthMm(uint32_t x, uint32_t y) const {
    const auto* row =
        reinterpret_cast<const uint8_t*>(frame_.depth) + size_t{frame_.depth_stride} * y;
    return reinterpret_cast<const uint16_t*>(row)[x];
  }
  void Release() {
    if (frames_ != nullptr) frames_->frame_release(ctx_, frame_.frame_id);
    frames_ = nullptr;
  }

 private:
  static HeldFrame Failed(hrc_status s) {
    HeldFrame f;
    f.status_ = s;
    return f;
  }
  const hrc_host_frames* frames_ = nullptr;
  void* ctx_ = nullptr;
  hrc_frame frame_{};
  hrc_status status_ = HRC_OK;
};

// One action request, borrowed for the duration of StartAction: copy what you keep.
struct Request {
  hrc_request_id id;
  std::string_view action;
  std::string_view args;  // JSON object
  hrc_vtime deadline;     // HRC_VTIME_NONE = none
};

// Base class of every SDK plugin. One instance per load. Not copyable or movable: the
// C vtable points at it.
class Plugin {
 public:
  explicit Plugin(const hrc_host* host) : host_(host) {}
  virtual ~Plugin() = default;  // [core-thread]; join your own threads here
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;
  Plugin(Plugin&&) = delete;
  Plugin& operator=(Plugin&&) = delete;

  // [thread-safe] Begin the action; return at once. Complete now or later, from any
  // thread, with host().Complete / host().Fail. Throwing is an error: the host fails
  // the request with the exception's what() and counts it in this plugin's health.
  virtual void StartAction(const Request& request) = 0;
  // [thread-safe] Stop working on `id` (deadline passed, abort). Default: nothing.
  virtual void Cancel(hrc_request_id id) { (void)id; }

  // World hooks, "hrc.world/1" only; all [core-thread]. See hrc_world in hrc/plugin.h.
  virtual void Deliver(std::string_view record_json) { (void)record_json; }
  virtual std::optional<hrc_vtime> NextTime() { return std::nullopt; }
  virtual void Advance(hrc_vtime t) { (void)t; }
  virtual void Resume(hrc_vtime last_vtime, std::string_view own_events_json) {
    (void)last_vtime;
    (void)own_events_json;
  }

  // ABI 1.1. [thread-safe] An extension this plugin offers by id, or nullptr (the
  // default). The pointer must stay valid until the instance is destroyed.
  virtual const void* Extension(std::string_view id) {
    (void)id;
    return nullptr;
  }
  // HRC_EXT_CLOCK: [core-thread] virtual time is now `t` and a request this instance
  // waits on (host().Wait) is due: complete it or wait again. Default: nothing.
  virtual void Advanced(hrc_vtime t) { (void)t; }
  // HRC_EXT_FRAMES_SINK: [core-thread] frames of `camera_id` were queued to this instance
  // (it subscribes): take them with HeldFrame::Next here or on your own thread. Called
  // after the worlds' advance, before Advanced. Default: nothing.
  virtual void FramesReady(std::string_view camera_id) { (void)camera_id; }

  const Host& host() const { return host_; }

 private:
  Host host_;
};

namespace detail {

inline void LogException(const Plugin* p, const char* where) noexcept {
  try {
    throw;
  } catch (const std::exception& e) {
    try {
      std::string m = std::string("exception in ") + where + ": " + e.what();
      p->host().Log(HRC_LOG_ERROR, m);
    } catch (...) {
    }
  } catch (...) {
    p->host().Log(HRC_LOG_ERROR, "non-standard exception");
  }
}

// The C instance plus the C++ object behind it.
template <typename T>
struct Instance {
  hrc_plugin c;
  hrc_world world;
  hrc_plugin_clock clock;
  hrc_plugin_frames_sink frames_sink;
  T* object;
};

template <typename T>
T* Self(const hrc_plugin* p) {
  return static_cast<Instance<T>*>(p->plugin_data)->object;
}

template <typename T>
hrc_status StartAction(const hrc_plugin* p, hrc_request_id id, const char* action, const char* args,
                       size_t len, hrc_vtime deadline) {
  T* self = Self<T>(p);
  try {
    Request r{id, std::string_view(action ? action : ""),
              len ? std::string_view(args, len) : std::string_view("{}"), deadline};
    self->StartAction(r);
    return HRC_OK;
  } catch (...) {
    // An exception is the plugin's error, not an answer: log its what() at ERROR level
    // (the host puts the error line logged during a failed start_action into the failure
    // it records) and return HRC_E_INTERNAL, after which the host fails the request,
    // logs it and counts it in the plugin's health (docs/plugins.md, "Deadlines and what
    // becomes a failure"). Do not complete as well.
    try {
      std::string what = "non-standard exception";
      try {
        throw;
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      self->host().Log(HRC_LOG_ERROR, "exception in StartAction (request " +
                                          std::to_string(id.seq) + "." + std::to_string(id.index) +
                                          ", action " + std::string(action ? action : "") +
                                          "): " + what);
    } catch (...) {
    }
    return HRC_E_INTERNAL;
  }
}

template <typename T>
void Cancel(const hrc_plugin* p, hrc_request_id id) {
  try {
    Self<T>(p)->Cancel(id);
  } catch (...) {
    LogException(Self<T>(p), "Cancel");
  }
}

template <typename T>
void Deliver(const hrc_plugin* p, const char* json, size_t len) {
  try {
    Self<T>(p)->Deliver(std::string_view(json, len));
  } catch (...) {
    LogException(Self<T>(p), "Deliver");
  }
}

template <typename T>
int NextTime(const hrc_plugin* p, hrc_vtime* t) {
  try {
    std::optional<hrc_vtime> n = Self<T>(p)->NextTime();
    if (!n) return 0;
    *t = *n;
    return 1;
  } catch (...) {
    LogException(Self<T>(p), "NextTime");
    return 0;
  }
}

template <typename T>
void Advance(const hrc_plugin* p, hrc_vtime t) {
  try {
    Self<T>(p)->Advance(t);
  } catch (...) {
    LogException(Self<T>(p), "Advance");
  }
}

template <typename T>
void Resume(const hrc_plugin* p, hrc_vtime last, const char* json, size_t len) {
  try {
    Self<T>(p)->Resume(last, std::string_view(json, len));
  } catch (...) {
    LogException(Self<T>(p), "Resume");
  }
}

template <typename T>
void Advanced(const hrc_plugin* p, hrc_vtime t) {
  try {
    Self<T>(p)->Advanced(t);
  } catch (...) {
    LogException(Self<T>(p), "Advanced");
  }
}

template <typename T>
void FramesReady(const hrc_plugin* p, const char* camera_id) {
  try {
    Self<T>(p)->FramesReady(std::string_view(camera_id ? camera_id : ""));
  } catch (...) {
    LogException(Self<T>(p), "FramesReady");
  }
}

template <typename T>
const void* GetExtension(const hrc_plugin* p, const char* id) {
  if (id == nullptr) return nullptr;
  auto* inst = static_cast<Instance<T>*>(p->plugin_data);
  try {
    if (const void* e = inst->object->Extension(std::string_view(id))) return e;
  } catch (...) {
    LogException(inst->object, "Extension");
    return nullptr;
  }
  if (std::string_view(id) == HRC_EXT_CLOCK) return &inst->clock;
  if (std::string_view(id) == HRC_EXT_FRAMES_SINK) return &inst->frames_sink;
  return nullptr;
}

// The optional static hooks of a plugin class (see the top of this file).
template <typename T, typename = void>
struct HasInit : std::false_type {};
template <typename T>
struct HasInit<T, std::void_t<decltype(T::Init(static_cast<const char*>(nullptr)))>>
    : std::true_type {};
template <typename T, typename = void>
struct HasDeinit : std::false_type {};
template <typename T>
struct HasDeinit<T, std::void_t<decltype(T::Deinit())>> : std::true_type {};
template <typename T, typename = void>
struct MaxInstances : std::integral_constant<uint32_t, 1> {};
template <typename T>
struct MaxInstances<T, std::void_t<decltype(T::kMaxInstances)>>
    : std::integral_constant<uint32_t, static_cast<uint32_t>(T::kMaxInstances)> {};

template <typename T>
hrc_status InitHook(const char* path) {
  try {
    return static_cast<hrc_status>(T::Init(path));
  } catch (...) {
    return HRC_E_INTERNAL;
  }
}
template <typename T>
void DeinitHook() {
  try {
    T::Deinit();
  } catch (...) {
  }
}
template <typename T>
constexpr hrc_status (*InitOf())(const char*) {
  if constexpr (HasInit<T>::value) {
    return &InitHook<T>;
  } else {
    return nullptr;
  }
}
template <typename T>
constexpr void (*DeinitOf())(void) {
  if constexpr (HasDeinit<T>::value) {
    return &DeinitHook<T>;
  } else {
    return nullptr;
  }
}

template <typename T>
void Destroy(const hrc_plugin* p) {
  auto* inst = static_cast<Instance<T>*>(p->plugin_data);
  try {
    delete inst->object;
  } catch (...) {
  }
  delete inst;
}

template <typename T>
const hrc_plugin* Create(const hrc_host* host, bool is_world) {
  Instance<T>* inst = nullptr;
  try {
    inst = new Instance<T>{};
    inst->object = new T(host);
  } catch (const std::exception& e) {
    try {
      std::string m = std::string("plugin constructor failed: ") + e.what();
      host->log(host->ctx, HRC_LOG_ERROR, m.data(), m.size());
    } catch (...) {
    }
    delete inst;
    return nullptr;
  } catch (...) {
    static const char kMsg[] = "plugin constructor failed: non-standard exception";
    host->log(host->ctx, HRC_LOG_ERROR, kMsg, sizeof kMsg - 1);
    delete inst;
    return nullptr;
  }
  inst->world.size = sizeof(hrc_world);
  inst->world.deliver = &Deliver<T>;
  inst->world.next_time = &NextTime<T>;
  inst->world.advance = &Advance<T>;
  inst->world.resume = &Resume<T>;
  inst->clock.size = sizeof(hrc_plugin_clock);
  inst->clock.advanced = &Advanced<T>;
  inst->frames_sink.size = sizeof(hrc_plugin_frames_sink);
  inst->frames_sink.frames_ready = &FramesReady<T>;
  inst->c.size = sizeof(hrc_plugin);
  inst->c.plugin_data = inst;
  inst->c.start_action = &StartAction<T>;
  inst->c.cancel = &Cancel<T>;
  inst->c.destroy = &Destroy<T>;
  inst->c.world = is_world ? &inst->world : nullptr;
  inst->c.get_extension = &GetExtension<T>;
  return &inst->c;
}

constexpr bool StrEq(const char* a, const char* b) {
  while (*a && *a == *b) {
    ++a;
    ++b;
  }
  return *a == *b;
}

}  // namespace detail
}  // namespace hrc::sdk

// HRC_PLUGIN(Class, id, version, kind, event_types, actions, description)
//   Class        derives from hrc::sdk::Plugin, constructible from (const hrc_host*)
//   id, version  string literals
//   kind         one of HRC_KIND_*
//   event_types  NULL-terminated `const char* const[]` or nullptr
//   actions      NULL-terminated `const char* const[]` or nullptr
//   description  string literal
// Use once per library, at namespace scope. The ABI 1.1 fields (init, deinit,
// max_instances) come from Class's optional static members (top of this file).
#define HRC_PLUGIN(Class, id, version, kind, event_types, actions, description)                \
  static const hrc_plugin* hrc_sdk_create_(const hrc_host* host) {                             \
    return ::hrc::sdk::detail::Create<Class>(host,                                             \
                                             ::hrc::sdk::detail::StrEq(kind, HRC_KIND_WORLD)); \
  }                                                                                            \
  extern "C" HRC_PLUGIN_EXPORT const hrc_plugin_descriptor* hrc_plugin_entry(void) {           \
    static const hrc_plugin_descriptor d = {sizeof(hrc_plugin_descriptor),                     \
                                            HRC_ABI_MAJOR,                                     \
                                            HRC_ABI_MINOR,                                     \
                                            id,                                                \
                                            version,                                           \
                                            kind,                                              \
                                            event_types,                                       \
                                            actions,                                           \
                                            description,                                       \
                                            &hrc_sdk_create_,                                  \
                                            ::hrc::sdk::detail::InitOf<Class>(),               \
                                            ::hrc::sdk::detail::DeinitOf<Class>(),             \
                                            ::hrc::sdk::detail::MaxInstances<Class>::value,    \
                                            0};                                                \
    return &d;                                                                                 \
  }
