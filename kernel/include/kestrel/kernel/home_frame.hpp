// A vehicle's local frame, and every change of coordinates the flight software makes: NED metres
// around home (north, east, down; a height above home is -down), ENU/east-north metres as the task
// procedures and reports draw them, and WGS84 latitude/longitude as commands and telemetry give them.
// The geodesy itself is gis::LocalFrame's; this is the one place that says which axis is which.
#pragma once

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::kernel {

class HomeFrame {
 public:
  explicit HomeFrame(const gis::LatLonAlt& home) : home_(home), frame_(home) {}
  const gis::LatLonAlt& home() const { return home_; }

  /// A position given as latitude, longitude and height above home, in NED metres.
  Eigen::Vector3d to_ned(double lat_deg, double lon_deg, double height_m) const {
    const gis::Ned n = frame_.to_ned(gis::LatLonAlt{lat_deg, lon_deg, home_.alt_m});
    return {n.n_m, n.e_m, -height_m};
  }
  /// Latitude and longitude of an NED point; alt_m is its height above home.
  gis::LatLonAlt to_geodetic(const Eigen::Vector3d& ned_m) const {
    const gis::LatLonAlt g = frame_.to_geodetic(gis::Ned{ned_m.x(), ned_m.y(), ned_m.z()});
    return {g.lat_deg, g.lon_deg, -ned_m.z()};
  }
  /// Metres east and north of home of a point on the map (its height ignored).
  Eigen::Vector2d to_en(const gis::LatLonAlt& p) const {
    const gis::Enu e = frame_.to_enu({p.lat_deg, p.lon_deg, 0});
    return {e.e_m, e.n_m};
  }

  /// East-north metres and a height above home as NED, and back.
  static Eigen::Vector3d ned_of_en(const Eigen::Vector2d& en_m, double height_m) { return {en_m.y(), en_m.x(), -height_m}; }
  static Eigen::Vector2d en_of_ned(const Eigen::Vector3d& ned_m) { return {ned_m.y(), ned_m.x()}; }

 private:
  gis::LatLonAlt home_;
  gis::LocalFrame frame_;
};

}  // namespace kestrel::kernel
