/* daemon/host/testdata/abi10_plugin.c — a plugin binary exactly as ABI 1.0 wrote it, for the
 * backward-compatibility test of ABI 1.1 (docs/plugins.md, "ABI 1.1"). It does not include
 * hrc/plugin.h: it defines the 1.0 structs itself, frozen (a 48-byte hrc_plugin, a 72-byte
 * descriptor, an 80-byte hrc_host as it reads it), so that growing the header cannot
 * change this binary. Each of its structs is followed in memory by a poison pointer where
 * 1.1 appended a field: a host that read past `size` would call it and crash.
 * Action v10.echo answers ok with its arguments; v10.size answers the size of the hrc_host
 * the host gave it ({"host_size": n}). */
#include <stddef.h>
#include <stdint.h>

typedef int64_t v10_vtime;
typedef int32_t v10_status;
typedef struct v10_request_id {
  uint64_t seq;
  uint32_t index;
  uint32_t reserved;
} v10_request_id;

typedef struct v10_host {
  size_t size;
  void* ctx;
  v10_status (*propose)(void*, const char*, const char*, size_t, v10_vtime);
  v10_status (*complete)(void*, v10_request_id, int32_t, const char*, size_t, v10_vtime);
  void (*log)(void*, int32_t, const char*, size_t);
  const char* (*config)(void*, size_t*);
  v10_vtime (*now_vtime)(void*);
  int (*is_cancelled)(void*, v10_request_id);
  v10_status (*frame_get)(void*, uint64_t, void*);
  void (*frame_release)(void*, uint64_t);
} v10_host;

typedef struct v10_plugin v10_plugin;
struct v10_plugin {
  size_t size;
  void* plugin_data;
  v10_status (*start_action)(const v10_plugin*, v10_request_id, const char*, const char*, size_t,
                             v10_vtime);
  void (*cancel)(const v10_plugin*, v10_request_id);
  void (*destroy)(const v10_plugin*);
  const void* world;
};

typedef struct v10_descriptor {
  size_t size;
  uint32_t abi_major;
  uint32_t abi_minor;
  const char* id;
  const char* version;
  const char* kind;
  const char* const* event_types;
  const char* const* actions;
  const char* description;
  const v10_plugin* (*create)(const v10_host*);
} v10_descriptor;

_Static_assert(sizeof(v10_plugin) == 48, "ABI 1.0 hrc_plugin is 48 bytes");
_Static_assert(sizeof(v10_descriptor) == 72, "ABI 1.0 descriptor is 72 bytes");
_Static_assert(sizeof(v10_host) == 80, "ABI 1.0 hrc_host is 80 bytes");

static const v10_host* g_host;

static int streq(const char* a, const char* b) {
  while (*a && *a == *b) {
    ++a;
    ++b;
  }
  return *a == *b;
}

static v10_status start(const v10_plugin* self, v10_request_id id, const char* action,
                        const char* args, size_t len, v10_vtime deadline) {
  (void)self;
  (void)deadline;
  if (streq(action, "v10.size")) {
    char buf[64];
    /* {"host_size":N} without printf: N < 1000 */
    size_t n = g_host->size, k = 0;
    const char* pre = "{\"host_size\":";
    while (pre[k]) {
      buf[k] = pre[k];
      ++k;
    }
    if (n >= 100) buf[k++] = (char)('0' + (n / 100) % 10);
    if (n >= 10) buf[k++] = (char)('0' + (n / 10) % 10);
    buf[k++] = (char)('0' + n % 10);
    buf[k++] = '}';
    return g_host->complete(g_host->ctx, id, 0, buf, k, g_host->now_vtime(g_host->ctx));
  }
  return g_host->complete(g_host->ctx, id, 0, args, len, g_host->now_vtime(g_host->ctx));
}

static void destroy(const v10_plugin* self) { (void)self; }

/* The instance, then where 1.1 put get_extension: poison. */
static const struct {
  v10_plugin p;
  const void* poison;
} kInstance = {{sizeof(v10_plugin), NULL, start, NULL, destroy, NULL}, (const void*)0x1};

static const v10_plugin* create(const v10_host* host) {
  g_host = host;
  return &kInstance.p;
}

static const char* const kActions[] = {"v10.echo", "v10.size", NULL};

/* The descriptor, then where 1.1 put init, deinit and max_instances: poison. */
static const struct {
  v10_descriptor d;
  const void* poison_init;
  const void* poison_deinit;
  uint32_t poison_max;
} kDescriptor = {{sizeof(v10_descriptor), 1, 0, "test.v10", "1.0.0", "hrc.speech/1", NULL, kActions,
                  "a plugin built against ABI 1.0", create},
                 (const void*)0x1,
                 (const void*)0x1,
                 7};

__attribute__((visibility("default"))) const v10_descriptor* hrc_plugin_entry(void) {
  return &kDescriptor.d;
}
