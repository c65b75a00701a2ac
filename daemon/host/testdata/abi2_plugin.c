/* daemon/host/testdata/abi2_plugin.c — a plain-C plugin that claims plugin ABI 2.3, so
 * the host must refuse it naming both versions. Also shows the ABI used from C. */
#include "hrc/plugin.h"

static const hrc_plugin* create(const hrc_host* host) {
  (void)host;
  return NULL; /* never reached: the host refuses the descriptor first */
}

static const char* const kActions[] = {"future.thing", NULL};

static const hrc_plugin_descriptor kDescriptor = {sizeof(hrc_plugin_descriptor),
                                                  2,
                                                  3,
                                                  "test.future",
                                                  "9.0.0",
                                                  HRC_KIND_MOTION,
                                                  NULL,
                                                  kActions,
                                                  "a plugin from a future ABI",
                                                  create,
                                                  NULL,
                                                  NULL,
                                                  0,
                                                  0};

HRC_PLUGIN_EXPORT const hrc_plugin_descriptor* hrc_plugin_entry(void) { return &kDescriptor; }
