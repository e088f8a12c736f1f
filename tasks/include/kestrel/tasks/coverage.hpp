// Area coverage planning (the thesis' area-coverage task, section 2.3.3): a boustrophedon
// ("lawnmower") path over a polygon in local metres, with swath spacing from the camera footprint,
// and a coverage analysis of a flown path.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace kestrel::tasks {

/// A downward camera: across-track field of view and the overlap wanted between adjacent swaths.
struct CameraFootprint {
  double fov_across_deg = 50.0;
  double overlap = 0.2;  ///< fraction in [0, 0.9]
  /// Width of the ground strip seen from `alt_m` over flat ground.
  double swath_width_m(double alt_m) const;
  /// Spacing between adjacent scan lines.
  double line_spacing_m(double alt_m) const;
};

/// Lawnmower path over `polygon_en` (east, north metres; open ring, convex or not). Lines run
/// parallel to the polygon's longest edge, spaced `spacing_m` apart, the first and last half a
/// spacing inside the boundary; consecutive lines alternate direction. For a non-convex polygon each
/// line spans its outermost crossings. Returns the waypoints (east, north) in flight order, starting
/// at the line end nearest `start_en`.
std::vector<Eigen::Vector2d> plan_lawnmower(const std::vector<Eigen::Vector2d>& polygon_en, double spacing_m,
                                            const Eigen::Vector2d& start_en);

/// Options of a survey's transects (QGroundControl's survey item).
struct TransectOptions {
  double angle_deg = 0;       ///< direction of the transects, degrees clockwise from north
  double turnaround_m = 0;    ///< straight extension past the polygon at both ends of each transect
  int entry_location = 0;     ///< 0..3: bit 0 flies the first transect backwards, bit 1 starts from the last
  bool alternate = false;     ///< fly every other transect, then the skipped ones on the way back
};

/// Transects over `polygon_en` along `options.angle_deg`, spaced evenly and never more than
/// `spacing_m` apart (the first and last half a spacing inside), each extended by the turnaround
/// distance, in flight order with alternating direction. Throws std::invalid_argument on bad options.
std::vector<Eigen::Vector2d> plan_transects(const std::vector<Eigen::Vector2d>& polygon_en, double spacing_m,
                                            const TransectOptions& options);

/// The transect angle plan_lawnmower uses (its longest edge), degrees clockwise from north in [0, 180).
double lawnmower_angle_deg(const std::vector<Eigen::Vector2d>& polygon_en);

/// Fraction of the polygon's area seen by a swath of `swath_width_m` along `path_en`, measured on a
/// raster of `cell_m` cells.
double coverage_fraction(const std::vector<Eigen::Vector2d>& polygon_en,
                         const std::vector<Eigen::Vector2d>& path_en, double swath_width_m,
                         double cell_m = 1.0);

/// A flown path and the swath its camera sees along it.
struct SwathPath {
  std::vector<Eigen::Vector2d> path_en;
  double swath_width_m = 0;
};
/// The same over several paths (several UAVs, each its swath): the fraction of the polygon seen by any.
double coverage_fraction(const std::vector<Eigen::Vector2d>& polygon_en, const std::vector<SwathPath>& paths,
                         double cell_m = 1.0);

/// Polygon area (shoelace), absolute, in square metres.
double polygon_area_m2(const std::vector<Eigen::Vector2d>& polygon_en);
/// Distance from p to the polygon's boundary (its nearest edge), metres.
double distance_to_polygon_m(const std::vector<Eigen::Vector2d>& polygon_en, const Eigen::Vector2d& p);
/// Whether point p is inside the polygon (even-odd rule).
bool point_in_polygon(const std::vector<Eigen::Vector2d>& polygon_en, const Eigen::Vector2d& p);

}  // namespace kestrel::tasks
