/* daemon/host/abi_headers_c11_test.c — hrc/plugin.h compiles as strict C11 (-std=c11
 * -Wall -Wextra -Wpedantic -Werror) and its structs have the layout the ABI promises:
 * `size` first in every struct, request ids passed by value. Also drives a descriptor and
 * instance written in C through a fake host, the way the real host calls them, and the
 * hrc.frames/1 structs used from C (a producer and a consumer against a fake table). */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "abi_golden_offsets.h" /* every field's offset, fixed (api/abi_golden_offsets.h) */
#include "hrc/plugin.h"

_Static_assert(offsetof(hrc_plugin_descriptor, size) == 0, "descriptor starts with size");
_Static_assert(offsetof(hrc_host, size) == 0, "host starts with size");
_Static_assert(offsetof(hrc_plugin, size) == 0, "plugin starts with size");
_Static_assert(offsetof(hrc_world, size) == 0, "world starts with size");
_Static_assert(offsetof(hrc_frame, size) == 0, "frame starts with size");
_Static_assert(sizeof(hrc_request_id) == 16, "request id is two u64-aligned words");
_Static_assert(HRC_ABI_MAJOR == 1, "this test is for ABI 1");

static int g_completions;
static hrc_request_id g_last_id;
static char g_last_json[64];

static hrc_status fake_complete(void* ctx, hrc_request_id id, hrc_outcome outcome, const char* json,
                                size_t len, hrc_vtime vtime) {
  (void)ctx;
  (void)vtime;
  if (outcome != HRC_OUTCOME_OK || len >= sizeof g_last_json) return HRC_E_INVALID_ARGUMENT;
  memcpy(g_last_json, json, len);
  g_last_json[len] = '\0';
  g_last_id = id;
  ++g_completions;
  return HRC_OK;
}
static hrc_vtime fake_now(void* ctx) {
  (void)ctx;
  return 42;
}

/* A C plugin instance. */
static const hrc_host* g_host;
static hrc_status c_start(const hrc_plugin* self, hrc_request_id id, const char* action,
                          const char* args, size_t len, hrc_vtime deadline) {
  (void)self;
  (void)action;
  (void)deadline;
  return g_host->complete(g_host->ctx, id, HRC_OUTCOME_OK, args, len,
                          g_host->now_vtime(g_host->ctx));
}
static void c_destroy(const hrc_plugin* self) { (void)self; }
static const hrc_plugin kInstance = {sizeof(hrc_plugin), NULL, c_start, NULL,
                                     c_destroy,          NULL, NULL};
static const hrc_plugin* c_create(const hrc_host* host) {
  g_host = host;
  return &kInstance;
}
static const char* const kActions[] = {"c.echo", NULL};
static const hrc_plugin_descriptor kDesc = {sizeof(hrc_plugin_descriptor),
                                            HRC_ABI_MAJOR,
                                            HRC_ABI_MINOR,
                                            "test.c",
                                            "1.0.0",
                                            HRC_KIND_SPEECH,
                                            NULL,
                                            kActions,
                                            NULL,
                                            c_create,
                                            NULL,
                                            NULL,
                                            0,
                                            0};

/* hrc.frames/1 spelled in C: a fake host table with one slot, a producer that declares a
 * camera, writes a frame and publishes it, and a consumer that takes and maps it. */
static uint8_t g_rgb[2 * 3 * 4];
static uint16_t g_depth[2 * 4];
static hrc_frame_buffer g_slot_buf;
static uint64_t g_published;
static hrc_status ff_add(void* ctx, const hrc_camera_desc* d) {
  (void)ctx;
  return (d->width == 4 && d->height == 2 && d->streams == 3u) ? HRC_OK : HRC_E_INVALID_ARGUMENT;
}
static uint32_t ff_subs(void* ctx, const char* cam) {
  (void)ctx;
  return strcmp(cam, "head") == 0 ? 1u : 0u;
}
static hrc_status ff_acquire(void* ctx, const char* cam, hrc_frame_buffer* out) {
  (void)ctx;
  (void)cam;
  g_slot_buf.size = sizeof g_slot_buf;
  g_slot_buf.slot = 9;
  g_slot_buf.width = 4;
  g_slot_buf.height = 2;
  g_slot_buf.rgb = g_rgb;
  g_slot_buf.depth = g_depth;
  g_slot_buf.rgb_stride = 12;
  g_slot_buf.depth_stride = 8;
  if (out->size < sizeof g_slot_buf) return HRC_E_INVALID_ARGUMENT;
  *out = g_slot_buf;
  return HRC_OK;
}
static hrc_status ff_publish(void* ctx, uint64_t slot, hrc_vtime t, const double* pose,
                             uint64_t* id) {
  (void)ctx;
  (void)t;
  (void)pose;
  if (slot != 9) return HRC_E_NOT_FOUND;
  g_published = ((uint64_t)1 << 48) | 1u;
  if (id) *id = g_published;
  return HRC_OK;
}
static hrc_status ff_next(void* ctx, const char* cam, uint64_t* id) {
  (void)ctx;
  (void)cam;
  if (!g_published) return HRC_E_NOT_FOUND;
  *id = g_published;
  return HRC_OK;
}
static hrc_status ff_get(void* ctx, uint64_t id, hrc_frame* out) {
  (void)ctx;
  if (id != g_published || out->size < HRC_GOLDEN_V1_0_FRAME_SIZE) return HRC_E_NOT_FOUND;
  out->frame_id = id;
  out->width = 4;
  out->height = 2;
  out->rgb = g_rgb;
  out->depth = g_depth;
  if (out->size >= sizeof(hrc_frame)) {
    out->camera_id = "head";
    out->rgb_stride = 12;
    out->depth_stride = 8;
    out->camera_frame = 1;
  }
  return HRC_OK;
}
static const hrc_host_frames kFakeFrames = {sizeof(hrc_host_frames),
                                            ff_add,
                                            ff_subs,
                                            ff_acquire,
                                            ff_publish,
                                            NULL,
                                            NULL,
                                            NULL,
                                            ff_next,
                                            ff_get,
                                            NULL,
                                            NULL,
                                            NULL};
