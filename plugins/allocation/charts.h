// plugins/allocation/charts.h — SVG charts of an assembly run: the Gantt chart (paper 001
// Fig. 8: one lane per agent, tasks as bars, parallel branches visible as overlapping
// bars in different lanes) and the worker's workload over time with the limit line
// (Fig. 9). Pure string builders; deterministic output (fixed number formatting).
#pragma once

#include <string>
#include <vector>

#include "plugins/allocation/sim.h"

namespace hrc::alloc {

std::string GanttSvg(const std::vector<std::string>& agents, const std::vector<GanttBar>& bars,
                     const std::string& title);

// Plots W(t) of Eq. 5 (and X(t) dashed when show_excess) with the line W = 0, which is
// where the running mean of E crosses E_L; and E(t) with the limit line E_L.
std::string WorkloadSvg(const std::vector<WorkloadPoint>& curve, double limit,
                        const std::string& title, bool show_excess);

}  // namespace hrc::alloc
