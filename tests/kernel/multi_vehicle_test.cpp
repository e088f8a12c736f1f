// Several vehicles in one lockstep simulation: two simulated UAVs, each its own airframe and flight
// stack with its own flight node and chart instance, on one virtual-time executive; a 10 Hz loop plays
// each one's plan as protocol lines, the next when the previous is done. Both fly their plans, their
// tracks cross 10 m apart in height, they land where they should, and neither disturbs the other: each
// flies bit for bit as it does alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <deque>
#include <memory>
#include <sstream>

#include "kestrel/hcsm/trace.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"

using namespace kestrel::kernel;

namespace {

const kestrel::gis::LatLonAlt kHome1{58.3950, 15.5780, 0};

/// One UAV with its node, its trace and its plan.
struct Flyer {
  Flyer(const std::string& name, const kestrel::gis::LatLonAlt& home, uint64_t seed, std::vector<std::string> plan)
      : uav(params(seed), home, name), sink(trace), plan(plan.begin(), plan.end()) {
    FlightNodeConfig fc;
    fc.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
    fc.geofence = Geofence::circle(1000, 120);
    fc.parameters = {{"rth_speed_mps", 6}, {"ground_lost_rth_s", 10}, {"gps_hold_s", 5}, {"node_lost_land_s", 3}};
    node = std::make_unique<FlightNode>(fc, uav.vehicle(), &sink);
  }
  static sim::VehicleParams params(uint64_t seed) {
    auto p = sim::rmax_params();
    p.seed = seed;
    p.wind.gust_sigma_mps = 1.0;
    return p;
  }
  /// Sends the next line of the plan when the last one is done; false once a command failed.
  void play() {
    if (!last.empty() && last.find("\"status\":\"done\"") == std::string::npos) {
      if (last.find("\"rejected\"") != std::string::npos || last.find("\"failed\"") != std::string::npos) failed = last;
      return;
    }
    if (plan.empty()) return;
    auto p = kestrel::kernel::server::parse_line(plan.front());
    ASSERT_EQ(p.kind, server::ParsedLine::Kind::kCommand) << plan.front();
    plan.pop_front();
    last = "sent";
    node->submit(p.command, [this](const std::string& r) { last = r; });
  }
  /// Where the UAV really is, in the NED frame of `common`.
  Eigen::Vector3d in(const HomeFrame& common) const {
    const auto g = HomeFrame(uav.vehicle().home()).to_geodetic(node->state().pos_ned_m);
    return common.to_ned(g.lat_deg, g.lon_deg, g.alt_m);
  }
  bool plan_done() const { return plan.empty() && last.find("\"status\":\"done\"") != std::string::npos; }

