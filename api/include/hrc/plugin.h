/* hrc/plugin.h — the C ABI between hrcd (the host) and a plugin shared library.
 *
 * Why C: a plugin built by another compiler, standard library or C++ standard must
 * still load. Nothing but C types crosses this line: no C++ object, exception or STL
 * type. JSON crosses as UTF-8 bytes plus a length (not NUL-terminated unless stated).
 * The C++ SDK in hrc/plugin.hpp wraps all of this; most authors never touch it directly.
 * Walkthrough and rules: docs/plugins.md.
 *
 * Shape (after CLAP and LV2):
 *   - one exported symbol, `hrc_plugin_entry`, returns a static hrc_plugin_descriptor;
 *   - the descriptor states the ABI version, id, version, kind, the event types the
 *     plugin may propose, the actions it offers, and a factory (`create`);
 *   - `create` receives the host services (hrc_host) and returns an instance
 *     (hrc_plugin): a vtable of start_action / cancel / destroy, plus the world
 *     hooks (hrc_world) for kind "hrc.world/1".
 *
 * Versioning: HRC_ABI_MAJOR changes when an existing field or function changes meaning
 * or position; the host refuses any other major. HRC_ABI_MINOR grows when fields are
 * appended at the END of a struct. Every struct begins with `size` = sizeof as the
 * writer compiled it; a reader reads nothing past `size` and treats absent trailing
 * fields as NULL/0. So an old host loads a newer plugin and vice versa within a major.
 *
 * Thread contracts, on every function pointer:
 *   [core-thread]  called only on the host's core thread, never concurrently with any
 *                  other [core-thread] call into the same instance.
 *   [world-thread] a world's hooks: called only on that world's own host thread, one
 *                  call at a time, while the core thread waits for it (a world's
 *                  start_action and destroy run there too).
 *   [thread-safe]  the host may call it from any of its worker threads, concurrently
 *                  with itself and with every other [thread-safe] function of the
 *                  instance (but never concurrently with destroy).
 *   [any-thread]   a host service: the plugin may call it from any thread, including
 *                  its own threads and from inside any callback the host made into it.
 *                  The host never blocks it on another plugin call.
 *
 * ABI 1.1 (docs/plugins.md, "ABI 1.1"): CLAP-style extensions. Each side may offer
 * more by a string id with a revision ("hrc.streaming/1"): hrc_host.get_extension and
 * hrc_plugin.get_extension return a pointer to the extension's struct, or NULL when the
 * id (or that revision) is unknown. A new revision is a new id; an extension struct only
 * grows at its end, like every struct here. Appended fields of 1.1 are read only when the
 * writer's `size` covers them: a 1.0 plugin's hrc_plugin is 48 bytes and its descriptor 72.
 *
 * Compiles as C11 and as C++17/C++20 (tested: daemon/host/abi_headers_*).
 */
#ifndef HRC_PLUGIN_H_
#define HRC_PLUGIN_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HRC_ABI_MAJOR 1
#define HRC_ABI_MINOR 1

/* Kind strings: "<family>/<major of that family's contract>". */
#define HRC_KIND_PERCEPTION "hrc.perception/1"
#define HRC_KIND_ALLOCATION "hrc.allocation/1"
#define HRC_KIND_MOTION "hrc.motion/1"
#define HRC_KIND_SPEECH "hrc.speech/1"
#define HRC_KIND_WORLD "hrc.world/1"

#if defined(_WIN32)
#define HRC_PLUGIN_EXPORT __declspec(dllexport)
#else
#define HRC_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/* Virtual time in nanoseconds since the run's virtual epoch. */
typedef int64_t hrc_vtime;
/* "No time": a deadline that never expires, or no scheduled event. */
#define HRC_VTIME_NONE INT64_MAX

/* Status codes returned by host services and plugin calls. 0 is success. */
typedef int32_t hrc_status;
#define HRC_OK 0
#define HRC_E_INVALID_ARGUMENT 1 /* malformed JSON, NULL where a value is required */
#define HRC_E_NOT_FOUND 2        /* unknown or expired request id (result discarded) */
#define HRC_E_PERMISSION 3       /* undeclared event type; another plugin's request id */
#define HRC_E_UNAVAILABLE 4      /* queue full past its deadline, host shutting down */
#define HRC_E_UNSUPPORTED 5      /* reserved service (frames in a 1.0 host), unknown action */
#define HRC_E_INTERNAL 6         /* the plugin failed in a way it cannot describe */

