// Scenarios in virtual time (PX4 failsafe_test style): the flight-modes chart flying the rigid-body
// RMAX through the EKF, commanded with protocol lines; outcomes checked against the simulator's truth.
#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/kernel/control/path.hpp"
#include "kestrel/kernel/sim/point_mass.hpp"
#include "scenario_harness.hpp"

using namespace kestrel::kernel;
using kestrel::kernel::testing::Rig;
using kestrel::kernel::testing::scenario_config;

namespace {

void take_off(Rig& rig, double alt = 20) {
  rig.send("{\"id\":1,\"cmd\":\"takeoff\",\"alt_m\":" + std::to_string(alt) + "}");
  ASSERT_EQ(rig.wait(1, 60), "done") << rig.error(1);
}

}  // namespace

TEST(Scenario, TakeoffReachesTheAltitudeWithinTolerance) {
  Rig rig(scenario_config());
  rig.send(R"({"id":1,"cmd":"takeoff","alt_m":20})");
  EXPECT_EQ(rig.replies().size(), 0u);  // accepted at the next tick
  rig.run(0.01);
  EXPECT_EQ(rig.status(1), "accepted");
  ASSERT_EQ(rig.wait(1, 60), "done");
  EXPECT_NEAR(rig.node().state().alt_m(), 20.0, 0.3);
  rig.run(10);  // and it stays there in hover
  EXPECT_NEAR(rig.node().state().alt_m(), 20.0, 0.3);
  EXPECT_LT(rig.node().state().pos_ned_m.head<2>().norm(), 0.5);
  EXPECT_EQ(rig.node().mode(), "hover");
}

TEST(Scenario, QuadrotorTakesOffToo) {
  Rig rig(scenario_config(sim::quadrotor_params()));
  take_off(rig, 10);
  rig.run(5);
  EXPECT_NEAR(rig.node().state().alt_m(), 10.0, 0.3);
}

TEST(Scenario, PathFollowingAt10mpsIn5mpsWindHasSmallCrossTrackError) {
  auto p = sim::rmax_params();
  p.wind.mean_ned_mps = {0, 5, 0};  // 5 m/s from the west, across most legs
  p.wind.gust_sigma_mps = 1.0;
  Rig rig(scenario_config(p));
  take_off(rig, 30);
  // A closed spline tour: long legs and gentle corners.
  std::vector<Eigen::Vector3d> wps{{0, 0, -30}, {300, 0, -30}, {400, 150, -30}, {300, 300, -30}, {0, 300, -30}, {-50, 150, -30}};
  std::string pts;
  for (size_t i = 1; i < wps.size(); ++i) {
    auto [lat, lon] = Rig::ll(wps[i].x(), wps[i].y());
    char b[96];
    std::snprintf(b, sizeof b, "%s[%.9f,%.9f,30]", pts.empty() ? "" : ",", lat, lon);
    pts += b;
  }
  rig.send("{\"id\":2,\"cmd\":\"follow_path\",\"speed_mps\":10,\"points\":[" + pts + "]}");
  PathLimits lim;
  lim.cruise_speed_mps = 10;
  SplinePath ref(wps, lim);
  double sum_sq = 0, vmax = 0;
  int n = 0;
  auto status = rig.wait(2, 200, [&] {
    const auto& s = rig.node().state();
    if (rig.node().mode() != "follow_path") return;
    double e = ref.distance_to(s.pos_ned_m);
    sum_sq += e * e, ++n;
    vmax = std::max(vmax, s.ground_speed_mps());
  });
  ASSERT_EQ(status, "done") << rig.error(2);
  double rms = std::sqrt(sum_sq / n);
  EXPECT_LT(rms, 0.5) << "cross-track RMS " << rms;
  EXPECT_GT(vmax, 9.0);  // it really flew at speed
  EXPECT_LT((rig.node().state().pos_ned_m - wps.back()).norm(), 1.0);
}

TEST(Scenario, LandsOnAGpsPointWithinHalfAMetre) {
  Rig rig(scenario_config());
  take_off(rig, 15);
  rig.send(Rig::goto_line(2, 40, -25, 15, 6));
  ASSERT_EQ(rig.wait(2, 60), "done");
  auto [lat, lon] = Rig::ll(60, -10);
  char line[160];
  std::snprintf(line, sizeof line, "{\"id\":3,\"cmd\":\"land\",\"lat\":%.10f,\"lon\":%.10f}", lat, lon);
  rig.send(line);
  ASSERT_EQ(rig.wait(3, 90), "done") << rig.error(3);
  const auto& s = rig.node().state();
  EXPECT_TRUE(s.on_ground);
  EXPECT_LT((s.pos_ned_m.head<2>() - Eigen::Vector2d(60, -10)).norm(), 0.5);
  EXPECT_LT(rig.sim().body().state().last_touchdown_speed_mps, 1.0);
  EXPECT_EQ(rig.node().mode(), "ground");
}

