// Scenarios: the push-button mission's failsafes (tasks/charts/push_button_mission.scxml), each
// triggered by a fault injected into the simulated UAV (kernel/sim/faults.hpp) or by a fence zone the
// scan runs into. Each ends on the ground, with the chart's reaction among the states it entered and
// in its trace, and the mission's outcome saying why it ended.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/tasks/failsafe.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/plan.hpp"
#include "kestrel/tasks/plan_flight.hpp"
#include "fly_mission.hpp"

using kestrel::kernel::sim::parse_fault;
using kestrel::tasks::MissionConfig;
using kestrel::tasks::MissionResult;

namespace {

constexpr double kFaultAt = 90;  // simulated seconds: well into the default area's scan

using kestrel::tasks::testing::fly;

MissionConfig config(std::vector<std::string> faults = {}) {
  MissionConfig c = kestrel::tasks::testing::shipped_chart_config();
  for (const auto& f : faults) c.faults.push_back(parse_fault(f));
  return c;
}

/// The telemetry sample at (or just after) `t_s`.
const kestrel::tasks::TelemetrySample& sample_at(const MissionResult& r, double t_s) {
  for (const auto& s : r.telemetry)
    if (s.t_s >= t_s - 1e-9) return s;
  return r.telemetry.back();
}

/// Whether `states` were entered in this order (others may come between).
bool entered_in_order(const MissionResult& r, const std::vector<std::string>& states) {
  auto it = r.modes_visited.begin();
  for (const auto& s : states) {
    it = std::find(it, r.modes_visited.end(), s);
    if (it == r.modes_visited.end()) return false;
    ++it;
  }
  return true;
}

std::string visited(const MissionResult& r) {
  std::string out;
  for (const auto& m : r.modes_visited) out += m + " ";
  return out;
}

double first_event_t(const MissionResult& r, const std::string& e) {
  for (const auto& [t, name] : r.failsafe_events)
    if (name == e) return t;
  return -1;
}

Eigen::Vector2d en(const kestrel::tasks::TelemetrySample& s) { return kestrel::kernel::HomeFrame::en_of_ned(s.pos_ned_m); }

void expect_on_the_ground(const MissionResult& r) {
  EXPECT_TRUE(r.finished) << visited(r);
  EXPECT_TRUE(r.landed);
  EXPECT_EQ(r.modes_visited.back(), "landed");
  EXPECT_TRUE(r.telemetry.back().on_ground);
}

}  // namespace

TEST(MissionFailsafe, WithoutFaultsTheMissionEndsAsPlanned) {
  auto r = fly(config());
  expect_on_the_ground(r);
  EXPECT_TRUE(r.outcome.empty()) << r.outcome;
  EXPECT_TRUE(r.failsafe_events.empty());
  EXPECT_EQ(sample_at(r, kFaultAt).mode, "scan");  // the faults below strike while scanning
}

TEST(MissionFailsafe, BatteryLowDuringTheScanReturnsHomeAndLands) {
  std::string trace;
  auto r = fly(config({"battery:24@90"}), &trace);
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_battery_return", "fs_return_land", "landed"})) << visited(r);
  EXPECT_EQ(std::count(r.modes_visited.begin(), r.modes_visited.end(), "return"), 0) << visited(r);
  EXPECT_NEAR(first_event_t(r, "battery.low"), kFaultAt, 0.05);
  EXPECT_EQ(r.outcome, "battery low: returned to the nearest rally point or home and landed");
  EXPECT_LT(r.landing_error_m, 0.5);
  EXPECT_LT(r.coverage, 0.8);  // the scan was cut short
  // The trace shows the chart taking the event: a macrostep on battery.low entering the return.
  EXPECT_NE(trace.find(R"("event":"battery.low")"), std::string::npos);
  EXPECT_NE(trace.find("fs_battery_return"), std::string::npos);
}

TEST(MissionFailsafe, ALowCapacityBatteryReturnsThenLandsWhereItIsWhenCritical) {
  // A small battery (341 Wh: low after about 100 s of flight) whose critical threshold is near its low
  // one: critical comes some 7 s into the return, far from home.
  auto c = config();
  c.vehicle.battery.capacity_Wh = 341;
  c.vehicle.battery.critical_pct = 20;
  auto r = fly(c);
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_battery_return", "fs_battery_land", "landed"})) << visited(r);
  const double low = first_event_t(r, "battery.low"), critical = first_event_t(r, "battery.critical");
  ASSERT_GT(low, 0);
  ASSERT_GT(critical, low);
  EXPECT_EQ(sample_at(r, low - 0.1).mode, "scan");
  EXPECT_EQ(r.outcome, "battery critical: landed where it was");
  // Landed where it was when critical struck (the descent drifts little), not at home.
  EXPECT_LT((en(r.telemetry.back()) - en(sample_at(r, critical))).norm(), 8.0);
  EXPECT_GT(r.landing_error_m, 20.0);
}

