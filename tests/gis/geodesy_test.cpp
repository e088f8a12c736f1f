#include "kestrel/gis/geodesy.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

TEST(Validity, RejectsOutOfRangeAndNaN) {
  EXPECT_TRUE(kestrel::gis::is_valid({10, 20, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({91, 0, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({0, 181, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({std::nan(""), 0, 0}));
  EXPECT_FALSE(kestrel::gis::is_valid({0, 0, std::nan("")}));
}
