// Geofence: zones in local north/east metres around home — inclusion and exclusion polygons and
// circles — and a maximum height above home. A point is inside when it is below the ceiling, inside
// some inclusion zone (when there is one) and outside every exclusion zone. A command is accepted only
// when its whole path — from where the vehicle is, through every leg, to where it ends — stays inside;
// in flight the estimate is checked every period (failsafe.hpp), so entering an exclusion zone or
// leaving the inclusion zones is a breach.
// Files are JSON: {"polygon":[[lat,lon],...], "exclusions":[{"polygon":[[lat,lon],...]} |
// {"center":[lat,lon],"radius_m":R}, ...], "max_alt_m": 120} (exclusions optional), at most
// kMaxVertices vertices in all.
// A path is checked analytically — each leg against every zone boundary and the ceiling — so the
// cost is legs x vertices whatever the legs' length (no sampling along them); with several zones a
// leg's crossings (at most one per edge, two per circle) are each checked against the other zones.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::kernel {

/// One zone: a polygon (north, east metres; open ring, at least 3 vertices) or, when the polygon is
/// empty, a circle.
struct GeofenceZone {
  bool inclusion = true;
  std::vector<Eigen::Vector2d> polygon_ne_m;
  Eigen::Vector2d center_ne_m = Eigen::Vector2d::Zero();
  double radius_m = 0;
  bool is_circle() const { return polygon_ne_m.empty(); }
  /// Inside the zone's area (even-odd rule for a polygon; the boundary may go either way).
  bool covers(const Eigen::Vector2d& ne_m) const;
};

class Geofence {
 public:
  static constexpr std::size_t kMaxVertices = 1000;  ///< over all zones
  static constexpr std::size_t kMaxZones = 64;
  Geofence() = default;  ///< disabled: everything is inside
  /// One inclusion polygon.
  Geofence(std::vector<Eigen::Vector2d> polygon_ne_m, double max_alt_m);
  /// Any zones (throws std::invalid_argument for a polygon under 3 vertices, a circle without a
  /// positive finite radius, more than kMaxVertices vertices or kMaxZones zones, non-finite values).
  Geofence(std::vector<GeofenceZone> zones, double max_alt_m);
  /// An inclusion circle of `radius_m` around home.
  static Geofence circle(double radius_m, double max_alt_m);
  /// Reads a fence file; polygon vertices converted with `frame` (home). Throws std::runtime_error
  /// "file:line: message".
  static Geofence load(const std::filesystem::path& file, const gis::LocalFrame& frame);

  bool enabled() const { return !zones_.empty(); }
  double max_alt_m() const { return max_alt_; }
  const std::vector<GeofenceZone>& zones() const { return zones_; }
  /// The first inclusion polygon's vertices (empty when there is none).
  const std::vector<Eigen::Vector2d>& polygon_ne_m() const;
  bool contains(const Eigen::Vector3d& ned_m) const;
  /// Checks the polyline through `points_ned_m`: its first point inside, no leg leaving the inclusion
  /// zones (crossing or touching the boundary of one unless inside another) or touching an exclusion
  /// zone, no point above the ceiling (a leg is straight, so its ends bound its height). Returns the
  /// reason it leaves the fence (leg, and where), or nullopt when it stays in.
  std::optional<std::string> check_path(const std::vector<Eigen::Vector3d>& points_ned_m) const;

 private:
  bool inside_2d(const Eigen::Vector2d& ne) const;
  /// Whether `p`, on the boundary of zone `on`, is inside: strictly inside another inclusion zone
  /// (or no other is needed) and in no exclusion zone.
  bool boundary_point_inside(const Eigen::Vector2d& p, std::size_t on) const;
  std::vector<GeofenceZone> zones_;
  double max_alt_ = 1e9;
};

}  // namespace kestrel::kernel
