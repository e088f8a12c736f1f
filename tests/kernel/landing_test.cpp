// Vision-based landing on a 1 m marker pad (kernel/marker_landing.hpp): a simulated quadrotor on its
// GPS flight stack (GPS noise and wandering bias, gusts) approaches where the pad was surveyed (40 cm
// off), hands over to the downward camera when the pad is seen (rendered frames, the marker detector,
// the pad tracker placing it with the GPS estimate), descends and lands; the error is the true
// distance from the pad's centre. The phase machine's unit tests drive it with a scripted source.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "kestrel/kernel/marker_landing.hpp"
#include "kestrel/kernel/sim/pad_camera.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"

using namespace kestrel;
using namespace kestrel::kernel;

namespace {

class ScriptedPad final : public LandingTargetSource {
 public:
  std::optional<Eigen::Vector3d> pad_ned_m(double& seen_at_s) const override {
    seen_at_s = stamp;
    return pad;
  }
  std::optional<Eigen::Vector3d> pad;
  double stamp = 0;
};

VehicleState hovering(double alt_m, Eigen::Vector2d ne = Eigen::Vector2d::Zero()) {
  VehicleState s;
  s.pos_ned_m = {ne.x(), ne.y(), -alt_m};
  s.on_ground = false;
  return s;
}

struct LandingRun {
  double error_m = 0;
  bool landed = false;
  int retries = 0;
  bool handed_over = false;
  MarkerLandingPhase phase = MarkerLandingPhase::kApproach;
  int frames = 0, seen = 0;
};

/// Take-off to 8 m, fly 12 m from the pad, then land on it. `occlude` covers the pad for that
/// interval of landing-mode time (seconds).
LandingRun land(uint64_t seed, std::pair<double, double> occlude = {-1, -1}, Eigen::Vector2d surveyed_ne = {0.4, -0.3}) {
  sim::VehicleParams vp = sim::quadrotor_params();
  vp.seed = seed;
  vp.wind.mean_ned_mps = {1.5, -1.0, 0};
  vp.wind.gust_sigma_mps = 0.5;
  const gis::LatLonAlt home{58.39, 15.57, 0};
  sim::SimulatedUav uav(vp, home, "uav");
  sim::PadCameraParams pc;
  pc.pad_ne_m = {0.0, 0.0};  // the pad is at home
  pc.pad_size_m = 1.0;
  pc.marker_id = 7;
  pc.seed = seed;
  sim::PadCamera camera(uav.airframe().body(), home, pc);
  ControlGains g;
  std::unique_ptr<ControlMode> mode = make_takeoff(uav.vehicle().state(), 8, g);
  int stage = 0;
  MarkerLanding* landing = nullptr;
  double land_t = 0;
  const double dt = 0.01;
  LandingRun out;
  for (double t = 0; t < 240; t += dt) {
    Setpoint sp;
    const ModeStatus st = mode->update(uav.vehicle().state(), dt, sp);
    if (stage == 0 && st == ModeStatus::kDone) {
      mode = make_goto({9, 8, -8}, 3, g), stage = 1;
    } else if (stage == 1 && st == ModeStatus::kDone) {
      auto m = std::make_unique<MarkerLanding>(&camera.target(), surveyed_ne);
      landing = m.get();
      mode = std::move(m), stage = 2;
    } else if (stage == 2 && st != ModeStatus::kRunning) {
      break;
    }
    uav.vehicle().send(sp);
    uav.vehicle().advance(dt);
    if (stage == 2) {
      land_t += dt;
      camera.set_occluded(land_t >= occlude.first && land_t < occlude.second);
      camera.step(t, uav.flight_stack().nav());
      static MarkerLandingPhase last = MarkerLandingPhase::kApproach;
      if (std::getenv("LANDING_DEBUG") && landing && landing->phase() != last) {
        last = landing->phase();
        std::printf("  %s at %.1f s, %.2f m up, %.3f m off the pad (pad estimate off by %.3f)\n", to_string(last), land_t,
                    uav.airframe().true_state().alt_m(), uav.airframe().true_state().pos_ned_m.head<2>().norm(),
                    (landing->pad_ne_m() - uav.vehicle().state().pos_ned_m.head<2>() + uav.airframe().true_state().pos_ned_m.head<2>()).norm());
      }
      if (std::getenv("LANDING_DEBUG") && landing && landing->retries() != out.retries) {
        out.retries = landing->retries();
        std::printf("  lost at %.1f s of landing, %.2f m up, %.2f m off the pad\n", land_t, uav.airframe().true_state().alt_m(),
                    uav.airframe().true_state().pos_ned_m.head<2>().norm());
      }
    }
  }
  const auto& truth = uav.airframe().true_state();
  out.landed = truth.on_ground && landing && landing->phase() == MarkerLandingPhase::kDone;
  out.error_m = (truth.pos_ned_m.head<2>() - pc.pad_ne_m).norm();
  if (landing) out.retries = landing->retries(), out.handed_over = landing->handed_over(), out.phase = landing->phase();
  out.frames = camera.tracker().frames(), out.seen = camera.tracker().seen();
  std::printf("seed %llu: landed %d, error %.3f m, retries %d, phase %s, %d frames, pad seen in %d\n",
              static_cast<unsigned long long>(seed), out.landed, out.error_m, out.retries, to_string(out.phase),
              out.frames, out.seen);
  return out;
}

}  // namespace

