// Graphviz DOT export of a chart: compound and parallel states as clusters (parallel regions dashed),
// initial states marked, transitions labelled "event [cond]". States in `active` (e.g. one trace
// step's configuration) are filled.
#pragma once

#include <string>
#include <vector>

#include "kestrel/hcsm/chart.hpp"

namespace kestrel::hcsm {

std::string to_dot(const Chart& chart, const std::vector<std::string>& active = {});

}  // namespace kestrel::hcsm