static const void* fake_get_extension(void* ctx, const char* id) {
  (void)ctx;
  return strcmp(id, HRC_EXT_FRAMES) == 0 ? &kFakeFrames : NULL;
}

#define CHECK(c)                                              \
  do {                                                        \
    if (!(c)) {                                               \
      fprintf(stderr, "%s:%d: %s\n", __FILE__, __LINE__, #c); \
      return 1;                                               \
    }                                                         \
  } while (0)

int main(void) {
  hrc_host host;
  memset(&host, 0, sizeof host);
  host.size = sizeof host;
  host.complete = fake_complete;
  host.now_vtime = fake_now;
  CHECK(kDesc.size >= offsetof(hrc_plugin_descriptor, create) + sizeof(void*));
  CHECK(strcmp(kDesc.kind, "hrc.speech/1") == 0);
  const hrc_plugin* p = kDesc.create(&host);
  CHECK(p != NULL && p->size == sizeof(hrc_plugin) && p->world == NULL);
  hrc_request_id id = {7, 2, 0};
  CHECK(p->start_action(p, id, "c.echo", "{\"x\":1}", 7, HRC_VTIME_NONE) == HRC_OK);
  CHECK(g_completions == 1);
  CHECK(g_last_id.seq == 7 && g_last_id.index == 2);
  CHECK(strcmp(g_last_json, "{\"x\":1}") == 0);
  p->destroy(p);

  host.get_extension = fake_get_extension;
  const hrc_host_frames* fr = (const hrc_host_frames*)host.get_extension(host.ctx, HRC_EXT_FRAMES);
  CHECK(fr != NULL && fr->size == sizeof(hrc_host_frames));
  hrc_camera_desc cam;
  memset(&cam, 0, sizeof cam);
  cam.size = sizeof cam;
  cam.camera_id = "head";
  cam.width = 4;
  cam.height = 2;
  cam.streams = HRC_FRAME_STREAM_RGB | HRC_FRAME_STREAM_DEPTH;
  cam.fx = cam.fy = 525.0;
  CHECK(fr->add_camera(host.ctx, &cam) == HRC_OK);
  CHECK(fr->subscribers(host.ctx, "head") == 1u);
  hrc_frame_buffer buf;
  memset(&buf, 0, sizeof buf);
  buf.size = sizeof buf;
  CHECK(fr->acquire(host.ctx, "head", &buf) == HRC_OK);
  for (uint32_t y = 0; y < buf.height; ++y) {
    memset(buf.rgb + (size_t)y * buf.rgb_stride, (int)(y + 1), (size_t)buf.width * 3);
    for (uint32_t x = 0; x < buf.width; ++x) {
      ((uint16_t*)((uint8_t*)buf.depth + (size_t)y * buf.depth_stride))[x] = (uint16_t)(1000 + x);
    }
  }
  static const double kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  uint64_t fid = 0;
  CHECK(fr->publish(host.ctx, buf.slot, 33333333, kIdentity, &fid) == HRC_OK);
  CHECK((fid >> 48) == 1u);
  uint64_t taken = 0;
  CHECK(fr->next(host.ctx, "head", &taken) == HRC_OK && taken == fid);
  hrc_frame f;
  memset(&f, 0, sizeof f);
  f.size = sizeof f;
  CHECK(fr->frame_get(host.ctx, taken, &f) == HRC_OK);
  CHECK(f.rgb == g_rgb && f.depth == g_depth); /* the producer's buffer, no copy */
  CHECK(f.rgb[f.rgb_stride] == 2 && f.depth[1] == 1001 && strcmp(f.camera_id, "head") == 0);
  hrc_frame old10; /* a 1.0 reader: 48 bytes, nothing past them written */
  memset(&old10, 0xAB, sizeof old10);
  old10.size = HRC_GOLDEN_V1_0_FRAME_SIZE;
  CHECK(fr->frame_get(host.ctx, taken, &old10) == HRC_OK && old10.camera_frame != 1u);
  printf("abi_headers_c11: ok\n");
  return 0;
}
