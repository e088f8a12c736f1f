// Geodesy through GeographicLib: LocalCartesian for local frames, Geodesic for distance/bearing,
// UTMUPS for UTM grids.
#include "kestrel/gis/geodesy.hpp"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/UTMUPS.hpp>

#include <cmath>
#include <stdexcept>

namespace kestrel::gis {

bool is_valid(const LatLonAlt& p) {
  return std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg) && std::isfinite(p.alt_m) &&
         p.lat_deg >= -90 && p.lat_deg <= 90 && p.lon_deg >= -180 && p.lon_deg <= 180;
}

struct LocalFrame::Impl {
  GeographicLib::LocalCartesian lc;
};

LocalFrame::LocalFrame(const LatLonAlt& origin)
    : origin_(origin),
      impl_(std::make_unique<Impl>(
          Impl{GeographicLib::LocalCartesian(origin.lat_deg, origin.lon_deg, origin.alt_m)})) {}
LocalFrame::~LocalFrame() = default;
LocalFrame::LocalFrame(const LocalFrame& o) : origin_(o.origin_), impl_(std::make_unique<Impl>(*o.impl_)) {}
LocalFrame& LocalFrame::operator=(const LocalFrame& o) {
  if (this != &o) {
    origin_ = o.origin_;
    impl_ = std::make_unique<Impl>(*o.impl_);
  }
  return *this;
}

Enu LocalFrame::to_enu(const LatLonAlt& p) const {
  Enu v;
  impl_->lc.Forward(p.lat_deg, p.lon_deg, p.alt_m, v.e_m, v.n_m, v.u_m);
  return v;
}

LatLonAlt LocalFrame::to_geodetic(const Enu& v) const {
  LatLonAlt p;
  impl_->lc.Reverse(v.e_m, v.n_m, v.u_m, p.lat_deg, p.lon_deg, p.alt_m);
  return p;
}

GeodesicResult geodesic_inverse(const LatLonAlt& from, const LatLonAlt& to) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  GeodesicResult r;
  double azi2 = 0;
  g.Inverse(from.lat_deg, from.lon_deg, to.lat_deg, to.lon_deg, r.distance_m, r.bearing_deg, azi2);
  if (r.bearing_deg < 0) r.bearing_deg += 360.0;
  return r;
}

LatLonAlt geodesic_direct(const LatLonAlt& from, double bearing_deg, double distance_m) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  LatLonAlt r{0, 0, from.alt_m};
  g.Direct(from.lat_deg, from.lon_deg, bearing_deg, distance_m, r.lat_deg, r.lon_deg);
  return r;
}

namespace {
Utm utm_impl(const LatLonAlt& p, int setzone) {
  if (!is_valid(p)) throw std::invalid_argument("to_utm: invalid position");
  Utm u;
  try {
    GeographicLib::UTMUPS::Forward(p.lat_deg, p.lon_deg, u.zone, u.north, u.easting_m, u.northing_m,
                                   setzone);
  } catch (const GeographicLib::GeographicErr& e) {
    throw std::invalid_argument(std::string("to_utm: ") + e.what());
  }
  return u;
}
}  // namespace

Utm to_utm(const LatLonAlt& p) { return utm_impl(p, GeographicLib::UTMUPS::STANDARD); }
Utm to_utm(const LatLonAlt& p, int zone) {
  if (zone < 1 || zone > 60) throw std::invalid_argument("to_utm: zone must be 1..60");
  return utm_impl(p, zone);
}

LatLonAlt from_utm(const Utm& u) {
  LatLonAlt p;
  try {
    GeographicLib::UTMUPS::Reverse(u.zone, u.north, u.easting_m, u.northing_m, p.lat_deg, p.lon_deg);
  } catch (const GeographicLib::GeographicErr& e) {
    throw std::invalid_argument(std::string("from_utm: ") + e.what());
  }
  return p;
}

}  // namespace kestrel::gis