TEST(MissionFailsafe, CriticalBatteryLandsWhereItIs) {
  auto r = fly(config({"battery:9@90"}));
  expect_on_the_ground(r);
  // Low and critical come in the same period; critical wins.
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_battery_land", "landed"})) << visited(r);
  EXPECT_EQ(r.outcome, "battery critical: landed where it was");
  EXPECT_LT((en(r.telemetry.back()) - en(sample_at(r, kFaultAt))).norm(), 8.0);
}

TEST(MissionFailsafe, EnteringAnExclusionZoneGoesBackOutHoldsThenReturnsHome) {
  auto c = config();
  // A 15 m no-fly circle in the middle of the area: a scan line runs into it.
  const auto home = kestrel::tasks::default_home(c.area);
  kestrel::kernel::HomeFrame frame(home);
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();
  for (const auto& v : c.area.vertices) mid += frame.to_en(v) / static_cast<double>(c.area.vertices.size());
  c.geofence = kestrel::kernel::Geofence({kestrel::kernel::GeofenceZone{false, {}, {mid.y(), mid.x()}, 15}}, 120);
  auto r = fly(c);
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_fence_back", "fs_fence_hold", "fs_fence_return", "fs_return_land", "landed"}))
      << visited(r);
  const double breach = first_event_t(r, "geofence.breach");
  ASSERT_GT(breach, 0);
  EXPECT_LT((en(sample_at(r, breach)) - mid).norm(), 15.5);  // raised on entering the circle
  // Back out of the no-fly circle, the hold is outside it, where the breach was (8 m/s: a few
  // metres in before it turned back).
  int held = 0;
  for (const auto& s : r.telemetry) {
    if (s.mode == "fs_fence_hold") {
      ++held;
      EXPECT_GT((en(s) - mid).norm(), 14.8) << s.t_s;
      EXPECT_LT((en(s) - en(sample_at(r, breach))).norm(), 2.0) << s.t_s;
    }
  }
  EXPECT_GT(held, 20);  // 3 s at 10 samples a second
  EXPECT_EQ(r.outcome, "geofence breached: went back inside, returned to the nearest rally point or home and landed");
  EXPECT_LT(r.landing_error_m, 0.5);
}

TEST(MissionFailsafe, AFailsafeReturnGoesToTheNearestRallyPoint) {
  // Where the battery will run low (the same flight up to then), and rally points 25 m and 300 m
  // from there: the near one is nearer than home.
  const Eigen::Vector2d where = en(sample_at(fly(config()), kFaultAt));
  const Eigen::Vector2d near_rally = where + Eigen::Vector2d(25, 0);
  ASSERT_GT(where.norm(), 50.0);
  auto c = config({"battery:24@90"});
  c.rally_en_m = {where + Eigen::Vector2d(0, 300), near_rally};
  auto r = fly(c);
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_battery_return", "fs_return_land", "landed"})) << visited(r);
  EXPECT_LT((en(r.telemetry.back()) - near_rally).norm(), 0.5);
  EXPECT_GT(r.landing_error_m, 20.0);  // not at home
}

TEST(MissionFailsafe, GroundLinkLossReturnsHome) {
  auto r = fly(config({"link-off@90"}));
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_link_return", "fs_return_land", "landed"})) << visited(r);
  EXPECT_NEAR(first_event_t(r, "link.ground_lost"), kFaultAt + 2.0, 0.05);  // after the 2 s grace
  EXPECT_EQ(r.outcome, "ground link lost: returned to the nearest rally point or home and landed");
  EXPECT_LT(r.landing_error_m, 0.5);
}

TEST(MissionFailsafe, AShortLinkDropIsRiddenThrough) {
  auto r = fly(config({"link-off@90-91.5"}));
  expect_on_the_ground(r);
  EXPECT_TRUE(r.outcome.empty()) << r.outcome;
  EXPECT_TRUE(r.failsafe_events.empty());
}

