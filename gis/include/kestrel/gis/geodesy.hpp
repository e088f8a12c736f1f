// Geodesy value types and conversions for Kestrel. WGS84 positions (`LatLonAlt`), local Cartesian
// frames (`Enu`, `Ned`, metres) around an origin, UTM, and geodesic distance/bearing, all through
// GeographicLib. No other code in Kestrel does its own geodesy: it converts through these types.
#pragma once

#include <memory>

namespace kestrel::gis {

/// A WGS84 position: latitude and longitude in degrees, altitude in metres above the ellipsoid
/// (or above home where a caller says so explicitly).
struct LatLonAlt {
  double lat_deg = 0;
  double lon_deg = 0;
  double alt_m = 0;
};

/// East-North-Up offset in metres in a local tangent frame.
struct Enu {
  double e_m = 0;
  double n_m = 0;
  double u_m = 0;
};

/// North-East-Down offset in metres in a local tangent frame.
struct Ned {
  double n_m = 0;
  double e_m = 0;
  double d_m = 0;
};

inline Ned to_ned(const Enu& v) { return {v.n_m, v.e_m, -v.u_m}; }
inline Enu to_enu(const Ned& v) { return {v.e_m, v.n_m, -v.d_m}; }

/// True when lat is in [-90, 90], lon in [-180, 180] and neither is NaN.
bool is_valid(const LatLonAlt& p);

/// A local tangent-plane frame around an origin (GeographicLib::LocalCartesian). Immutable and cheap
/// to copy; conversions are exact to the ellipsoid model (not a flat-earth approximation).
class LocalFrame {
 public:
  explicit LocalFrame(const LatLonAlt& origin);
  ~LocalFrame();
  LocalFrame(const LocalFrame&);
  LocalFrame& operator=(const LocalFrame&);

  const LatLonAlt& origin() const { return origin_; }
  Enu to_enu(const LatLonAlt& p) const;
  LatLonAlt to_geodetic(const Enu& v) const;
  Ned to_ned(const LatLonAlt& p) const { return gis::to_ned(to_enu(p)); }
  LatLonAlt to_geodetic(const Ned& v) const { return to_geodetic(gis::to_enu(v)); }

 private:
  struct Impl;
  LatLonAlt origin_;
  std::unique_ptr<Impl> impl_;
};

/// Geodesic (WGS84 ellipsoid) distance in metres and initial bearing in degrees clockwise from north.
struct GeodesicResult {
  double distance_m = 0;
  double bearing_deg = 0;
};
GeodesicResult geodesic_inverse(const LatLonAlt& from, const LatLonAlt& to);

/// The point `distance_m` from `from` along the geodesic with initial bearing `bearing_deg`
/// (clockwise from north). Altitude is copied from `from`.
LatLonAlt geodesic_direct(const LatLonAlt& from, double bearing_deg, double distance_m);

/// A UTM (or, beyond 84N / 80S, UPS with zone 0) position: easting/northing in metres.
struct Utm {
  int zone = 0;        ///< 1..60, 0 for UPS
  bool north = true;   ///< hemisphere
  double easting_m = 0;
  double northing_m = 0;
};

/// The standard UTM/UPS zone for `p` (GeographicLib::UTMUPS::Forward). Throws std::invalid_argument
/// on an invalid position.
Utm to_utm(const LatLonAlt& p);
/// The same in a given zone (1..60), e.g. to keep one grid across a zone boundary.
Utm to_utm(const LatLonAlt& p, int zone);
/// Back to WGS84 (alt 0). Throws std::invalid_argument when easting/northing are out of the zone's range.
LatLonAlt from_utm(const Utm& u);

}  // namespace kestrel::gis