TEST(Scenario, ReturnHomeFliesBackAndLands) {
  Rig rig(scenario_config());
  take_off(rig, 15);
  rig.send(Rig::goto_line(2, -80, 60, 25, 8));
  ASSERT_EQ(rig.wait(2, 60), "done");
  rig.send(R"({"id":3,"cmd":"return_home"})");
  ASSERT_EQ(rig.wait(3, 120), "done");
  EXPECT_TRUE(rig.node().state().on_ground);
  EXPECT_LT(rig.node().state().pos_ned_m.head<2>().norm(), 0.5);
}

TEST(Scenario, ANewCommandSupersedesTheRunningOneBumplessly) {
  Rig rig(scenario_config());
  take_off(rig, 15);
  rig.send(Rig::goto_line(2, 200, 0, 15, 10));
  rig.run(8);
  double max_tilt = 0;
  rig.send(R"({"id":3,"cmd":"hover"})");
  rig.run(0.05);
  EXPECT_EQ(rig.status(2), "failed");
  EXPECT_NE(rig.error(2).find("superseded"), std::string::npos);
  EXPECT_EQ(rig.status(3), "done");
  rig.run(10, [&] {
    const auto& s = rig.node().state();
    max_tilt = std::max(max_tilt, std::hypot(s.roll_rad, s.pitch_rad));
  });
  EXPECT_LT(rig.node().state().vel_ned_mps.norm(), 0.3);
  EXPECT_LT(max_tilt, 0.61);  // braking near the 25 deg tilt limit (+10 deg attitude overshoot), no flip
  EXPECT_NEAR(rig.node().state().alt_m(), 15, 0.5);
}

TEST(Scenario, CommandsBreakingTheGeofenceAreRejectedBeforeTakingOff) {
  auto fc = scenario_config();
  // A fence with a notch (north/east metres): both ends of the path below are inside, its leg is not.
  fc.geofence = Geofence({{-100, -300}, {600, -300}, {600, -50}, {200, -50}, {200, 50}, {600, 50}, {600, 300}, {-100, 300}}, 120);
  Rig rig(fc);
  rig.send(R"({"id":10,"cmd":"takeoff","alt_m":150})");
  EXPECT_EQ(rig.status(10), "rejected");
  EXPECT_NE(rig.error(10).find("ceiling"), std::string::npos);
  take_off(rig, 20);
  rig.send(Rig::goto_line(2, 1500, 0, 20, 5));  // target outside the fence
  EXPECT_EQ(rig.status(2), "rejected");
  auto a = Rig::ll(400, -200), b = Rig::ll(400, 200);
  char line[256];
  std::snprintf(line, sizeof line, "{\"id\":3,\"cmd\":\"follow_path\",\"points\":[[%.9f,%.9f,20],[%.9f,%.9f,20]]}",
                a.first, a.second, b.first, b.second);
  rig.send(line);
  EXPECT_EQ(rig.status(3), "rejected");
  EXPECT_NE(rig.error(3).find("geofence: leg"), std::string::npos) << rig.error(3);
  // The same ends joined around the notch are fine.
  auto m1 = Rig::ll(100, -200), m2 = Rig::ll(100, 200);
  std::snprintf(line, sizeof line, "{\"id\":5,\"cmd\":\"follow_path\",\"points\":[[%.9f,%.9f,20],[%.9f,%.9f,20],[%.9f,%.9f,20],[%.9f,%.9f,20]]}",
                a.first, a.second, m1.first, m1.second, m2.first, m2.second, b.first, b.second);
  rig.send(line);
  EXPECT_EQ(rig.status(5), "");  // queued: accepted at the next tick
  rig.run(0.02);
  EXPECT_EQ(rig.status(5), "accepted");
  rig.send(R"({"id":4,"cmd":"goto","lat":1,"lon":2,"alt_m":10,"speed_mps":99})");
  EXPECT_EQ(rig.status(4), "rejected");  // beyond the vehicle's speed
}