TEST(MarkerLanding, WaitsForTheHandOverBeforeDescending) {
  ScriptedPad src;
  MarkerLanding m(&src, {0, 0});
  Setpoint sp;
  for (int i = 0; i < 100; ++i) m.update(hovering(6), 0.01, sp);
  EXPECT_EQ(m.phase(), MarkerLandingPhase::kApproach);
  EXPECT_NEAR(sp.vel_ned_mps.z(), 0, 1e-9);
  src.pad = Eigen::Vector3d(0.3, 0.1, 0), src.stamp = 1;
  m.update(hovering(6), 0.01, sp);
  EXPECT_TRUE(m.handed_over());
  EXPECT_NEAR(m.pad_ne_m().x(), 0.3, 1e-9);  // the camera's pad replaces the surveyed one
  src.stamp = 2;
  m.update(hovering(6, {0.3, 0.1}), 0.01, sp);
  EXPECT_EQ(m.phase(), MarkerLandingPhase::kDescend);
  EXPECT_GT(sp.vel_ned_mps.z(), 0.3);  // over the pad: descending
}

TEST(MarkerLanding, LostAboveTheBlindHeightHoldsAndRetries) {
  ScriptedPad src;
  MarkerLandingParams p;
  p.max_retries = 1;
  MarkerLanding m(&src, {0, 0}, p);
  Setpoint sp;
  src.pad = Eigen::Vector3d::Zero();
  for (int i = 0; i < 10; ++i) src.stamp = i, m.update(hovering(4), 0.05, sp);
  ASSERT_EQ(m.phase(), MarkerLandingPhase::kDescend);
  for (int i = 0; i < 20; ++i) m.update(hovering(4), 0.05, sp);  // 1 s without a new sighting
  EXPECT_EQ(m.phase(), MarkerLandingPhase::kHold);
  EXPECT_EQ(m.retries(), 1);
  EXPECT_LE(sp.vel_ned_mps.z(), 0);  // not descending: holding, climbing back
  src.stamp = 100;
  m.update(hovering(4.5), 0.05, sp);
  EXPECT_EQ(m.phase(), MarkerLandingPhase::kDescend);
  for (int i = 0; i < 20; ++i) m.update(hovering(4), 0.05, sp);
  EXPECT_EQ(m.update(hovering(4), 0.05, sp), ModeStatus::kFailed);  // second loss: beyond max_retries
}

TEST(MarkerLanding, NeverSeenFailsAfterTheSearchTimeout) {
  ScriptedPad src;
  MarkerLandingParams p;
  p.search_timeout_s = 5;
  MarkerLanding m(&src, {0, 0}, p);
  Setpoint sp;
  ModeStatus st = ModeStatus::kRunning;
  for (int i = 0; i < 700 && st == ModeStatus::kRunning; ++i) st = m.update(hovering(6), 0.01, sp);
  EXPECT_EQ(st, ModeStatus::kFailed);
  EXPECT_FALSE(m.handed_over());
}

TEST(MarkerLanding, BelowTheBlindHeightLosingThePadDoesNotAbort) {
  ScriptedPad src;
  MarkerLanding m(&src, {0, 0});
  Setpoint sp;
  src.pad = Eigen::Vector3d::Zero();
  for (int i = 0; i < 5; ++i) src.stamp = i, m.update(hovering(0.7), 0.05, sp);
  for (int i = 0; i < 40; ++i) m.update(hovering(0.7), 0.05, sp);
  EXPECT_EQ(m.phase(), MarkerLandingPhase::kBlind);
  EXPECT_GT(sp.vel_ned_mps.z(), 0.1);
  VehicleState down = hovering(0);
  down.on_ground = true;
  EXPECT_EQ(m.update(down, 0.05, sp), ModeStatus::kDone);
}

TEST(MarkerLandingScenario, RenderedPadLandingsWithinTenCentimetres) {
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    const auto r = land(seed);
    EXPECT_TRUE(r.landed) << "seed " << seed;
    EXPECT_TRUE(r.handed_over) << "seed " << seed;
    EXPECT_LT(r.error_m, 0.1) << "seed " << seed;
    EXPECT_EQ(r.retries, 0) << "seed " << seed;
  }
}

TEST(MarkerLandingScenario, PadCoveredDuringTheDescentHoldsRetriesAndLands) {
  for (uint64_t seed : {5u, 6u}) {
    const auto r = land(seed, {9.0, 13.0});  // covered for 4 s while descending
    EXPECT_TRUE(r.landed) << "seed " << seed;
    EXPECT_GE(r.retries, 1) << "seed " << seed;
    EXPECT_LT(r.error_m, 0.1) << "seed " << seed;
  }
}