/* Outcome of an action, as reported by hrc_host.complete. */
typedef int32_t hrc_outcome;
#define HRC_OUTCOME_OK 0
#define HRC_OUTCOME_FAILURE 1

/* Log levels for hrc_host.log. */
typedef int32_t hrc_log_level;
#define HRC_LOG_TRACE 0
#define HRC_LOG_DEBUG 1
#define HRC_LOG_INFO 2
#define HRC_LOG_WARN 3
#define HRC_LOG_ERROR 4

/* A request id: the core makes it from the sequence number of the input whose step
 * produced the action request, and the request's index among that step's outputs.
 * Passed by value; printed as "seq.index" (e.g. "42.0") in logs and JSON.
 * Two ids are equal iff both fields are equal. `reserved` is 0. */
typedef struct hrc_request_id {
  uint64_t seq;
  uint32_t index;
  uint32_t reserved;
} hrc_request_id;

/* A camera frame in the host's frame ring (docs/plugins.md, "Frames"; docs/architecture.md,
 * "Large data (camera frames)"). Filled by frame_get; every pointer is owned by the host and
 * valid until this instance calls frame_release(frame_id). The pixels ARE the producer's
 * buffer (no copy): read them, never write them. Encodings: rgb8 (3 bytes per pixel R, G, B,
 * 8 bits each) and depth16 (uint16 millimetres along the optical axis, 0 = no depth), both
 * row-major from the top-left pixel, rows `rgb_stride` / `depth_stride` bytes apart. Either
 * stream may be NULL (a camera with one stream). The layout of ABI 1.0 is kept; 1.1 appends
 * the rest, so a 1.0 reader (size 48) still gets id, time, size and pixels. */
typedef struct hrc_frame {
  size_t size;
  uint64_t frame_id;
  hrc_vtime vtime; /* capture time */
  uint32_t width;
  uint32_t height;
  const uint8_t* rgb;    /* rgb8: height rows of width*3 bytes; NULL if the camera has none */
  const uint16_t* depth; /* depth16 in mm, 0 = none; NULL if the camera has none */

  /* --- ABI 1.1 (present when size > 48) --- */
  const char* camera_id; /* NUL-terminated, host-owned, valid until destroy() */
  uint32_t rgb_stride;   /* bytes from one rgb row to the next (>= width*3); 0 if no rgb */
  uint32_t depth_stride; /* bytes from one depth row to the next (>= width*2); 0 if no depth */
  /* Pinhole intrinsics in pixels (the pixel centre of the top-left pixel is (0, 0)). */
  double fx, fy, cx, cy;
  /* Plumb-bob distortion k1 k2 p1 p2 k3 (OpenCV's order); all 0 = an ideal pinhole. */
  double distortion[5];
  /* The camera's pose in the cell frame at capture: a row-major 4x4 rigid transform that
   * maps a point in the camera's optical frame (x right, y down, z forward, metres) to
   * the cell frame (metres): p_cell = pose * [p_cam; 1]. pose[12..15] = 0 0 0 1. */
  double pose[16];
  /* XXH3-64 (seed 0) of the pixels, computed by the host at publish: the rgb rows
   * (width*3 bytes each, padding excluded), then the depth rows (width*2 bytes each,
   * little-endian), as one stream. A result computed from a frame names id and hash. */
  uint64_t content_hash;
  /* The camera's own frame number: 1 for its first published frame, +1 per publish. */
  uint64_t camera_frame;
} hrc_frame;

/* Services the host offers one plugin instance. Owned by the host; valid from create()
 * until destroy() returns. Always pass `ctx` as the first argument. */