TEST(ScenarioFailsafe, GeofenceBreachInFlightReturnsHome) {
  auto fc = scenario_config();
  fc.geofence = Geofence::circle(60, 120);
  fc.vehicle.wind.mean_ned_mps = {0, 0, 0};
  Rig rig(fc);
  take_off(rig, 15);
  rig.send(Rig::goto_line(2, 50, 0, 15, 8));
  ASSERT_EQ(rig.wait(2, 60), "done");
  // A strong gust front pushes the vehicle out while it hovers near the edge.
  rig.sim().body().wind().set({Eigen::Vector3d(25, 0, 0), 0, 3});
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "fs_fence_rth"; }, 60)) << rig.node().mode();
  rig.sim().body().wind().set({Eigen::Vector3d::Zero(), 0, 3});
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "ground"; }, 120)) << rig.node().mode();
  EXPECT_LT(rig.node().state().pos_ned_m.head<2>().norm(), 0.5);
}

TEST(ScenarioFailsafe, BatteryLowReturnsHomeAndCriticalLands) {
  Rig rig(scenario_config());
  take_off(rig, 20);
  rig.send(Rig::goto_line(2, 100, 50, 20, 8));
  rig.run(5);
  rig.sim().body().battery().set_percent(24.0);
  rig.run(0.1);
  EXPECT_EQ(rig.node().mode(), "fs_battery_rth");
  EXPECT_EQ(rig.status(2), "failed");
  rig.send(Rig::goto_line(3, 0, 50, 20, 8));
  rig.run(0.1);
  EXPECT_EQ(rig.status(3), "rejected");  // the failsafe owns the vehicle
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "ground"; }, 120)) << rig.node().mode();
  EXPECT_LT(rig.node().state().pos_ned_m.head<2>().norm(), 0.5);

  Rig rig2(scenario_config());
  take_off(rig2, 20);
  rig2.send(Rig::goto_line(2, 100, 50, 20, 8));
  rig2.run(6);
  Eigen::Vector2d where = rig2.node().state().pos_ned_m.head<2>();
  rig2.sim().body().battery().set_percent(9.0);
  rig2.run(0.1);
  EXPECT_EQ(rig2.node().mode(), "fs_battery_land");
  ASSERT_TRUE(rig2.wait_until([&] { return rig2.node().state().on_ground; }, 60));
  EXPECT_LT((rig2.node().state().pos_ned_m.head<2>() - where).norm(), 8.0);  // landed where it was
}

TEST(ScenarioFailsafe, GpsLossHoldsOnInertialDataThenLands) {
  Rig rig(scenario_config());
  take_off(rig, 20);
  Eigen::Vector3d p0 = rig.node().state().pos_ned_m;
  rig.sim().sensors().set_gps_available(false);
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "fs_gps_hold"; }, 3));
  rig.run(4);  // holding on inertial data (hold is 5 s in this configuration)
  EXPECT_LT((rig.node().state().pos_ned_m - p0).norm(), 3.0);
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "ground"; }, 90)) << rig.node().mode();
  EXPECT_LT((rig.node().state().pos_ned_m.head<2>() - p0.head<2>()).norm(), 5.0);
  EXPECT_LT(rig.sim().body().state().last_touchdown_speed_mps, 1.5);
}

TEST(ScenarioFailsafe, AShortGpsGapIsRiddenThrough) {
  Rig rig(scenario_config());
  take_off(rig, 20);
  rig.send(Rig::goto_line(2, 120, 0, 20, 8));
  rig.run(3);
  rig.sim().sensors().set_gps_available(false);
  double worst = 0;
  rig.run(0.8, [&] { worst = std::max(worst, (rig.node().estimate().pos_ned_m - rig.node().state().pos_ned_m).norm()); });
  rig.sim().sensors().set_gps_available(true);
  EXPECT_EQ(rig.node().mode(), "goto");  // below the 1 s timeout: no failsafe
  EXPECT_LT(worst, 0.5);
  ASSERT_EQ(rig.wait(2, 60), "done");
}

TEST(ScenarioFailsafe, GroundLinkLossHoversThenReturnsHome) {
  auto fc = scenario_config();
  fc.failsafe.ground_link = true;
  Rig rig(fc);
  rig.node().set_ground_link(true);
  take_off(rig, 20);
  rig.send(Rig::goto_line(2, 60, 60, 20, 8));
  ASSERT_EQ(rig.wait(2, 60), "done");
  rig.node().set_ground_link(false);
  rig.run(2.5);
  EXPECT_EQ(rig.node().mode(), "fs_link_hold");
  Eigen::Vector3d hold = rig.node().state().pos_ned_m;
  rig.run(5);
  EXPECT_LT((rig.node().state().pos_ned_m - hold).norm(), 1.0);
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "fs_link_rth"; }, 10));
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().mode() == "ground"; }, 120)) << rig.node().mode();
  EXPECT_LT(rig.node().state().pos_ned_m.head<2>().norm(), 0.5);
}

