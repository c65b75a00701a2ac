// sim/render/example_scene.h — a fixed 29-primitive scene like the table cell's (floor,
// work table, tabletop with four sockets, four legs, a robot arm, a person with gloved hands,
// small parts), in the cell frame (z up, metres), for render_test and bench/render_bench:
// both measure and check the renderer on the same scene.
#pragma once

#include "sim/render/scene.h"

namespace hrc::sim {

Scene ExampleTableCell();

}  // namespace hrc::sim