  sim::SimulatedUav uav;
  std::ostringstream trace;
  kestrel::hcsm::JsonlTraceSink sink;
  std::unique_ptr<FlightNode> node;
  std::deque<std::string> plan;
  std::string last, failed;
};

std::string at(const HomeFrame& f, int id, const char* cmd, double n, double e, double alt, const char* extra = "") {
  const auto g = f.to_geodetic(Eigen::Vector3d(n, e, 0));
  char line[256];
  std::snprintf(line, sizeof line, "{\"id\":%d,\"cmd\":\"%s\",\"lat\":%.10f,\"lon\":%.10f%s%s}", id, cmd, g.lat_deg,
                g.lon_deg, alt > 0 ? (",\"alt_m\":" + std::to_string(alt)).c_str() : "", extra);
  return line;
}

// Their tracks cross, at different heights. UAV 1 from kHome1: up to 20 m, to 100 m north and 60 m east,
// lands there. UAV 2 from 80 m east of kHome1: up to 30 m, to 100 m north and 80 m west of its home
// (100 m north of kHome1), back home and lands.
const Eigen::Vector2d kLand1(100, 60);
std::vector<std::string> plan1() {
  HomeFrame f(kHome1);
  return {R"({"id":1,"cmd":"takeoff","alt_m":20})", at(f, 2, "goto", kLand1.x(), kLand1.y(), 20, ",\"speed_mps\":5"),
          at(f, 3, "land", kLand1.x(), kLand1.y(), 0)};
}
kestrel::gis::LatLonAlt home2() { return HomeFrame(kHome1).to_geodetic(Eigen::Vector3d(0, 80, 0)); }
std::vector<std::string> plan2() {
  HomeFrame f(home2());
  return {R"({"id":1,"cmd":"takeoff","alt_m":30})", at(f, 2, "goto", 100, -80, 30, ",\"speed_mps\":10"),
          R"({"id":3,"cmd":"return_home"})"};
}

struct Approach {
  double closest_m = INFINITY;        ///< in 3D
  double closest_plan_m = INFINITY;   ///< seen from above
};

/// Runs the flyers on one executive for `seconds` of virtual time; returns how close two came.
Approach fly(std::vector<Flyer*> flyers, double seconds) {
  Executive exec;
  for (auto* f : flyers) exec.add_loop({f->uav.vehicle().name() + ".flight", 100, [f](Time now, double dt) { f->node->tick(now, dt); }});
  exec.add_loop({"plans", 10, [&](Time, double) {
                   for (auto* f : flyers) f->play();
                 }});
  const HomeFrame common(kHome1);
  Approach a;
  exec.add_loop({"separation", 10, [&](Time, double) {
                   if (flyers.size() != 2) return;
                   const Eigen::Vector3d d = flyers[0]->in(common) - flyers[1]->in(common);
                   a.closest_m = std::min(a.closest_m, d.norm());
                   a.closest_plan_m = std::min(a.closest_plan_m, d.head<2>().norm());
                 }});
  VirtualClock clock;
  for (auto* f : flyers) f->node->start(clock.now());
  exec.run_lockstep(clock, from_seconds(seconds));
  return a;
}

}  // namespace

TEST(MultiVehicle, TwoUavsFlyTheirPlansInOneLockstepSimulation) {
  Flyer a("uav1", kHome1, 1, plan1()), b("uav2", home2(), 2, plan2());
  const Approach near = fly({&a, &b}, 150);
  ASSERT_TRUE(a.failed.empty()) << a.failed;
  ASSERT_TRUE(b.failed.empty()) << b.failed;
  EXPECT_TRUE(a.plan_done()) << a.last;
  EXPECT_TRUE(b.plan_done()) << b.last;
  // Each landed where its plan said, in its own frame, and each chart is back on the ground.
  EXPECT_TRUE(a.node->state().on_ground && b.node->state().on_ground);
  EXPECT_LT((a.node->state().pos_ned_m.head<2>() - kLand1).norm(), 0.5);
  EXPECT_LT(b.node->state().pos_ned_m.head<2>().norm(), 0.5);
  EXPECT_EQ(a.node->mode(), "ground");
  EXPECT_EQ(b.node->mode(), "ground");
  // Kept apart by their heights where their tracks cross: close seen from above, never in 3D.
  std::printf("closest approach %.1f m, %.1f m seen from above\n", near.closest_m, near.closest_plan_m);
  EXPECT_LT(near.closest_plan_m, 5.0);  // 1.5 m: UAV 2 passes over UAV 1
  EXPECT_GT(near.closest_m, 9.0);       // 10.0 m: the difference of their heights
  const HomeFrame common(kHome1);
  EXPECT_NEAR((a.in(common) - b.in(common)).norm(), std::hypot(100 - 0, 60 - 80), 1.0);  // landing points
  EXPECT_NE(a.trace.str().find("\"cmd.takeoff\""), std::string::npos);
  EXPECT_NE(a.trace.str(), b.trace.str());
  EXPECT_NE(a.uav.airframe().true_state().pos_ned_m, b.uav.airframe().true_state().pos_ned_m);

  // No cross-talk: UAV 1 alone, for the same 150 s, flies bit for bit as it did beside UAV 2.
  Flyer alone("uav1", kHome1, 1, plan1());
  fly({&alone}, 150);
  EXPECT_EQ(alone.node->state().pos_ned_m, a.node->state().pos_ned_m);
  EXPECT_EQ(alone.trace.str(), a.trace.str());
}