typedef struct hrc_host {
  size_t size;
  void* ctx;

  /* [any-thread] Propose an input event of `event_type` (one of the descriptor's
   * event_types) with payload `json` (a JSON object, `len` bytes) at virtual time
   * `vtime`. The host stamps the plugin id as the source. Returns HRC_OK once queued;
   * HRC_E_PERMISSION for an undeclared type, HRC_E_INVALID_ARGUMENT for bad JSON,
   * HRC_E_UNAVAILABLE when the queue stays full past its deadline. `event_type` is
   * NUL-terminated. Nothing is kept after return. */
  hrc_status (*propose)(void* ctx, const char* event_type, const char* json, size_t len,
                        hrc_vtime vtime);

  /* [any-thread] Report the result of the request `id` that this instance received in
   * start_action. Exactly one completion per request; `json` is a JSON object (may be
   * NULL with len 0, meaning {}); on failure it should carry {"error": "..."}.
   * `vtime` is the virtual time at which the result holds. Returns HRC_OK;
   * HRC_E_NOT_FOUND if the id is unknown or expired (the result is discarded and the
   * host records that); HRC_E_PERMISSION if the id belongs to another plugin;
   * HRC_E_INVALID_ARGUMENT if `json` is not a JSON object (the request then fails). */
  hrc_status (*complete)(void* ctx, hrc_request_id id, hrc_outcome outcome, const char* json,
                         size_t len, hrc_vtime vtime);

  /* [any-thread] Log one message (`len` bytes of UTF-8) with the plugin id attached. */
  void (*log)(void* ctx, hrc_log_level level, const char* msg, size_t len);

  /* [any-thread] This plugin's config section as a JSON object ("{}" if the cell
   * config gives none). Sets *len; the bytes are NUL-terminated and owned by the host,
   * valid until destroy() returns. */
  const char* (*config)(void* ctx, size_t* len);

  /* [any-thread] The core's current virtual time. */
  hrc_vtime (*now_vtime)(void* ctx);

  /* [any-thread] Nonzero once the request should stop: cancelled by the core or the
   * operator, past its deadline, or failed by the watchdog. A long action polls it. */
  int (*is_cancelled)(void* ctx, hrc_request_id id);

  /* [any-thread] Fill *out (whose `size` the caller sets; nothing past it is written)
   * with frame `frame_id`, one this instance took with hrc_host_frames.next or one still
   * queued for it as a subscriber (getting it takes it). The pixels stay valid until this
   * instance calls frame_release(frame_id). Getting a frame twice holds it once.
   * HRC_E_NOT_FOUND: not a frame of a camera this instance subscribes to (or already
   * released, or dropped); HRC_E_INVALID_ARGUMENT: out NULL or out->size < 48. A 1.0 host
   * returned HRC_E_UNSUPPORTED here. Same function as hrc_host_frames.frame_get. */
  hrc_status (*frame_get)(void* ctx, uint64_t frame_id, hrc_frame* out);
  /* [any-thread] Release a frame this instance holds (taken by next or frame_get). In
   * lockstep virtual time the clock waits for it (docs/plugins.md, "Frames"). Unknown or
   * already released ids are ignored. */
  void (*frame_release)(void* ctx, uint64_t frame_id);

  /* --- ABI 1.1 (present when size > 80) --- */
  /* [any-thread] The host's extension `id` (NUL-terminated, "name/revision"), or NULL if
   * this host does not offer it. The pointer stays valid until destroy() returns. Pass
   * `ctx` to the extension's functions. Known: HRC_EXT_HOST_INFO, HRC_EXT_STREAMING,
   * HRC_EXT_FRAMES, HRC_EXT_CELL. */
  const void* (*get_extension)(void* ctx, const char* id);
} hrc_host;

typedef struct hrc_plugin hrc_plugin;

/* World hooks: present (non-NULL hrc_plugin.world) iff kind is "hrc.world/1".
 * The world protocol (docs/architecture.md): virtual time advances only when the core is
 * quiescent; then the core asks every world for next_time, takes the minimum over
 * those and its own timers, and calls advance(t). All hooks are [world-thread]: each
 * world has a thread of its own (so the worlds of a cell step in parallel, and a physics
 * step never runs on the log's writer), and the core waits for each call to return; a
 * world may call propose/complete from inside them. */
typedef struct hrc_world {
  size_t size;

  /* [world-thread] A derived record the world subscribed to (action requests, verbal
   * messages), as a JSON object, `len` bytes; borrowed for the call only. */
  void (*deliver)(const hrc_plugin* self, const char* record_json, size_t len);

  /* [world-thread] Set *t to the earliest virtual time at which the world has something
   * scheduled and return nonzero; return 0 if nothing is scheduled. */
  int (*next_time)(const hrc_plugin* self, hrc_vtime* t);

  /* [world-thread] Virtual time is now `t`: propose/complete everything scheduled at
   * exactly `t` (before returning). Never called with t below an earlier advance. */
  void (*advance)(const hrc_plugin* self, hrc_vtime t);

  /* [world-thread] After a restart, before any other hook: the last recorded virtual
   * time and this world's own recorded events (a JSON array, `len` bytes), so it can
   * rebuild its schedule. */
  void (*resume)(const hrc_plugin* self, hrc_vtime last_vtime, const char* events_json, size_t len);
} hrc_world;

