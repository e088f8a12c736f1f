// Scenario: the shared QGroundControl samples flown by the push-button mission in simulated time,
// each as its plan says — the waypoints visited at their height, the survey's transects at 50 m, the
// structure orbited at 50 m from its facades on both layers — and landed at the planned home.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/plan.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace fs = std::filesystem;
using namespace kestrel::tasks;

namespace {

const fs::path kPlans = fs::path(KESTREL_SOURCE_DIR) / "../shared/data/plans";

struct Flown {
  PlanFlight plan;
  MissionResult result;
};

Flown fly(const std::string& name) {
  const auto file = kPlans / ("mavsdk_qgroundcontrol_" + name + ".plan");
  Flown f{plan_flight(read_plan(file), file.string()), {}};
  MissionConfig c;
  c.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  c.home = kestrel::gis::LatLonAlt{f.plan.home.lat_deg, f.plan.home.lon_deg, 0};
  c.area = Area{};
  c.path_enu_m = f.plan.path_enu_m;
  c.path_kind = f.plan.kind;
  c.alt_m = f.plan.takeoff_alt_m;
  c.scan_speed_mps = f.plan.speed_mps;
  c.swath_m = f.plan.swath_m;
  kestrel::kernel::VirtualClock clock;
  f.result = run_mission(c, clock, nullptr);
  return f;
}

double nearest_m(const MissionResult& r, const Eigen::Vector3d& enu) {
  double best = INFINITY;
  for (const auto& s : r.telemetry) {
    const Eigen::Vector3d p(s.pos_ned_m.y(), s.pos_ned_m.x(), -s.pos_ned_m.z());
    best = std::min(best, (p - enu).norm());
  }
  return best;
}

void expect_landed_without_failsafe(const MissionResult& r) {
  EXPECT_TRUE(r.finished);
  EXPECT_TRUE(r.landed);
  EXPECT_LT(r.landing_error_m, 0.5);
  EXPECT_EQ(std::count(r.modes_visited.begin(), r.modes_visited.end(), "failsafe"), 0);
  EXPECT_EQ(r.violation_count, 0u);
}

}  // namespace

TEST(PlanMission, WaypointPlanVisitsEachWaypointAtItsHeight) {
  const auto f = fly("sample");
  expect_landed_without_failsafe(f.result);
  for (const auto& w : f.plan.path_enu_m) EXPECT_LT(nearest_m(f.result, w), 2.0) << w.transpose();
}

TEST(PlanMission, SurveyFliesQgcsTransectsAtFiftyMetres) {
  const auto f = fly("sample_with_survey");
  expect_landed_without_failsafe(f.result);
  for (const auto& w : f.plan.path_enu_m) EXPECT_LT(nearest_m(f.result, w), 2.0) << w.transpose();
  for (const auto& s : f.result.telemetry)
    if (s.mode == "scan") {
      EXPECT_NEAR(s.position.alt_m, 50, 3);
    }
}

TEST(PlanMission, StructureIsOrbitedOnBothLayersAtTheFacadeDistance) {
  const auto f = fly("sample_with_structured_scan");
  expect_landed_without_failsafe(f.result);
  for (const auto& w : f.plan.path_enu_m) EXPECT_LT(nearest_m(f.result, w), 2.5) << w.transpose();
  bool top = false, bottom = false;
  for (const auto& s : f.result.telemetry) {
    if (s.mode != "scan") continue;
    top = top || std::abs(s.position.alt_m - 87.5) < 1;
    bottom = bottom || std::abs(s.position.alt_m - 62.5) < 1;
    // Never closer to the building than the distance asked, less the tracking error.
    const Eigen::Vector2d en(s.pos_ned_m.y(), s.pos_ned_m.x());
    EXPECT_GT(distance_to_polygon_m(f.plan.structure_en, en), 50 - 2.0);
  }
  EXPECT_TRUE(top);
  EXPECT_TRUE(bottom);
}