TEST(ScenarioFailsafe, GroundLinkBackBeforeTheTimeoutResumesControl) {
  auto fc = scenario_config();
  fc.failsafe.ground_link = true;
  Rig rig(fc);
  rig.node().set_ground_link(true);
  take_off(rig, 20);
  rig.node().set_ground_link(false);
  rig.run(3);
  EXPECT_EQ(rig.node().mode(), "fs_link_hold");
  rig.node().set_ground_link(true);
  rig.run(0.1);
  EXPECT_EQ(rig.node().mode(), "hover");
  rig.send(Rig::goto_line(5, 10, 0, 20, 5));
  EXPECT_EQ(rig.wait(5, 30), "done");
}

TEST(ScenarioFailsafe, LostNodeLinkHoversThenLands) {
  auto fc = scenario_config();
  fc.failsafe.node_link = true;
  Rig rig(fc);
  take_off(rig, 20);
  rig.node().set_node_link(false);
  rig.run(0.1);
  EXPECT_EQ(rig.node().mode(), "fs_node_lost");
  ASSERT_TRUE(rig.wait_until([&] { return rig.node().state().on_ground; }, 60));
  EXPECT_EQ(rig.node().mode(), "ground");
}

TEST(Scenario, AFailingModeFallsBackToHover) {
  Rig rig(scenario_config());
  take_off(rig, 20);
  rig.node().inject("cmd.nothing");  // ignored
  // A vision landing with no pad source fails: the chart falls back to hover.
  rig.node().inject("mode.failed");
  rig.run(0.1);
  EXPECT_EQ(rig.node().mode(), "hover");
}

TEST(Scenario, SameRunTwiceGivesByteIdenticalTraceAndTelemetry) {
  auto fly = [] {
    auto p = sim::rmax_params();
    p.wind.gust_sigma_mps = 1.5;
    Rig rig(scenario_config(p), true);
    std::string tel;
    rig.send(R"({"id":1,"cmd":"takeoff","alt_m":12})");
    rig.wait(1, 40, [&] { tel += kestrel::kernel::server::telemetry_line(rig.node().telemetry(Time{0})) + "\n"; });
    rig.send(Rig::goto_line(2, 30, 30, 12, 6));
    rig.wait(2, 40, [&] { tel += kestrel::kernel::server::telemetry_line(rig.node().telemetry(Time{0})) + "\n"; });
    return rig.trace() + tel;
  };
  std::string a = fly(), b = fly();
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
}

// Execution monitoring: a rule over the node's signals, violated while climbing through 20 m, is the
// chart event monitor.<rule> in the tick that sees it, and the chart reacts (stops climbing, hovers);
// without the rule the same chart climbs on to 40 m.
TEST(ExecutionMonitor, AViolationIsAChartEventInTheTickThatSeesIt) {
  const auto climb = [](bool monitored, double* first_above, double* max_alt) {
    auto fc = scenario_config();
    fc.chart = std::string(KESTREL_SOURCE_DIR) + "/tests/kernel/data/monitored_climb.scxml";
    if (monitored) fc.monitors = {{"ceiling", "always state.alt_m < 20"}};
    Rig rig(fc, true);
    *first_above = NAN;
    *max_alt = 0;
    rig.run(40, [&] {
      const double alt = rig.node().estimate().alt_m();
      if (alt >= 20 && std::isnan(*first_above)) *first_above = rig.t_s();
      *max_alt = std::max(*max_alt, rig.node().state().alt_m());
    });
    std::vector<MonitorViolation> v = rig.node().violations();
    EXPECT_EQ(rig.node().mode(), monitored ? "hold" : "climb");
    if (monitored) {
      EXPECT_NE(rig.trace().find("\"event\":\"monitor.ceiling\""), std::string::npos);
    }
    return v;
  };
  double first = 0, max_alt = 0;
  const auto v = climb(true, &first, &max_alt);
  // the first episode; hovering at the altitude where it stopped, the estimate goes back and forth
  // across 20 m, and each new episode is reported again
  ASSERT_GE(v.size(), 1u);
  EXPECT_EQ(v[0].rule, "ceiling");
  EXPECT_GE(v[0].t_s, first - 1e-9);  // the next tick sees the state the previous one ended in
  EXPECT_LE(v[0].t_s, first + 0.011);
  EXPECT_LT(max_alt, 26);
  double first_free = 0, max_free = 0;
  EXPECT_TRUE(climb(false, &first_free, &max_free).empty());
  EXPECT_GT(max_free, 38);
}