/* One plugin instance, owned by the plugin; the host releases it with destroy(). */
struct hrc_plugin {
  size_t size;
  void* plugin_data; /* the plugin's own; the host never reads it */

  /* [thread-safe] Begin action `action` (NUL-terminated, one of the descriptor's
   * actions) for request `id` with arguments `args_json` (a JSON object, `len` bytes,
   * borrowed for the call) and virtual deadline `deadline` (HRC_VTIME_NONE = none).
   * MUST return at once: long work goes to the plugin's own thread, which later calls
   * host->complete. It may also complete before returning. Returns HRC_OK, or an
   * error code, after which the host fails the request itself (do not also complete).
   * The host's watchdog marks the plugin unhealthy if this does not return in time. */
  hrc_status (*start_action)(const hrc_plugin* self, hrc_request_id id, const char* action,
                             const char* args_json, size_t len, hrc_vtime deadline);

  /* [thread-safe] Stop working on `id` if still running (deadline passed, operator
   * abort). Any later completion for it is discarded. May be NULL. */
  void (*cancel)(const hrc_plugin* self, hrc_request_id id);

  /* [core-thread] Release the instance. No call into it is in progress or follows;
   * the plugin's own threads must be joined before it returns. A world's destroy runs on
   * its [world-thread]. */
  void (*destroy)(const hrc_plugin* self);

  /* Kind "hrc.world/1" only, else NULL. Owned by the plugin, valid until destroy. */
  const hrc_world* world;

  /* --- ABI 1.1 (present when size > 48) --- */
  /* [thread-safe] The plugin's extension `id` ("name/revision"), or NULL if it offers no
   * such extension. May be NULL itself (offers none). The pointer stays valid until
   * destroy. Known: HRC_EXT_CLOCK, HRC_EXT_FRAMES_SINK, HRC_EXT_REPLAY. */
  const void* (*get_extension)(const hrc_plugin* self, const char* id);
};

/* ---- Extensions (ABI 1.1) ------------------------------------------------------------ */

/* Host side. Who this instance is: a library may be created more than once (two cameras,
 * see hrc_plugin_descriptor.max_instances), each instance with its own id and config
 * section. The strings are NUL-terminated, owned by the host, valid until destroy(). */
#define HRC_EXT_HOST_INFO "hrc.host-info/1"
typedef struct hrc_host_info {
  size_t size;
  const char* instance_id; /* "camera.left"; the descriptor's id for a single instance */
  const char* library_id;  /* the descriptor's id: "sim.camera" */
  const char* plugin_path; /* the library file as loaded (absolute) */
  uint32_t host_abi_major; /* the ABI the host speaks: HRC_ABI_MAJOR.HRC_ABI_MINOR */
  uint32_t host_abi_minor;
} hrc_host_info;

/* Host side. Streaming actions in virtual time (docs/plugins.md, "Streaming actions"). In
 * a cell with a world the core advances virtual time only when no request is in flight.
 * wait() declares that request `id` (pending, this instance's) now waits on the world:
 * for the next advance of virtual time (`until` = HRC_VTIME_NONE) or until virtual time
 * reaches `until` (> now). The core no longer waits for it when settling. When time
 * advances to t (after the worlds' advance(t)) the host calls this instance's
 * hrc_plugin_clock.advanced(t) once, and every request whose wait is over counts as in
 * flight again until the plugin completes it or calls wait() again. [any-thread].
 * Returns HRC_OK; HRC_E_NOT_FOUND (not pending), HRC_E_PERMISSION (another instance's),
 * HRC_E_INVALID_ARGUMENT (`until` not later than now), HRC_E_UNSUPPORTED (the instance
 * offers no HRC_EXT_CLOCK, or is a world). */
#define HRC_EXT_STREAMING "hrc.streaming/1"
typedef struct hrc_host_streaming {
  size_t size;
  hrc_status (*wait)(void* ctx, hrc_request_id id, hrc_vtime until);
} hrc_host_streaming;

