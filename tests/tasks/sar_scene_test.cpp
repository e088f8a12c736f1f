// Search and rescue without flying: the scene file (read strictly, written back identically), the
// checks made before anything flies, and the partition of the area among UAVs by sweep rate.
#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/core/input_error.hpp"
#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/sar.hpp"

using namespace kestrel;
using namespace kestrel::tasks;

namespace {

const char* kScene = R"({
  "origin": {"lat": 58.40072, "lon": 15.52206, "alt_m": 80},
  "bodies": [{"lat": 58.4008, "lon": 15.5221, "heading_deg": 30, "kind": "person", "temperature_c": 33, "pose": "lying"},
             {"lat": 58.4006, "lon": 15.5215, "kind": "dummy", "pose": "standing"}],
  "distractors": [{"kind": "car", "lat": 58.4009, "lon": 15.5225, "heading_deg": 90, "size_m": [4.5, 1.8], "temperature_c": 60},
                  {"kind": "warm_patch", "lat": 58.4005, "lon": 15.5228}],
  "pads": [{"uav": 1, "lat": 58.39964, "lon": 15.52230, "marker_id": 3, "size_m": 2},
           {"uav": 0, "lat": 58.39964, "lon": 15.52180}],
  "ground": {"texture": "grass", "seed": 7},
  "wind": {"speed_mps": 3, "dir_deg": 270},
  "noise": "none"
})";

/// The message of the InputError `f` throws (empty when it throws none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

std::string with(const std::string& from, const std::string& to) {
  std::string s = kScene;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

SarConfig config(const SarScene& scene, int uavs) {
  SarConfig c;
  c.scene = scene;
  c.uavs = uavs;
  c.mission.area = default_area();
  return c;
}

}  // namespace

TEST(SarScene, ReadsEveryFieldAndWritesItBack) {
  const SarScene s = parse_sar_scene(kScene, "scene.json");
  EXPECT_DOUBLE_EQ(s.origin.alt_m, 80);
  ASSERT_EQ(s.bodies.size(), 2u);
  EXPECT_FALSE(s.bodies[0].dummy);
  EXPECT_DOUBLE_EQ(s.bodies[0].temperature_c, 33);
  EXPECT_TRUE(s.bodies[1].dummy);
  EXPECT_TRUE(s.bodies[1].standing);
  ASSERT_EQ(s.distractors.size(), 2u);
  EXPECT_TRUE(s.distractors[0].car);
  EXPECT_DOUBLE_EQ(s.distractors[0].length_m, 4.5);
  EXPECT_FALSE(s.distractors[1].car);
  ASSERT_EQ(s.pads.size(), 2u);
  EXPECT_EQ(s.pads[0].uav, 0);  // sorted by UAV
  EXPECT_EQ(s.pads[1].marker_id, 3);
  EXPECT_EQ(s.ground_seed, 7u);
  EXPECT_DOUBLE_EQ(s.wind_speed_mps, 3);
  EXPECT_FALSE(s.thesis_noise);
  const SarScene again = parse_sar_scene(sar_scene_json(s), "again.json");
  EXPECT_EQ(sar_scene_json(again), sar_scene_json(s));
}

TEST(SarScene, RefusesBadInputNamingTheItem) {
  EXPECT_NE(error_of([] { parse_sar_scene(with("\"heading_deg\": 30", "\"heading\": 30"), "s.json"); })
                .find("s.json: bodies[0]: unknown key \"heading\""),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_sar_scene(with("\"kind\": \"car\"", "\"kind\": \"truck\""), "s.json"); })
                .find("distractors[0].kind: expected one of car|warm_patch, got \"truck\""),
            std::string::npos);
  const std::string nan = error_of([] { parse_sar_scene(with("\"lat\": 58.4008", "\"lat\": NaN"), "s.json"); });
  EXPECT_NE(nan.find("s.json:3:"), std::string::npos) << nan;
  EXPECT_NE(nan.find("NaN and Infinity are not JSON"), std::string::npos) << nan;
  EXPECT_NE(error_of([] { parse_sar_scene(with("\"lat\": 58.4008", "\"lat\": 158.4"), "s.json"); })
                .find("bodies[0].lat: expected a number in [-90, 90]"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_sar_scene(with("\"uav\": 1", "\"uav\": 0"), "s.json"); }).find("pads[1].uav: expected one pad per UAV"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_sar_scene(with("\"noise\": \"none\"", "\"noise\": \"loud\""), "s.json"); })
                .find("scene.noise: expected one of thesis|none"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_sar_scene("{\"bodies\": []}", "s.json"); }).find("expected the key \"origin\""),
            std::string::npos);
}

