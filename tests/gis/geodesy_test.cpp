#include "kestrel/gis/geodesy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using kestrel::gis::LatLonAlt;
using kestrel::gis::LocalFrame;

TEST(LocalFrame, RoundTripsThroughEnu) {
  LocalFrame f({58.4, 15.52, 100});
  LatLonAlt p{58.401, 15.523, 130};
  auto v = f.to_enu(p);
  EXPECT_GT(v.e_m, 150);  // ~0.003 deg lon at 58.4N ~ 175 m
  EXPECT_NEAR(v.n_m, 111.3, 1.0);
  auto q = f.to_geodetic(v);
  EXPECT_NEAR(q.lat_deg, p.lat_deg, 1e-9);
  EXPECT_NEAR(q.lon_deg, p.lon_deg, 1e-9);
  EXPECT_NEAR(q.alt_m, p.alt_m, 1e-6);
}

TEST(LocalFrame, NedIsEnuSwapped) {
  LocalFrame f({58.4, 15.52, 0});
  auto n = f.to_ned({58.4005, 15.52, 10});
  EXPECT_NEAR(n.n_m, 55.7, 0.5);
  EXPECT_NEAR(n.e_m, 0, 1e-6);
  EXPECT_NEAR(n.d_m, -10, 0.01);
}

TEST(Geodesic, DistanceAndBearingNorth) {
  auto r = kestrel::gis::geodesic_inverse({58.0, 15.0, 0}, {58.01, 15.0, 0});
  EXPECT_NEAR(r.distance_m, 1113.5, 1.0);
  EXPECT_NEAR(r.bearing_deg, 0.0, 1e-6);
}

TEST(Geodesic, DirectInvertsInverse) {
  LatLonAlt a{43.73, 7.42, 12};
  auto b = kestrel::gis::geodesic_direct(a, 63.0, 1500.0);
  auto r = kestrel::gis::geodesic_inverse(a, b);
  EXPECT_NEAR(r.distance_m, 1500.0, 1e-6);
  EXPECT_NEAR(r.bearing_deg, 63.0, 1e-9);
  EXPECT_EQ(b.alt_m, 12);
}

TEST(Utm, MonacoIsZone32North) {
  // Reference values computed independently with Krueger's series (third order in n).
  auto u = kestrel::gis::to_utm({43.73, 7.42, 0});
  EXPECT_EQ(u.zone, 32);
  EXPECT_TRUE(u.north);
  EXPECT_NEAR(u.easting_m, 372751.123, 0.05);
  EXPECT_NEAR(u.northing_m, 4843098.236, 0.05);
  auto back = kestrel::gis::from_utm(u);
  EXPECT_NEAR(back.lat_deg, 43.73, 1e-9);
  EXPECT_NEAR(back.lon_deg, 7.42, 1e-9);
}

TEST(Utm, ForcedZoneAndErrors) {
  auto u = kestrel::gis::to_utm({43.73, 7.42, 0}, 31);
  EXPECT_EQ(u.zone, 31);
  EXPECT_NEAR(u.easting_m, 855988.617, 0.05);
  EXPECT_NEAR(u.northing_m, 4851386.722, 0.05);
  EXPECT_THROW(kestrel::gis::to_utm({95, 0, 0}), std::invalid_argument);
  EXPECT_THROW(kestrel::gis::to_utm({0, 0, 0}, 61), std::invalid_argument);
  EXPECT_THROW(kestrel::gis::from_utm({32, true, 1e9, 1e9}), std::invalid_argument);
}

TEST(Validity, RejectsOutOfRangeAndNaN) {
  EXPECT_TRUE(kestrel::gis::is_valid({10, 20, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({91, 0, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({0, 181, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({std::nan(""), 0, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({0, 0, std::nan("")}));
}
