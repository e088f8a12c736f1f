// Graphviz DOT export of a chart: compound and parallel states as clusters (parallel regions dashed),
// initial states marked, transitions labelled "event [cond]". States in `active` (e.g. one trace
// step's configuration) are filled. A whole run can be drawn on the chart: states it visited are
// tinted and the transitions it took are drawn bold, labelled with how often they were taken.
#pragma once

#include <string>
#include <vector>

#include "kestrel/hcsm/chart.hpp"

namespace kestrel::hcsm {

std::string to_dot(const Chart& chart, const std::vector<std::string>& active = {});

/// What a trace says about a run, for drawing it on the chart.
struct DotRun {
  std::vector<std::string> active;   // filled (e.g. the last configuration)
  std::vector<std::string> visited;  // tinted: every state entered
  /// Transitions taken, keyed "source|target target|event" (event: the descriptor list as written,
  /// as trace records hold it), with how often.
  std::vector<std::pair<std::string, int>> taken;
};
std::string to_dot(const Chart& chart, const DotRun& run);
/// The key of a taken transition in DotRun::taken.
std::string dot_transition_key(const std::string& source, const std::vector<std::string>& targets,
                               const std::string& event);

}  // namespace kestrel::hcsm
