// Making and changing plans: a QGroundControl plan for an operator's area (take-off, one survey with
// its transects expanded as QGC does, return to launch), a survey's transects re-expanded after its
// height or spacing changed, and a whole plan moved to another height or speed.
#pragma once

#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/plan.hpp"

namespace kestrel::tasks {

struct SurveySettings {
  double alt_m = 30;             ///< height above home
  double speed_mps = 8;          ///< the vehicle's speed (hoverSpeed)
  double line_spacing_m = 20;    ///< AdjustedFootprintSide
  double footprint_frontal_m = 20;
  std::optional<double> angle_deg;  ///< default: along the polygon's longest edge
  double turnaround_m = 0;
};

/// Take-off at `home` to the survey height, the survey of `area`, return to launch. `home.alt_m` is
/// written as the planned home's altitude above mean sea level.
Plan plan_from_area(const Area& area, const gis::LatLonAlt& home, const SurveySettings& settings);

/// Replaces the survey's Items and VisualTransectPoints with its transects (plan_transects with its
/// angle, spacing, turnaround, entry and alternation) at its DistanceToSurface, seen from `home`.
void expand_survey(SurveyItem& survey, const gis::LatLonAlt& home);

/// Every take-off, waypoint and survey at `alt_m` above home (surveys re-expanded).
void set_plan_altitude(Plan& plan, double alt_m);
/// The speed the vehicle flies (hoverSpeed or cruiseSpeed, and every DO_CHANGE_SPEED).
void set_plan_speed(Plan& plan, double speed_mps);
/// doJumpId 1, 2, ... over the simple items in order, nested survey items included (as QGC numbers them).
void renumber_items(Plan& plan);

}  // namespace kestrel::tasks