/* Plugin side. [core-thread] Virtual time is now `t`: called once per advance, after the
 * worlds' advance(t), for an instance with a request whose wait is over. Complete each
 * such request or wait() on it again, here or from the plugin's own thread. */
#define HRC_EXT_CLOCK "hrc.clock/1"
typedef struct hrc_plugin_clock {
  size_t size;
  void (*advanced)(const hrc_plugin* self, hrc_vtime t);
} hrc_plugin_clock;

/* ---- Frames: hrc.frames/1 (docs/plugins.md, "Frames") ------------------------------------
 *
 * Camera frames travel through a ring of slots the host owns, one ring per camera, sized
 * once when the camera is added. A producer (a world rendering a camera, a camera driver)
 * acquires a free slot, writes the pixels into it and publishes it; every subscriber of
 * that camera then takes it (next), maps it (frame_get: the very bytes the producer wrote)
 * and releases it. Nothing is copied between producer and consumer.
 *
 * Frame ids: ((camera index + 1) << 48) | camera_frame, where the camera index is the
 * order of add_camera calls in this run (0 for the first) and camera_frame counts that
 * camera's publishes from 1. With cameras added in create() and frames published from
 * [world-thread] hooks, ids are the same in every run of one seed. They are unique within
 * one run of hrcd; after a restart they start again (the hash names the pixels).
 *
 * Virtual time (lockstep, the default): every subscriber gets every frame, and the core
 * does not advance virtual time while a subscriber has a frame it has not taken or has not
 * released. A subscriber that keeps one past the host's hang timeout (wall clock) is
 * counted as hung (like an unanswered request), logged, and the host releases the frame.
 * Under --realtime a subscriber's queue of untaken frames is bounded: a slow consumer
 * loses its OLDEST untaken frames, each loss counted per camera and subscriber (shown by
 * `hrcctl status`, recorded in the log as a frames_dropped record; docs/events.md). */

/* Which streams a camera has (hrc_camera_desc.streams). */
#define HRC_FRAME_STREAM_RGB 1u   /* rgb8 */
#define HRC_FRAME_STREAM_DEPTH 2u /* depth16, millimetres */

/* A camera: declared by its producer (add_camera), read back by anyone (camera). The
 * intrinsics, distortion and conventions are those of hrc_frame. */
typedef struct hrc_camera_desc {
  size_t size;
  const char* camera_id; /* unique per host: "head"; [A-Za-z0-9_.-], 1..64 chars */
  uint32_t width;        /* pixels, 1..16384 */
  uint32_t height;       /* pixels, 1..16384 */
  uint32_t streams;      /* HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH, at least one */
  uint32_t reserved;     /* 0 */
  double rate_hz;        /* nominal frame rate (informative: the producer sets the pace) */
  double fx, fy, cx, cy; /* pinhole intrinsics, pixels */
  double distortion[5];  /* plumb-bob k1 k2 p1 p2 k3 */
  /* Set by the host when read back with camera(): the producing instance's id and the
   * number of slots in the camera's ring. Ignored by add_camera. */
  const char* producer_id;
  uint32_t ring_slots;
  uint32_t reserved2; /* 0 */
} hrc_camera_desc;

/* A writable slot of a camera's ring, filled by acquire. Write the pixels, then publish
 * or abandon it; the pointers are valid until then. Strides as in hrc_frame. */
typedef struct hrc_frame_buffer {
  size_t size;
  uint64_t slot; /* opaque: pass it to publish or abandon */
  uint32_t width;
  uint32_t height;
  uint8_t* rgb;    /* NULL if the camera has no rgb stream */
  uint16_t* depth; /* NULL if the camera has no depth stream */
  uint32_t rgb_stride;
  uint32_t depth_stride;
} hrc_frame_buffer;

/* Host side: HRC_EXT_FRAMES. Every function is [any-thread] (the host serialises them
 * internally and never calls into a plugin from inside one); ids of cameras are
 * NUL-terminated. A camera belongs to the instance that added it: only it may acquire,
 * publish and abandon. */
