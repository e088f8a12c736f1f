// Geofence: a polygon (local north/east metres around home) and a maximum height above home. A
// command is accepted only when its whole path — from where the vehicle is, through every leg, to
// where it ends — stays inside; in flight the estimate is checked every period (failsafe.hpp).
// Files are JSON: {"polygon":[[lat,lon],...], "max_alt_m": 120}, at most kMaxVertices vertices.
// A path is checked analytically — each leg against every polygon edge and the ceiling — so the
// cost is legs x vertices whatever the legs' length (no sampling along them).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::kernel {

class Geofence {
 public:
  static constexpr std::size_t kMaxVertices = 1000;
  Geofence() = default;  ///< disabled: everything is inside
  Geofence(std::vector<Eigen::Vector2d> polygon_ne_m, double max_alt_m);
  /// A regular 32-gon of `radius_m` around home.
  static Geofence circle(double radius_m, double max_alt_m);
  /// Reads a fence file; polygon vertices converted with `frame` (home). Throws std::runtime_error
  /// "file:line: message".
  static Geofence load(const std::filesystem::path& file, const gis::LocalFrame& frame);

  bool enabled() const { return !poly_.empty(); }
  double max_alt_m() const { return max_alt_; }
  const std::vector<Eigen::Vector2d>& polygon_ne_m() const { return poly_; }
  bool contains(const Eigen::Vector3d& ned_m) const;
  /// Checks the polyline through `points_ned_m`: its first point inside, no leg crossing or touching
  /// an edge of the polygon, no point above the ceiling (a leg is straight, so its ends bound its
  /// height). Returns the reason it leaves the fence (leg, and where), or nullopt when it stays in.
  std::optional<std::string> check_path(const std::vector<Eigen::Vector3d>& points_ned_m) const;

 private:
  bool inside_2d(const Eigen::Vector2d& ne) const;
  std::vector<Eigen::Vector2d> poly_;
  double max_alt_ = 1e9;
};

}  // namespace kestrel::kernel
