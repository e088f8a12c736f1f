// A 3D path for the path-following mode: the waypoints joined by straight legs whose corners are
// blended with quadratic Bezier arcs (a G1-continuous piecewise-polynomial spline), sampled by arc
// length with tangent and curvature, and a speed profile: at most the cruise speed, at most
// sqrt(a_lat/curvature) in curves, and decelerations no harder than a_long so that the vehicle stops
// at the end. Paths are values; the follower keeps its own progress along them.
//
// Building one costs time and memory in proportion to its samples, and it is built in the control
// loop when a follow_path command starts, so the samples are bounded: at most kMaxSamples
// (1.8 MB, about 0.6 ms to build), the spacing growing beyond `ds_m` for paths longer than that
// allows (a 4 km path keeps 0.25 m), and at most kMaxWaypoints waypoints (each corner takes at
// least four samples).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace kestrel::kernel {

struct PathLimits {
  double cruise_speed_mps = 5;
  double lateral_accel_mps2 = 2.0;
  double long_accel_mps2 = 1.5;
  double corner_blend_m = 6.0;  ///< at most this far from a waypoint the corner is rounded
  double min_speed_mps = 0.8;
};

struct PathSample {
  double s_m = 0;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();
  Eigen::Vector3d curvature = Eigen::Vector3d::Zero();  ///< dT/ds (points to the centre of the turn)
  double speed_mps = 0;
};

class SplinePath {
 public:
  static constexpr size_t kMaxSamples = 20'000;
  static constexpr size_t kMaxWaypoints = 2'000;  ///< each takes 5 samples at most, whatever the spacing
  /// Needs two to kMaxWaypoints distinct waypoints (throws std::invalid_argument otherwise).
  SplinePath(const std::vector<Eigen::Vector3d>& waypoints, const PathLimits& limits, double ds_m = 0.25);
  double length_m() const { return samples_.back().s_m; }
  /// The spacing of the samples used (ds_m, or wider for a long path).
  double spacing_m() const { return ds_; }
  const std::vector<PathSample>& samples() const { return samples_; }
  /// Index of the sample closest to `p`, searched forward (and a little back) from `hint`.
  size_t closest(const Eigen::Vector3d& p, size_t hint) const;
  /// The path position at arc length s (linear between samples).
  Eigen::Vector3d at(double s_m) const;
  /// Distance from `p` to the path (global search; for tests and checks).
  double distance_to(const Eigen::Vector3d& p) const;

 private:
  std::vector<PathSample> samples_;
  double ds_;
};

}  // namespace kestrel::kernel
