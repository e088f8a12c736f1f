// What a plan gives the mission's failsafes: its geofence zones (inclusion and exclusion polygons and
// circles) as the flight node's Geofence, enforced in flight (a breach is the chart's
// geofence.breach), and its rally points as return targets (the chart's return_rally goes to the
// nearest of home and them). The chart's reactions are in tasks/charts/push_button_mission.scxml.
#pragma once

#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace kestrel::tasks {

/// The plan's zones in the node's frame (north, east metres from home), no ceiling; disabled when
/// the plan has no fence. Throws PlanError (naming `source`) for zones the Geofence cannot hold.
kernel::Geofence geofence_of(const PlanFlight& flight, const std::string& source);

}  // namespace kestrel::tasks