#define HRC_EXT_FRAMES "hrc.frames/1"
typedef struct hrc_host_frames {
  size_t size;

  /* --- producer --- */
  /* [any-thread] Declare a camera (from create() or later; from create() for ids that are
   * the same in every run). The host allocates its ring now. HRC_E_INVALID_ARGUMENT for a
   * bad field (the host logs which), HRC_E_PERMISSION if another camera has this id. */
  hrc_status (*add_camera)(void* ctx, const hrc_camera_desc* desc);
  /* [any-thread] How many subscribers the camera has now (plugin instances and the host's
   * own, e.g. frame recording); 0 for an unknown camera. A world renders only when > 0. */
  uint32_t (*subscribers)(void* ctx, const char* camera_id);
  /* [any-thread] A free slot of this instance's camera to write a frame into (*out's size
   * set by the caller). HRC_E_UNAVAILABLE when every slot is still in use (the frame is
   * lost: the host counts it as a producer drop); HRC_E_NOT_FOUND for an unknown camera,
   * HRC_E_PERMISSION for another instance's. */
  hrc_status (*acquire)(void* ctx, const char* camera_id, hrc_frame_buffer* out);
  /* [any-thread] Publish an acquired slot: captured at virtual time `vtime` (not below the
   * camera's previous frame) with the camera at `pose` (16 doubles as in hrc_frame.pose;
   * NULL = identity). The host hashes the pixels and queues the frame to every subscriber;
   * the slot is no longer the producer's. Sets *frame_id (may be NULL). With no
   * subscriber the frame is dropped at once (still numbered). HRC_E_NOT_FOUND for a slot
   * not acquired by this instance, HRC_E_INVALID_ARGUMENT for a vtime going back. */
  hrc_status (*publish)(void* ctx, uint64_t slot, hrc_vtime vtime, const double* pose,
                        uint64_t* frame_id);
  /* [any-thread] Give an acquired slot back unpublished (no number is used). */
  hrc_status (*abandon)(void* ctx, uint64_t slot);

  /* --- consumer --- */
  /* [any-thread] Start receiving the camera's frames: each frame published from now on is
   * queued to this instance until it takes it. Subscribing twice is one subscription.
   * HRC_E_NOT_FOUND for an unknown camera (the host logs the known ones). */
  hrc_status (*subscribe)(void* ctx, const char* camera_id);
  /* [any-thread] Stop: frames queued and not taken are released; frames this instance
   * holds stay valid until it releases them. HRC_E_NOT_FOUND if not subscribed. */
  hrc_status (*unsubscribe)(void* ctx, const char* camera_id);
  /* [any-thread] Take the oldest frame of the camera queued for this instance: sets
   * *frame_id; the frame is held until frame_release. HRC_E_NOT_FOUND if none is queued,
   * HRC_E_PERMISSION if not subscribed. */
  hrc_status (*next)(void* ctx, const char* camera_id, uint64_t* frame_id);
  /* [any-thread] The same functions as hrc_host.frame_get / frame_release. */
  hrc_status (*frame_get)(void* ctx, uint64_t frame_id, hrc_frame* out);
  void (*frame_release)(void* ctx, uint64_t frame_id);
  /* [any-thread] Fill *out (size set by the caller) with camera `camera_id`; the strings
   * are host-owned, valid until destroy(). HRC_E_NOT_FOUND for an unknown camera. */
  hrc_status (*camera)(void* ctx, const char* camera_id, hrc_camera_desc* out);
  /* [any-thread] The id of camera number `index` (0, 1, ... in add_camera order), or NULL
   * past the last: to list the cameras. Host-owned, valid until destroy(). */
  const char* (*camera_at)(void* ctx, uint32_t index);
} hrc_host_frames;

/* Plugin side: HRC_EXT_FRAMES_SINK (optional). [core-thread] Frames of `camera_id` were
 * queued to this instance since the last call: called on the core thread after the
 * worlds' advance, before hrc.clock/1 advanced, once per camera with new frames. Take them
 * with next() here or from the plugin's own thread. A streaming action may instead just
 * call next() in advanced(t). */
#define HRC_EXT_FRAMES_SINK "hrc.frames-sink/1"
typedef struct hrc_plugin_frames_sink {
  size_t size;
  void (*frames_ready)(const hrc_plugin* self, const char* camera_id);
} hrc_plugin_frames_sink;

