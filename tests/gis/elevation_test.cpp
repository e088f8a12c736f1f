// Ground models: flat ground and ESRI ASCII grids, ray-terrain intersection.
#include "kestrel/gis/elevation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/gis/road_network.hpp"
#include "test_util.hpp"

namespace kestrel::gis {
namespace {

TEST(FlatGround, NadirAndObliqueRays) {
  FlatGround g(20);
  LatLonAlt uav{58.4, 15.6, 120};
  auto p = g.intersect(uav, {0, 0, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->lat_deg, 58.4, 1e-9);
  EXPECT_NEAR(p->alt_m, 20, 1e-6);
  auto q = g.intersect(uav, {1, 0, 1});  // 45 deg down, looking north: 100 m away
  ASSERT_TRUE(q);
  EXPECT_NEAR(geodesic_inverse(uav, *q).distance_m, 100, 0.1);
  EXPECT_NEAR(geodesic_inverse(uav, *q).bearing_deg, 0, 0.01);
  EXPECT_FALSE(g.intersect(uav, {1, 0, -0.1}));  // upwards
  EXPECT_FALSE(g.intersect(uav, {0, 0, 0}));
  EXPECT_FALSE(g.intersect({58.4, 15.6, 10}, {0, 0, 1}));  // starts below ground
  EXPECT_FALSE(g.intersect(uav, {1, 0, 0.01}, 1000));  // too shallow for the range
}

TEST(ElevationGrid, ParsesAndInterpolates) {
  auto g = ElevationGrid::load_esri_ascii(test::fixture("slope.asc"));
  EXPECT_EQ(g.cols(), 5);
  EXPECT_EQ(g.rows(), 4);
  // cell centres: x = 15.005 + 0.01 i, y = 58.005 + 0.01 j; south row is 100, north row 130
  EXPECT_NEAR(*g.height_m(58.005, 15.005), 100, 1e-6);
  EXPECT_NEAR(*g.height_m(58.035, 15.005), 130, 1e-6);
  EXPECT_NEAR(*g.height_m(58.010, 15.015), 105, 1e-4);
  EXPECT_FALSE(g.height_m(58.02, 15.035));  // touches the no-data cell
  EXPECT_FALSE(g.height_m(57.0, 15.0));
}

TEST(ElevationGrid, RayHitsTheSlope) {
  auto g = ElevationGrid::load_esri_ascii(test::fixture("slope.asc"));
  LatLonAlt uav{58.008, 15.01, 300};
  auto p = g.intersect(uav, {0, 0, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->alt_m, *g.height_m(58.008, 15.01), 1e-6);
  EXPECT_NEAR(p->alt_m, 103, 0.01);
  // looking north and down: meets rising ground before flat ground at 103 m would be reached
  auto q = g.intersect(uav, {1, 0, 0.2}, 20000);
  ASSERT_TRUE(q);
  EXPECT_GT(q->lat_deg, 58.008);
  EXPECT_NEAR(q->alt_m, *g.height_m(q->lat_deg, q->lon_deg), 1e-6);
  const double d = geodesic_inverse(uav, *q).distance_m;
  EXPECT_NEAR((300 - q->alt_m) / d, 0.2, 0.01);
}

TEST(ElevationGrid, BadFilesNameTheLine) {
  auto err = [](const std::string& text) {
    try {
      ElevationGrid::parse_esri_ascii(text, "g.asc");
    } catch (const GisError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2\n3 4\n").find("header needs"), std::string::npos);
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3\n").find("data ended"), std::string::npos);
  EXPECT_NE(err("ncols x\n").find("g.asc:1: header ncols: expected a number"), std::string::npos);
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2\n3 4\n").find("cellsize must be positive"), std::string::npos);
  EXPECT_THROW(ElevationGrid::load_esri_ascii("/nonexistent.asc"), GisError);
}

TEST(ElevationGrid, UtmGrid) {
  // 3 x 3 grid in UTM 32N around Monaco (372751, 4843098), 100 m cells, heights 0..80
  const std::string text =
      "ncols 3\nnrows 3\nxllcenter 372651\nyllcenter 4842998\ncellsize 100\n"
      "60 70 80\n30 40 50\n0 10 20\n";
  auto g = ElevationGrid::parse_esri_ascii(text, "utm.asc", GridCrs{32, true});
  // (43.73, 7.42) is at 372751.123 E, 4843098.236 N: bilinear 40 + 10 * 0.00123 + 30 * 0.00236
  EXPECT_NEAR(*g.height_m(43.73, 7.42), 40.0832, 0.001);
}

}  // namespace
}  // namespace kestrel::gis
