// Building inspection: the facade aim, the facade coverage measure, the orbits, building outlines
// from GeoJSON and OSM (small fixtures in tests/tasks/data), and a simulated inspection whose
// coverage is complete with every layer and short of it with one layer left out.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "kestrel/core/input_error.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/tasks/inspection.hpp"
#include "kestrel/tasks/mission.hpp"

using namespace kestrel::tasks;

namespace {
const std::string kData = std::string(KESTREL_SOURCE_DIR) + "/tests/tasks/data/";
constexpr double kDeg = std::numbers::pi / 180;

/// A 20 m x 14 m block (east, north), facades from 2 m to 12 m.
Structure block() { return {{{0, 0}, {20, 0}, {20, 14}, {0, 14}}, 2, 12}; }

/// Poses all around `s` at `distance_m`, each looking at the nearest facade (as the mission aims).
std::vector<CameraPose> ring_of_poses(const Structure& s, double distance_m, double alt_m) {
  std::vector<CameraPose> out;
  const auto orbit = offset_polygon(s.footprint_en, distance_m);
  for (std::size_t i = 0; i < orbit.size(); ++i) {
    const Eigen::Vector2d a = orbit[i], b = orbit[(i + 1) % orbit.size()];
    for (double t = 0; t < 1; t += 0.02) {
      const Eigen::Vector2d p = a + (b - a) * t;
      const Eigen::Vector3d ned(p.y(), p.x(), -alt_m);
      const auto [pan, tilt] = facade_aim(s, ned, 0.0);
      out.push_back({ned, pan * kDeg, tilt * kDeg});
    }
  }
  return out;
}
}  // namespace

TEST(Inspection, TheCameraIsAimedAtTheNearestFacadePoint) {
  const Structure s = block();
  // 15 m south of the south facade's middle, heading north: straight ahead, level.
  auto [pan, tilt] = facade_aim(s, {-15, 10, -7}, 0.0);
  EXPECT_NEAR(pan, 0, 1e-9);
  EXPECT_NEAR(tilt, 0, 1e-9);
  // Heading east: the facade is on the left (pan -90).
  std::tie(pan, tilt) = facade_aim(s, {-15, 10, -7}, std::numbers::pi / 2);
  EXPECT_NEAR(pan, -90, 1e-9);
  // Above the band: looking down at its top edge.
  std::tie(pan, tilt) = facade_aim(s, {-15, 10, -27}, 0.0);
  EXPECT_NEAR(tilt, -45, 1e-9);
  // West of the block, heading north: east of the vehicle, pan +90.
  std::tie(pan, tilt) = facade_aim(s, {7, -15, -7}, 0.0);
  EXPECT_NEAR(pan, 90, 1e-9);
}

TEST(Inspection, FacadeCoverageCountsWhatTheCameraSees) {
  const Structure s = block();
  FacadeCamera cam;
  cam.hfov_deg = 50, cam.vfov_deg = 40, cam.max_range_m = 60;
  // At 7 m (mid band), 15 m out, a 40° camera sees 2*15*tan(20°) = 10.9 m up: the whole 10 m band.
  auto full = facade_coverage(s, ring_of_poses(s, 15, 7), cam);
  EXPECT_DOUBLE_EQ(full.fraction, 1.0);
  ASSERT_EQ(full.per_facade.size(), 4u);
  EXPECT_EQ(full.cells, (20u + 14u) * 2u * 10u);
  // From the south side only, the other facades are not seen (behind the block or edge-on).
  cam.vfov_deg = 40;
  std::vector<CameraPose> south;
  for (double e = -10; e <= 30; e += 1) {
    const Eigen::Vector3d ned(-15, e, -7);
    const auto [pan, tilt] = facade_aim(s, ned, 0.0);
    south.push_back({ned, pan * kDeg, tilt * kDeg});
  }
  auto one = facade_coverage(s, south, cam);
  EXPECT_DOUBLE_EQ(one.per_facade[0], 1.0);  // the south facade (edge 0 runs along north 0)
  EXPECT_DOUBLE_EQ(one.per_facade[2], 0.0);  // the north facade, behind the block
  // A narrower camera (20°) sees 5.3 m of the 10 m band from 15 m straight ahead, and at most
  // 2 x 21.2 m x sin 10° = 7.4 m from the farthest pose that still counts (45° off the normal).
  cam.vfov_deg = 20;
  auto part = facade_coverage(s, south, cam);
  EXPECT_GT(part.per_facade[0], 0.53);
  EXPECT_LT(part.per_facade[0], 0.75);
  cam.vfov_deg = 40;
  // A camera looking away sees nothing.
  for (auto& p : south) p.azimuth_rad += std::numbers::pi;
  EXPECT_DOUBLE_EQ(facade_coverage(s, south, cam).fraction, 0.0);
}