/* ---- Replay: hrc.replay/1 (docs/plugins.md, "Re-runnable actions") ---------------------
 *
 * Plugin side. The actions of this instance whose results `hrcctl replay --verify` may
 * re-run: it loads the recorded library file (SHA-256 checked against the run start),
 * creates the instance with the recorded config section, re-sends each recorded request of
 * these actions with its recorded id, args and deadline, and diffs the outcome and result
 * with the recorded action_result. In that replay mode there is no world and virtual time
 * does not advance: now_vtime() is the virtual time of the step that issued the request.
 * Declare an action only if its outcome and result are a function of the config section,
 * the cell description, the request's args and deadline and that virtual time: no wall
 * clock, no unseeded randomness, no thread-count-dependent reductions, no state carried
 * from an earlier request that changes a result (a restart of hrcd loses such state and
 * the log cannot say so). hrcd reads this once, after create, and records the list in
 * the run start ("rerun" of each plugin entry); entries it does not offer are ignored.
 * A world's declaration is ignored (a world's answers are scheduled in virtual time). */
#define HRC_EXT_REPLAY "hrc.replay/1"
typedef struct hrc_plugin_replay {
  size_t size;
  const char* const* actions; /* NULL-terminated action names; static or valid until destroy */
} hrc_plugin_replay;

/* ---- The cell description: hrc.cell/1 (docs/plugins.md, "The cell description") -------
 *
 * Host side. The cell's description (docs/cell.md: agents, objects, locations, tasks,
 * robots with their URDF text, scene primitives, cameras) as hrcd loaded it once from the
 * cell file and recorded it in the run start: its canonical JSON, which a plugin parses
 * with the cell library (cell/cell.h, hrc::cell::FromJsonText, linked statically). Under
 * `hrcctl replay` the host serves the recorded bytes, so a plugin that takes its cell from
 * here never reads a cell file. A host that does not offer this (NULL) is older: the
 * plugin may then read its files itself. [any-thread]; the bytes are NUL-terminated, owned
 * by the host, valid until destroy() returns. */
#define HRC_EXT_CELL "hrc.cell/1"
typedef struct hrc_host_cell {
  size_t size;
  /* The description's canonical JSON (an object, `*len` bytes). */
  const char* (*description)(void* ctx, size_t* len);
  /* Lower-case hex SHA-256 of those bytes (64 characters), as the run start records it. */
  const char* (*sha256)(void* ctx);
} hrc_host_cell;

/* What hrc_plugin_entry returns: static data, valid while the library is loaded. */
typedef struct hrc_plugin_descriptor {
  size_t size;
  uint32_t abi_major;  /* HRC_ABI_MAJOR the plugin was built against */
  uint32_t abi_minor;  /* HRC_ABI_MINOR the plugin was built against */
  const char* id;      /* unique, reverse-DNS-ish: "hrc.speech.console" */
  const char* version; /* the plugin's own version: "0.1.0" */
  const char* kind;    /* one of HRC_KIND_* */
  /* NULL-terminated lists (a NULL pointer = empty list). */
  const char* const* event_types; /* input event types it may propose: "observation" */
  const char* const* actions;     /* action names it offers: "speech.say" */
  const char* description;        /* one line for `hrcctl plugins`; may be NULL */

  /* [core-thread] Create an instance. `host` outlives it. Returns NULL on failure,
   * after logging the reason through host->log. Called once per load, or (ABI 1.1) once
   * per configured instance, up to max_instances times. */
  const hrc_plugin* (*create)(const hrc_host* host);

  /* --- ABI 1.1 (present when size > 72; a 1.0 descriptor keeps one instance) --- */
  /* [core-thread] Called once per load, before the first create, with the library's path;
   * a status other than HRC_OK refuses the load (there is no host to log through yet: the
   * host names the file and the status). May be NULL. */
  hrc_status (*init)(const char* plugin_path);
  /* [core-thread] Called once, after the last instance's destroy (only if init succeeded
   * or is NULL). May be NULL. */
  void (*deinit)(void);
  /* How many instances create() may make (the cell's `instance_of:` sections, see
   * docs/plugins.md, "Instances"). 0 or 1: one. */
  uint32_t max_instances;
  uint32_t reserved; /* 0 */
} hrc_plugin_descriptor;

/* The only exported symbol of a plugin library. [core-thread]; may be called more than
 * once and must return the same pointer each time. */
typedef const hrc_plugin_descriptor* (*hrc_plugin_entry_fn)(void);
#define HRC_PLUGIN_ENTRY_SYMBOL "hrc_plugin_entry"
HRC_PLUGIN_EXPORT const hrc_plugin_descriptor* hrc_plugin_entry(void);

#ifdef __cplusplus
}
#endif

#endif /* HRC_PLUGIN_H_ */