// A rule that does not parse names the rule and the column; an optional rule naming a state the
// chart does not have is left out instead.
TEST(ExecutionMonitor, BadRulesAreErrorsAndOptionalOnesFollowTheChart) {
  auto fc = scenario_config();
  sim::SimulatedUav uav(fc.vehicle, kestrel::kernel::testing::kHome);
  fc.monitors = {{"broken", "always (state.alt_m > )"}};
  try {
    FlightNode node(fc, uav.vehicle(), nullptr);
    ADD_FAILURE() << "a broken rule was accepted";
  } catch (const MonitorRuleError& e) {
    EXPECT_NE(std::string(e.what()).find("column 23: monitor rule 'broken'"), std::string::npos) << e.what();
  }
  // flight_modes has no state scan
  fc.monitors = {{"scan_only", "always (in.scan -> state.alt_m > 10)", true}};
  EXPECT_TRUE(FlightNode(fc, uav.vehicle(), nullptr).monitored_rules().empty());
  fc.monitors.push_back({"low", "always state.alt_m < 200"});
  {
    FlightNode node(fc, uav.vehicle(), nullptr);
    ASSERT_EQ(node.monitored_rules().size(), 1u);
    EXPECT_EQ(node.monitored_rules()[0].name, "low");
  }
  fc.monitors.pop_back();
  fc.monitors[0].optional = false;
  EXPECT_THROW(FlightNode(fc, uav.vehicle(), nullptr), MonitorRuleError);
  fc.monitors = {{"bad name", "always true"}};
  EXPECT_THROW(FlightNode(fc, uav.vehicle(), nullptr), MonitorRuleError);
}

// The flight node flies whatever Vehicle it is handed: here the point mass, a set-point-level vehicle
// with no estimator, battery, GPS or pan-tilt unit (as a MAVLink autopilot would be, seen from the
// node). The same chart takes off, flies to a GPS point and lands there; take-off needs no GPS fix,
// set_ptu is refused for want of a unit, the battery signal stays at 100 %.
TEST(Scenario, TheNodeFliesAnyVehicleThePointMassToo) {
  auto fc = scenario_config();
  PointMassVehicle pm({}, kestrel::kernel::testing::kHome, "pm");
  FlightNode node(fc, pm, nullptr);
  std::vector<std::string> replies;
  auto send = [&](const std::string& line) {
    node.submit(server::parse_line(line).command, [&](const std::string& r) { replies.push_back(r); });
  };
  Time t{0};
  node.start(t);
  auto run_until = [&](const std::string& want, double max_s) {
    for (long i = 0; i < std::lround(max_s * 100); ++i) {
      if (!replies.empty() && replies.back().find(want) != std::string::npos) return true;
      t += std::chrono::milliseconds(10);
      node.tick(t, 0.01);
    }
    return false;
  };
  send(R"({"id":1,"cmd":"set_ptu","pan_deg":10,"tilt_deg":-30})");
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_NE(replies[0].find("no pan-tilt unit"), std::string::npos) << replies[0];
  send(R"({"id":2,"cmd":"takeoff","alt_m":12})");
  ASSERT_TRUE(run_until("{\"id\":2,\"status\":\"done\"", 30)) << (replies.empty() ? "" : replies.back());
  EXPECT_NEAR(pm.state().alt_m(), 12, 0.3);
  EXPECT_EQ(&node.vehicle(), &pm);
  EXPECT_EQ(node.telemetry(t).battery_pct, 100.0);
  auto [lat, lon] = Rig::ll(30, -20);
  char line[160];
  std::snprintf(line, sizeof line, "{\"id\":3,\"cmd\":\"land\",\"lat\":%.10f,\"lon\":%.10f}", lat, lon);
  send(line);
  ASSERT_TRUE(run_until("{\"id\":3,\"status\":\"done\"", 60)) << replies.back();
  EXPECT_TRUE(pm.state().on_ground);
  EXPECT_LT((pm.state().pos_ned_m.head<2>() - Eigen::Vector2d(30, -20)).norm(), 0.5);
  EXPECT_EQ(node.mode(), "ground");
}
