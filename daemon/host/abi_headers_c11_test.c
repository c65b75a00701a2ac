/* daemon/host/abi_headers_c11_test.c — hrc/plugin.h compiles as strict C11 (-std=c11
 * -Wall -Wextra -Wpedantic -Werror) and its structs have the layout the ABI promises:
 * `size` first in every struct, request ids passed by value. Also drives a descriptor and
 * instance written in C through a fake host, the way the real host calls them. */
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
  printf("abi_headers_c11: ok\n");
  return 0;
}