TEST(Inspection, LayersCoverTheBandAndOrbitsCloseAroundIt) {
  const Structure s = block();
  EXPECT_EQ(inspection_layers(s, 4.0), (std::vector<double>{4, 8, 12}));
  EXPECT_EQ(inspection_layers(s, 10.0), (std::vector<double>{7}));
  EXPECT_THROW(inspection_layers(s, 0.0), std::invalid_argument);
  const auto path = inspection_path(s, 15, {10, 5}, 20);
  ASSERT_EQ(path.size(), 1u + 2 * 5 + 1);
  EXPECT_EQ(path.front().z(), 20);
  EXPECT_EQ(path[1].z(), 10);
  EXPECT_EQ(path[5].z(), 10);  // the first orbit closed at its first vertex
  EXPECT_TRUE(path[5].isApprox(path[1]));
  EXPECT_EQ(path[6].z(), 5);
  EXPECT_NEAR(path[1].x(), -15, 1e-9);  // the south-west corner moved out 15 m both ways
  EXPECT_NEAR(path[1].y(), -15, 1e-9);
}

TEST(Inspection, BuildingsAreReadFromGeoJsonAndOsm) {
  const kestrel::gis::LocalFrame frame({58.4, 15.52, 0});
  const Structure g = load_building_geojson(kData + "building.geojson", frame);
  ASSERT_EQ(g.footprint_en.size(), 4u);  // the closing vertex dropped
  EXPECT_NEAR(g.footprint_en[2].x(), 20.0, 0.1);
  EXPECT_NEAR(g.footprint_en[2].y(), 14.0, 0.1);
  EXPECT_EQ(g.bottom_m, 2);
  EXPECT_EQ(g.top_m, 12);
  const Structure o = load_building_osm(kData + "building.osm", 100, frame);
  ASSERT_EQ(o.footprint_en.size(), 4u);
  EXPECT_NEAR(o.footprint_en[2].x(), 20.0, 0.1);
  EXPECT_EQ(o.bottom_m, 0);
  EXPECT_EQ(o.top_m, 12);
  auto message = [&](auto f) {
    try {
      f();
    } catch (const kestrel::core::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { load_building_osm(kData + "building.osm", 7, frame); }).find("expected a way with id 7"),
            std::string::npos);
  EXPECT_NE(message([&] { load_building_osm(kData + "building.osm", 200, frame); }).find("way 200: expected a building"),
            std::string::npos);
  EXPECT_NE(message([&] { load_building_osm(kData + "building.osm", 300, frame); }).find("every node"), std::string::npos);
  EXPECT_NE(message([&] { load_building_geojson(kData + "bad_json.plan", frame); }).find("invalid JSON"), std::string::npos);
  EXPECT_NE(message([&] { load_building_geojson(kData + "fenced_waypoints.plan", frame); }).find("expected a GeoJSON Polygon"),
            std::string::npos);
}

namespace {
MissionResult inspect(const std::vector<double>& layers) {
  MissionConfig c;
  c.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  c.home = kestrel::gis::LatLonAlt{58.4, 15.52, 0};
  const Structure s{{{0, 35}, {20, 35}, {20, 49}, {0, 49}}, 2, 12};  // 35 m north of home
  c.structure = s;
  c.facade_camera.hfov_deg = 50, c.facade_camera.vfov_deg = 37.5, c.facade_camera.max_range_m = 45;
  c.path_enu_m = inspection_path(s, 15, layers, 17);
  c.path_kind = "structure";
  c.area = Area{};
  c.alt_m = 17;
  c.scan_speed_mps = 4;
  kestrel::kernel::VirtualClock clock;
  return run_mission(c, clock, nullptr);
}
}  // namespace

TEST(Inspection, AnInspectionFlightCoversEveryFacadeAndOneLayerLessDoesNot) {
  // 15 m from the facades a 37.5° camera sees 10.2 m up; two layers (9.5 m and 4.5 m) cover the
  // 10 m band; without the lower one, its bottom 2.5 m stay unseen.
  auto all = inspect({9.5, 4.5});
  ASSERT_TRUE(all.finished && all.landed);
  ASSERT_TRUE(all.facade.has_value());
  EXPECT_GE(all.facade->fraction, 0.99);
  for (double f : all.facade->per_facade) EXPECT_GE(f, 0.98);
  auto missing = inspect({9.5});
  ASSERT_TRUE(missing.facade.has_value());
  EXPECT_LT(missing.facade->fraction, 0.95);
  EXPECT_GT(missing.facade->fraction, 0.5);
  // The camera was on the facade: the pan-tilt unit turned sideways while orbiting.
  double max_pan = 0;
  for (const auto& s : all.telemetry)
    if (s.mode == "scan") max_pan = std::max(max_pan, std::abs(s.pan_deg));
  EXPECT_GT(max_pan, 60);
}
