// Test helpers shared by the mission scenarios: the shipped chart's configuration and one flight in
// virtual time with its trace kept as text.
#pragma once

#include <sstream>
#include <string>

#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/tasks/mission.hpp"

namespace kestrel::tasks::testing {

/// The default mission flown by tasks/charts/push_button_mission.scxml.
inline MissionConfig shipped_chart_config() {
  MissionConfig c;
  c.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  return c;
}

/// Flies `c` in lockstep virtual time; the chart's trace (JSON lines) into `trace_text` when given.
inline MissionResult fly(const MissionConfig& c, std::string* trace_text = nullptr) {
  std::ostringstream trace;
  hcsm::JsonlTraceSink sink(trace);
  kernel::VirtualClock clock;
  auto r = run_mission(c, clock, &sink);
  if (trace_text) *trace_text = trace.str();
  return r;
}

}  // namespace kestrel::tasks::testing
