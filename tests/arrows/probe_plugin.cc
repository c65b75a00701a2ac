// tests/arrows/probe_plugin.cc — built only by the `arrows_compiler_*` tests
// (tests/arrows.cmake): a plugin-side source that links what a plugin or a world may link
// (hrc_api, hrc_cell). With ARROWS_PROBE_CROSS it also includes a daemon header, which must
// not compile: the libraries a plugin links do not export the repository root
// (docs/architecture.md, "Parts and arrows").
#include "cell/cell.h"
#include "hrc/plugin.h"
#ifdef ARROWS_PROBE_CROSS
#include "daemon/host/frames.h"
#endif

int ArrowsProbe() { return HRC_ABI_MAJOR; }