TEST(SarScene, ChecksPadsBeforeFlying) {
  const SarScene s = parse_sar_scene(kScene, "s.json");
  EXPECT_EQ(error_of([&] { validate_sar(config(s, 2)); }), "");
  EXPECT_NE(error_of([&] { validate_sar(config(s, 3)); }).find("s.json: pads: 3 UAVs need 3 pads"), std::string::npos);
  // A fence around the area only: the pads (40 m south of it) are outside every inclusion zone.
  SarConfig fenced = config(s, 2);
  SarFenceZone z;
  z.polygon = default_area().vertices;
  fenced.fence.push_back(z);
  EXPECT_NE(error_of([&] { validate_sar(fenced); }).find("pads[uav 0]: expected the pad inside the plan's geofence"),
            std::string::npos);
  fenced.fence[0].polygon.clear();  // a circle of 300 m round the area's middle holds them
  fenced.fence[0].centre = s.origin;
  fenced.fence[0].radius_m = 300;
  EXPECT_EQ(error_of([&] { validate_sar(fenced); }), "");
  fenced.fence.push_back(fenced.fence[0]);
  fenced.fence[1].inclusion = false;
  fenced.fence[1].radius_m = 150;
  EXPECT_NE(error_of([&] { validate_sar(fenced); }).find("outside the plan's exclusion zone 1"), std::string::npos);
  // Pads closer than the separation.
  SarScene close = s;
  close.pads[1].lon_deg = close.pads[0].lon_deg + 0.00005;  // about 3 m
  EXPECT_NE(error_of([&] { validate_sar(config(close, 2)); }).find("expected pads at least 10 m apart"), std::string::npos);
}

TEST(SarPlan, PartsByRateCoverTheAreaFromEachPad) {
  const SarScene s = random_sar_scene(3);
  SarConfig c = config(s, 2);
  const auto uavs = plan_sar(c);
  ASSERT_EQ(uavs.size(), 2u);
  // Eq. 2.1-2.2: a 0.5 m object on >= 5 of 320 pixels allows a 32 m footprint, at 50 degrees from
  // at most 34.3 m: the layers, 12 m apart, move down from 30/42 m to end there.
  const double h_max = 32 / (2 * std::tan(25 * M_PI / 180));
  EXPECT_NEAR(sar_max_height_m(c), h_max, 1e-9);
  EXPECT_NEAR(uavs[1].scan_alt_m, h_max, 1e-9);
  EXPECT_DOUBLE_EQ(uavs[1].scan_alt_m - uavs[0].scan_alt_m, 12);
  for (const auto& u : uavs) EXPECT_NEAR(u.swath_m, 2 * u.scan_alt_m * std::tan(25 * M_PI / 180), 1e-9);
  // The higher camera sees a wider strip: wider spacing, a larger part.
  EXPECT_GT(uavs[1].line_spacing_m, uavs[0].line_spacing_m);
  // Without fitting, the layers stay at 30/42 m and the higher one's swath is capped at 32 m.
  SarConfig unfitted = c;
  unfitted.fit_layers = false;
  const auto high = plan_sar(unfitted);
  EXPECT_DOUBLE_EQ(high[0].scan_alt_m, 30);
  EXPECT_DOUBLE_EQ(high[1].scan_alt_m, 42);
  EXPECT_NEAR(high[1].swath_m, 32, 1e-9);
  const double a0 = polygon_area_m2(uavs[0].part_en), a1 = polygon_area_m2(uavs[1].part_en);
  EXPECT_NEAR(a0 + a1, 240.0 * 160.0, 240.0 * 160.0 * 0.01);
  EXPECT_NEAR(a0 / (a0 + a1), uavs[0].sweep_rate_m2ps / (uavs[0].sweep_rate_m2ps + uavs[1].sweep_rate_m2ps), 1e-3);
  // The planned transects, each with its swath, see all of the area.
  std::vector<Eigen::Vector2d> area;
  for (const auto& u : uavs) ASSERT_FALSE(u.flight.scan_path_en.empty());
  const gis::LocalFrame f(s.origin);
  for (const auto& v : c.mission.area.vertices) {
    const auto e = f.to_enu(v);
    area.emplace_back(e.e_m, e.n_m);
  }
  std::vector<SwathPath> paths;
  for (const auto& u : uavs) paths.push_back({u.flight.scan_path_en, u.swath_m});
  EXPECT_GT(coverage_fraction(area, paths, 0.5), 0.999);
  // One UAV alone sees only its part.
  EXPECT_LT(coverage_fraction(area, {paths[0]}, 0.5), 0.6);
  // Each UAV enters its part at the transect end nearest its pad.
  for (const auto& u : uavs) {
    const auto& pad = pad_of(s, u.id);
    const auto p = f.to_enu(gis::LatLonAlt{pad.lat_deg, pad.lon_deg, 0});
    const Eigen::Vector2d pe(p.e_m, p.n_m);
    EXPECT_LE((u.flight.scan_path_en.front() - pe).norm(), (u.flight.scan_path_en.back() - pe).norm()) << u.id;
  }
}

TEST(SarScene, RandomScenesAreSeededAndSpread) {
  const SarScene a = random_sar_scene(5), b = random_sar_scene(5), c = random_sar_scene(6);
  EXPECT_EQ(sar_scene_json(a), sar_scene_json(b));
  EXPECT_NE(sar_scene_json(a), sar_scene_json(c));
  EXPECT_EQ(a.bodies.size(), 11u);
  EXPECT_GE(a.distractors.size(), 3u);
  EXPECT_LE(a.distractors.size(), 6u);
  EXPECT_EQ(a.pads.size(), 2u);
  const gis::LocalFrame f(a.origin);
  for (size_t i = 0; i < a.bodies.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const auto p = f.to_enu(gis::LatLonAlt{a.bodies[i].lat_deg, a.bodies[i].lon_deg, 0});
      const auto q = f.to_enu(gis::LatLonAlt{a.bodies[j].lat_deg, a.bodies[j].lon_deg, 0});
      EXPECT_GE(std::hypot(p.e_m - q.e_m, p.n_m - q.n_m), 8 - 1e-6);
    }
}
