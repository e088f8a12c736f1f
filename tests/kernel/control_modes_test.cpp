// Control laws flying the point-mass vehicle in simulated time.
#include "kestrel/kernel/control_modes.hpp"

#include "kestrel/kernel/sim/point_mass.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace kestrel::kernel;

namespace {

/// Runs `mode` at 100 Hz until done/failed or `max_s`; returns the status and leaves the vehicle.
ModeStatus run(PointMassVehicle& v, ControlMode& mode, double max_s, double* t_out = nullptr) {
  const double dt = 0.01;
  double t = 0;
  ModeStatus st = ModeStatus::kRunning;
  while (t < max_s && st == ModeStatus::kRunning) {
    Setpoint sp;
    st = mode.update(v.state(), dt, sp);
    v.step(sp, dt);
    t += dt;
  }
  if (t_out) *t_out = t;
  return st;
}

}  // namespace

TEST(Takeoff, ReachesAltitudeWithinTolerance) {
  PointMassVehicle v;
  auto m = make_takeoff(v.state(), 20.0);
  double t = 0;
  ASSERT_EQ(run(v, *m, 60, &t), ModeStatus::kDone);
  EXPECT_NEAR(v.state().alt_m(), 20.0, 0.3);
  EXPECT_FALSE(v.state().on_ground);
  EXPECT_NEAR(v.state().pos_ned_m.head<2>().norm(), 0.0, 1e-9);
  EXPECT_LT(t, 20.0);
}

TEST(Hover, HoldsPositionAndNeverCompletes) {
  PointMassVehicle v;
  auto up = make_takeoff(v.state(), 10.0);
  run(v, *up, 30);
  auto h = make_hover(v.state());
  Eigen::Vector3d p0 = v.state().pos_ned_m;
  EXPECT_EQ(run(v, *h, 20), ModeStatus::kRunning);
  EXPECT_LT((v.state().pos_ned_m - p0).norm(), 0.3);
}

TEST(GoTo, ArrivesAndStops) {
  PointMassVehicle v;
  auto up = make_takeoff(v.state(), 10.0);
  run(v, *up, 30);
  Eigen::Vector3d target(100, -50, -15);
  auto g = make_goto(target, 10.0);
  ASSERT_EQ(run(v, *g, 60), ModeStatus::kDone);
  EXPECT_LT((v.state().pos_ned_m - target).norm(), 0.5);
  EXPECT_LT(v.state().vel_ned_mps.norm(), 0.5);
}

TEST(FollowPath, TracksALawnmowerWithSmallCrossTrackError) {
  PointMassVehicle v;
  auto up = make_takeoff(v.state(), 30.0);
  run(v, *up, 30);
  std::vector<Eigen::Vector3d> pts{{0, 0, -30}, {0, 200, -30}, {20, 200, -30}, {20, 0, -30}, {40, 0, -30}, {40, 200, -30}};
  auto f = make_follow_path(pts, 8.0);
  const double dt = 0.01;
  double sum_sq = 0, max_err = 0;
  int n = 0;
  ModeStatus st = ModeStatus::kRunning;
  for (double t = 0; t < 300 && st == ModeStatus::kRunning; t += dt) {
    Setpoint sp;
    st = f->update(v.state(), dt, sp);
    v.step(sp, dt);
    // Distance to the nearest long leg (north-south lines at n=0,20,40 are across; east lines along e).
    const auto& p = v.state().pos_ned_m;
    double best = INFINITY;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      Eigen::Vector3d a = pts[i], ab = pts[i + 1] - a;
      double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + ab * s - p).norm());
    }
    sum_sq += best * best, max_err = std::max(max_err, best), ++n;
  }
  ASSERT_EQ(st, ModeStatus::kDone);
  EXPECT_LT(std::sqrt(sum_sq / n), 0.5);
  EXPECT_LT(max_err, 3.0);
  EXPECT_LT((v.state().pos_ned_m - pts.back()).norm(), 0.5);
}

TEST(Land, TouchesDownOnThePoint) {
  PointMassVehicle v;
  auto up = make_takeoff(v.state(), 15.0);
  run(v, *up, 30);
  auto g = make_goto({10, 10, -15}, 5.0);
  run(v, *g, 30);
  auto l = make_land({12, 8});
  ASSERT_EQ(run(v, *l, 120), ModeStatus::kDone);
  EXPECT_TRUE(v.state().on_ground);
  EXPECT_LT((v.state().pos_ned_m.head<2>() - Eigen::Vector2d(12, 8)).norm(), 0.5);
  EXPECT_EQ(v.state().alt_m(), 0.0);
}

TEST(FollowPath, EmptyPathFails) {
  PointMassVehicle v;
  auto f = make_follow_path({}, 5.0);
  Setpoint sp;
  EXPECT_EQ(f->update(v.state(), 0.01, sp), ModeStatus::kFailed);
}
