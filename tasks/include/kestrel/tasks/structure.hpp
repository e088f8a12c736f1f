// Building inspection (thesis 2.3.2): a structure to inspect — its footprint (east, north metres from
// home) and the band of its facades to cover — the camera that looks at it, where the pan-tilt unit
// points to hold the camera on the facade nearest the vehicle, and the coverage of the facades.
// Light on purpose: mission.hpp includes it.
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

namespace kestrel::tasks {

struct Structure {
  std::vector<Eigen::Vector2d> footprint_en;  ///< open ring, at least 3 vertices
  double bottom_m = 0;                        ///< facade band to cover: heights above home
  double top_m = 10;
};

/// The facade camera: its fields of view and the farthest distance it resolves a facade at.
struct FacadeCamera {
  double hfov_deg = 30, vfov_deg = 30;
  double max_range_m = 120;
  double max_incidence_deg = 45;  ///< a cell counts when seen within this of its facade's normal
  /// A camera whose footprint at `distance_m` is `side_m` across and `frontal_m` up, plus `margin`
  /// (a fraction: the overlap that a planned footprint leaves between neighbours).
  static FacadeCamera from_footprint(double side_m, double frontal_m, double distance_m, double margin = 0.1);
};

/// Pan and tilt (degrees; pan relative to the body's heading, tilt negative down) that point the
/// camera at the facade point nearest `pos_ned_m`, at the vehicle's height clamped to the band.
std::pair<double, double> facade_aim(const Structure& s, const Eigen::Vector3d& pos_ned_m, double yaw_rad);

struct FacadeCoverage {
  double fraction = 0;              ///< of every facade cell
  std::vector<double> per_facade;   ///< per footprint edge (edge i from vertex i to i + 1)
  std::size_t cells = 0;
};

/// One camera pose: where it is (north, east, down metres) and where it looks (yaw + pan, tilt).
struct CameraPose {
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  double azimuth_rad = 0, tilt_rad = 0;
};

/// Facade cells of `cell_m` (each edge x the band) seen from some pose: within range, inside both
/// fields of view, on the facade's outer side within max_incidence_deg of its normal (a grazing
/// view shows little of a facade), and with no other facade in the way (in plan view).
FacadeCoverage facade_coverage(const Structure& s, const std::vector<CameraPose>& poses, const FacadeCamera& camera,
                               double cell_m = 1.0);

}  // namespace kestrel::tasks