TEST(MissionFailsafe, GpsLossHoldsOnInertialDataThenLandsWhereItIs) {
  auto r = fly(config({"gps-off@90"}));
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_gps_hold", "fs_gps_land", "landed"})) << visited(r);
  const double lost = first_event_t(r, "gps.lost");
  EXPECT_NEAR(lost, kFaultAt + 1.0, 0.3);  // the 1 s GPS timeout
  EXPECT_EQ(r.outcome, "GPS lost: held on inertial data, then landed where it was");
  EXPECT_LT((en(r.telemetry.back()) - en(sample_at(r, lost))).norm(), 10.0);
}

TEST(MissionFailsafe, GpsBackDuringTheHoldReturnsHome) {
  auto r = fly(config({"gps-off@90-93"}));
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"scan", "fs_gps_hold", "fs_gps_return", "fs_return_land", "landed"})) << visited(r);
  EXPECT_GT(first_event_t(r, "gps.restored"), first_event_t(r, "gps.lost"));
  EXPECT_EQ(r.outcome, "GPS lost and back during the hold: returned to the nearest rally point or home and landed");
  EXPECT_LT(r.landing_error_m, 0.5);
}

TEST(MissionFailsafe, FaultSpecsAreCheckedAndReadBack) {
  for (const char* spec : {"battery:24@90", "gps-off@10", "gps-off@10-12.5", "link-off@0-3"})
    EXPECT_EQ(kestrel::kernel::sim::to_string(parse_fault(spec)), spec);
  for (const char* bad : {"battery:24", "battery:140@3", "gps-off@x", "gps-off@5-2", "smoke@3", "link-off@-1", "gps-off@nan"})
    EXPECT_THROW(parse_fault(bad), std::invalid_argument) << bad;
  try {
    parse_fault("smoke@3");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected battery:PCT@T"), std::string::npos) << e.what();
  }
}

TEST(MissionFailsafe, APlansFenceZonesAndRallyPointsReachTheFlightNode) {
  // The fixture: an inclusion circle of 500 m and an exclusion circle of 30 m, one rally point.
  const std::string file = std::string(KESTREL_SOURCE_DIR) + "/tests/tasks/data/fenced_waypoints.plan";
  const auto flight = kestrel::tasks::plan_flight(kestrel::tasks::read_plan(file), file);
  const auto fence = kestrel::tasks::geofence_of(flight, file);
  ASSERT_EQ(fence.zones().size(), 2u);
  EXPECT_TRUE(fence.zones()[0].inclusion);
  EXPECT_FALSE(fence.zones()[1].inclusion);
  const kestrel::kernel::HomeFrame frame(flight.home);
  const auto no_fly = frame.to_ned(47.399, 8.544, 10);  // the exclusion circle's centre
  EXPECT_FALSE(fence.contains(no_fly));
  EXPECT_TRUE(fence.contains(Eigen::Vector3d(0, 0, -10)));  // home
  ASSERT_EQ(flight.rally_en.size(), 1u);
  // Flown with the plan's zones and rally point and a low battery, the return ends at whichever
  // of home and the rally point is nearer (home here: the rally point lies behind it; the choice
  // itself is AFailsafeReturnGoesToTheNearestRallyPoint), and the zones raise no breach.
  auto c = config({"battery:24@20"});
  c.home = kestrel::gis::LatLonAlt{flight.home.lat_deg, flight.home.lon_deg, 0};
  c.area = kestrel::tasks::Area{};
  c.path_enu_m = flight.path_enu_m;
  c.path_kind = flight.kind;
  c.alt_m = flight.takeoff_alt_m;
  c.scan_speed_mps = flight.speed_mps;
  c.geofence = fence;
  c.rally_en_m = flight.rally_en;
  auto r = fly(c);
  expect_on_the_ground(r);
  EXPECT_TRUE(entered_in_order(r, {"fs_battery_return", "fs_return_land", "landed"})) << visited(r);
  EXPECT_EQ(std::count_if(r.failsafe_events.begin(), r.failsafe_events.end(),
                          [](const auto& e) { return e.second == "geofence.breach"; }),
            0);
  const Eigen::Vector2d at_low = en(sample_at(r, 20.0)), end = en(r.telemetry.back());
  const Eigen::Vector2d target = (at_low - flight.rally_en[0]).norm() < at_low.norm() ? flight.rally_en[0] : Eigen::Vector2d::Zero();
  EXPECT_LT((end - target).norm(), 0.5);
}
