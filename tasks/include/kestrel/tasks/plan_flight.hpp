// What a Plan means for the push-button mission: the path the vehicle flies (east, north, up metres
// from the planned home), its take-off height and speed, the survey area and camera swath for
// coverage, the structure to orbit, and the geofence zones and rally points in the same frame. A
// plan Kestrel cannot fly as written (a take-off or landing away from home, items after the return,
// a path leaving an inclusion zone or entering an exclusion zone) throws PlanError naming the item.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/tasks/plan.hpp"

namespace kestrel::tasks {

struct FenceZone {
  std::vector<Eigen::Vector2d> polygon_en;  ///< empty for a circle
  Eigen::Vector2d center_en = Eigen::Vector2d::Zero();
  double radius_m = 0;
  bool inclusion = true;
  bool contains(const Eigen::Vector2d& en) const;
};

struct PlanFlight {
  gis::LatLonAlt home;                       ///< planned home; alt_m above mean sea level
  double takeoff_alt_m = 0;                  ///< height above home after take-off
  double speed_mps = 0;                      ///< along the path
  std::string kind;                          ///< "survey", "structure" or "waypoints" (what the path mostly is)
  std::vector<Eigen::Vector3d> path_enu_m;   ///< the whole path, in order
  std::vector<Eigen::Vector2d> survey_polygon_en;  ///< the first survey's polygon, or empty
  double survey_alt_m = 0;
  double line_spacing_m = 0;                 ///< the first survey's (AdjustedFootprintSide)
  double swath_m = 0;                        ///< ground footprint across track (no overlap), for coverage
  std::vector<Eigen::Vector2d> structure_en; ///< the first structure's footprint, or empty
  std::vector<double> layer_alts_m;          ///< its layers, in the order flown
  double facade_distance_m = 0;
  double structure_bottom_m = 0, structure_top_m = 0;  ///< its facade band (ScanBottomAlt, StructureHeight)
  double structure_side_m = 0, structure_frontal_m = 0;  ///< its camera's footprint on the facade
  std::vector<FenceZone> fence;
  std::vector<Eigen::Vector2d> rally_en;
};

/// `alt_m`/`speed_mps` override the plan's survey height and speed when given. Throws PlanError.
PlanFlight plan_flight(const Plan& plan, const std::string& source, std::optional<double> alt_m = {},
                       std::optional<double> speed_mps = {});

/// The orbit around a structure footprint at `distance_m` from every facade: each edge moved outward,
/// neighbours intersected (mitred corners), as an open ring in the footprint's vertex order.
std::vector<Eigen::Vector2d> offset_polygon(const std::vector<Eigen::Vector2d>& polygon_en, double distance_m);

}  // namespace kestrel::tasks
