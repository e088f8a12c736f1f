// The traffic-watch mission's parts: the UAVs placed so their footprints cover the area, too many refused;
// the mission chart following the overtaker of a reckless overtake for a minute, then watching again; in a
// (short, rendered) mission the follow turns the follower's PTU onto the car while the grid's stay nadir.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "kestrel/gis/road_network_builder.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/tasks/traffic_mission.hpp"

namespace kestrel::tasks {
namespace {

Area square(double half_m) {
  const gis::LocalFrame f({58.4108, 15.6214, 0});
  Area a;
  a.source = "square";
  for (auto [e, n] : {std::pair{-half_m, -half_m}, {half_m, -half_m}, {half_m, half_m}, {-half_m, half_m}})
    a.vertices.push_back(f.to_geodetic(gis::Enu{e, n, 0}));
  return a;
}

TEST(TrafficMission, UavFootprintsCoverTheArea) {
  TrafficMissionConfig c;
  c.area = square(120);
  auto uavs = place_traffic_uavs(c);
  // 640x480 at 90 degrees from 80 m: 160 m x 120 m, 10 % overlap -> 2 x 3, and the follower last, over
  // the centre: the chart's follow turns its PTU, never a grid UAV's.
  ASSERT_EQ(uavs.size(), 7u);
  EXPECT_TRUE(uavs.back().follower);
  EXPECT_NEAR(uavs.back().centre_e_m, 0, 1e-9);
  EXPECT_NEAR(uavs.back().centre_n_m, 0, 1e-9);
  uavs.pop_back();
  for (const auto& u : uavs) {
    EXPECT_FALSE(u.follower);
    EXPECT_NEAR(u.footprint_w_m, 160, 1e-6);
    EXPECT_NEAR(u.footprint_h_m, 120, 1e-6);
    EXPECT_NEAR(u.position.alt_m, 80, 1e-9);
  }
  // Every point of the area is under some footprint.
  for (double e = -120; e <= 120; e += 10)
    for (double n = -120; n <= 120; n += 10) {
      bool covered = false;
      for (const auto& u : uavs)
        covered = covered || (std::abs(e - u.centre_e_m) <= u.footprint_w_m / 2 && std::abs(n - u.centre_n_m) <= u.footprint_h_m / 2);
      EXPECT_TRUE(covered) << e << ", " << n;
    }
  // Without the follower the grid alone (the grid UAV nearest the target follows).
  c.follower = false;
  EXPECT_EQ(place_traffic_uavs(c).size(), 6u);
  c.area = square(40);
  EXPECT_EQ(place_traffic_uavs(c).size(), 1u);
  c.follower = true;
  EXPECT_EQ(place_traffic_uavs(c).size(), 2u);
  c.area = square(1000);
  EXPECT_THROW(place_traffic_uavs(c), AreaError);
  // 3 x 4 and the follower: 13; 12 allowed refuses it.
  c.area = square(200);
  EXPECT_EQ(place_traffic_uavs(c).size(), 13u);
  c.max_uavs = 12;
  EXPECT_THROW(place_traffic_uavs(c), AreaError);
}

TEST(TrafficMission, ChartFollowsTheRecklessOvertakerForAMinute) {
  auto chart = hcsm::load_chart(std::filesystem::path(KESTREL_SOURCE_DIR) / "tasks/charts/traffic_watch.scxml");
  hcsm::Interpreter run(chart);
  using std::chrono::seconds;
  run.start(hcsm::Time(0));
  EXPECT_TRUE(run.is_active("watch"));
  run.enqueue({"traffic.overtake", hcsm::Value(hcsm::ValueMap{{"car", hcsm::Value("3")}})});
  run.step(seconds(1));
  EXPECT_TRUE(run.is_active("watch")) << "an ordinary overtake is not followed";
  run.enqueue({"traffic.reckless_overtake", hcsm::Value(hcsm::ValueMap{{"car", hcsm::Value("7")}, {"overtaker", hcsm::Value("7")}})});
  run.step(seconds(2));
  EXPECT_TRUE(run.is_active("follow"));
  ASSERT_TRUE(run.variable("target").has_value());
  EXPECT_EQ(run.variable("target")->as_string(), "7");
  run.step(seconds(61));
  EXPECT_TRUE(run.is_active("follow"));
  run.step(seconds(62));
  EXPECT_TRUE(run.is_active("watch")) << "back after a minute";
  run.enqueue({"traffic.reckless_overtake", hcsm::Value(hcsm::ValueMap{{"car", hcsm::Value("9")}})});
  run.step(seconds(70));
  run.enqueue({"target.lost", hcsm::Value()});
  run.step(seconds(71));
  EXPECT_TRUE(run.is_active("watch")) << "a lost target ends the follow";
}

TEST(TrafficMission, TheFollowerPointsItsPtuAtTheTargetAndTheGridStaysNadir) {
  const gis::LocalFrame f({58.4108, 15.6214, 0});
  gis::RoadNetworkBuilder b;
  gis::RawRoad road;
  road.id = "main";
  road.width_m = 12.8;
  road.lanes_forward = road.lanes_backward = 2;
  road.points = {f.to_geodetic(gis::Enu{-150, 0, 0}), f.to_geodetic(gis::Enu{150, 0, 0})};
  b.add_road(road);
  gis::ImportReport report;
  const gis::RoadNetwork roads = std::move(b).build(report);
  // One car driving east at 10 m/s from 20 m west of the centre, for 3 s (SUMO steps of 0.1 s; the
  // position is the front bumper, half a car ahead).
  std::vector<vision::FcdStep> steps;
  for (int k = 0; k <= 30; ++k) {
    vision::FcdStep s;
    s.t_s = 0.1 * k;
    const gis::LatLonAlt p = f.to_geodetic(gis::Enu{-20 + 1.0 * k + 2.25, -1.6, 0});
    s.vehicles.push_back({"car0", "car", p.lon_deg, p.lat_deg, 90, 10, 4.5});
    steps.push_back(s);
  }
  const vision::FcdScene fcd(std::move(steps));
  TrafficMissionConfig c;
  c.area = square(40);
  c.chart = std::filesystem::path(KESTREL_SOURCE_DIR) / "tests/tasks/data/traffic_follow_first.scxml";
  std::vector<nlohmann::json> telemetry;
  TrafficMissionSinks sinks;
  sinks.telemetry = [&](const std::string& line) { telemetry.push_back(nlohmann::json::parse(line)); };
  const auto r = run_traffic_mission(c, roads, fcd, sinks);
  ASSERT_EQ(r.uavs.size(), 2u);
  ASSERT_TRUE(r.uavs.back().follower);
  ASSERT_EQ(r.follows.size(), 1u);
  EXPECT_NEAR(r.follows[0].first, 0, 1e-9);
  EXPECT_NEAR(r.follows[0].second, 1.5, 0.11);
  ASSERT_EQ(telemetry.size(), 4u);  // t = 0, 1, 2, 3
  // At 1 s (following): the follower looks at the car (west-south-west of the centre, ~10 m away),
  // the grid UAV straight down.
  const auto& at1 = telemetry[1];
  EXPECT_NEAR(at1["t"].get<double>(), 1, 1e-9);
  EXPECT_EQ(at1["uavs"][0]["tilt_deg"].get<double>(), 90);
  const double pan = at1["uavs"][1]["pan_deg"].get<double>(), tilt = at1["uavs"][1]["tilt_deg"].get<double>();
  EXPECT_LT(tilt, 89) << "the follower's PTU not turned";
  EXPECT_GT(tilt, 70);
  EXPECT_NEAR(pan, -100, 15) << "not towards the car (west, a little south)";
  // After the follow: everything nadir again.
  for (const auto& u : telemetry[3]["uavs"]) EXPECT_EQ(u["tilt_deg"].get<double>(), 90);
  EXPECT_GT(r.truth.seen_fraction, 0.9) << "the car was tracked";
}

}  // namespace
}  // namespace kestrel::tasks
