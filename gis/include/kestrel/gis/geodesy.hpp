// Geodesy value types and conversions for Kestrel. WGS84 positions (`LatLonAlt`), local Cartesian
// frames (`Enu`, `Ned`, metres) around an origin, and geodesic distance/bearing, all through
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

}  // namespace kestrel::gis
