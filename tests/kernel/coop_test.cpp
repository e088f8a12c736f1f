// Cooperative navigation (thesis 3.4): a ground robot drives a rectangle on the floor; its camera,
// tilted up on a pan-tilt unit, sees the LED cube under a simulated quadrotor (LED centroids projected
// with 0.5 px noise), solves the UAV's pose by PnP and sends it as a correction with the station to
// hold (3 m ahead of the robot, 2 m up). The UAV flies GPS-free on its vision-aided EKF fusing its IMU
// with those corrections and follows the station. Scored against the truth: how far the UAV is from
// where the station truly is, and how often corrections arrived.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "kestrel/kernel/control_modes.hpp"
#include "kestrel/kernel/cooperative.hpp"
#include "kestrel/kernel/sim/ground_robot.hpp"
#include "kestrel/kernel/sim/marker_camera.hpp"
#include "kestrel/kernel/sim/simulated_vehicle.hpp"
#include "kestrel/kernel/vision_flight_stack.hpp"

using namespace kestrel;
using namespace kestrel::kernel;

namespace {

struct CoopFigures {
  double rms_m = 0, max_m = 0, rate_hz = 0, range_m = 0;
  int rejected = 0;
};

CoopFigures follow(uint64_t seed, const Eigen::Vector3d& station, double seconds = 70) {
  sim::VehicleParams vp = sim::quadrotor_params();
  vp.seed = seed;
  sim::SimulatedVehicle airframe(vp, gis::LatLonAlt{58.39, 15.57, 100}, "uav");
  sim::GroundRobot robot({{0, 0}, {6, 0}, {6, 5}, {0, 5}});
  auto cam = vision::CameraModel::from_fov("robot", {640, 480}, 70);
  vision::Mounting m;
  m.ptu_pivot_body_m = {0, 0, -0.3};  // 30 cm above the floor
  cam.set_mounting(m);
  sim::CoopLinkParams lp;
  lp.station_robot_m = station;
  lp.seed = seed;
  // Cube of 30 cm under the UAV's body, its centre 20 cm below the body origin.
  sim::CoopRobotLink link(robot, airframe.body(), LedCube::cube(0.3, {0, 0, 0.2}), cam, vision::PtuAngles{0, -32}, lp);
  // The UAV starts on the floor at its station's ground point, facing as the robot does.
  sim::RigidBodyState start;
  start.pos_ned_m = robot.pos_m() + robot.rot() * Eigen::Vector3d(station.x(), station.y(), 0);
  start.att = Eigen::Quaterniond(robot.rot());
  airframe.body().reset(start);
  PoseFix start_fix;
  start_fix.pos_m = start.pos_ned_m;
  start_fix.att = start.att;
  EskfParams ep = sim::eskf_params_for(vp.sensors);
  ep.init_pos_sigma_m = 0.05, ep.init_att_sigma_rad = 0.05;
  VisionFlightStack stack(airframe, link, sim::flight_stack_params(vp).controller, ep, start_fix);

  std::unique_ptr<ControlMode> mode = make_takeoff(stack.state(), -station.z());
  bool following = false;
  double follow_t = 0, se = 0;
  int n = 0, sent_at_start = 0;
  CoopFigures out;
  const double dt = 0.01;
  for (double t = 0; t < seconds; t += dt) {
    Setpoint sp;
    if (mode->update(stack.state(), dt, sp) == ModeStatus::kDone && !following) {
      mode = make_follow_station(&link), following = true;
    }
    stack.send(sp);
    stack.advance(dt);
    if (following) robot.step(dt);
    if (std::getenv("COOP_DEBUG") && std::fmod(t, 1.0) < dt)
      std::printf("t %.0f truth %.2f %.2f %.2f est %.2f %.2f %.2f sent %d frames %d mode %s\n", t,
                  airframe.body().state().pos_ned_m.x(), airframe.body().state().pos_ned_m.y(), airframe.body().state().pos_ned_m.z(),
                  stack.state().pos_ned_m.x(), stack.state().pos_ned_m.y(), stack.state().pos_ned_m.z(), link.sent(), link.frames(), mode->name());
    if (following && (follow_t += dt) > 10) {  // scored once settled behind the moving robot
      if (n == 0) sent_at_start = link.sent();
      const double e = (airframe.body().state().pos_ned_m - link.true_station().pos_m).norm();
      se += e * e, ++n;
      out.max_m = std::max(out.max_m, e);
      out.range_m = std::max(out.range_m, link.last_range_m());
    }
  }
  out.rms_m = std::sqrt(se / std::max(n, 1));
  out.rate_hz = (link.sent() - sent_at_start) / (n * dt);
  out.rejected = stack.filter().rejected();
  std::printf("seed %llu, station %.1f m ahead %.1f m up: station error RMS %.3f m, max %.3f m; corrections %.1f Hz; range up to %.2f m; %d gated\n",
              static_cast<unsigned long long>(seed), station.x(), -station.z(), out.rms_m, out.max_m, out.rate_hz,
              out.range_m, out.rejected);
  return out;
}

}  // namespace

TEST(LedCube, PnpFromExactLedsGivesThePoseAndNoisyOnesMatchTheirCovariance) {
  const auto cam = vision::CameraModel::from_fov("robot", {640, 480}, 70);
  CameraPoseWorld c;  // camera looking north: optical axis = world x, image right = east, image down = down
  c.rot << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const LedCube cube = LedCube::cube(0.3, {0, 0, 0.2});
  const Eigen::Vector3d p(3.5, 0.4, -1.2);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  std::vector<Eigen::Vector2d> px;
  ASSERT_TRUE(project_leds(cube, p, q, cam, c, px));
  const auto exact = locate_uav(cube, px, cam, c, 0, nullptr);
  ASSERT_TRUE(exact);
  EXPECT_LT((exact->pos_m - p).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(q.conjugate() * exact->att).angle(), 1e-6);
  sim::Rng rng(3);
  double d2 = 0;
  NavEstimate pred;
  pred.pos_ned_m = p, pred.att = q;
  for (int k = 0; k < 300; ++k) {
    auto noisy = px;
    for (auto& v : noisy) v += Eigen::Vector2d(rng.normal(0.5), rng.normal(0.5));
    const auto f = locate_uav(cube, noisy, cam, c, 0, &pred, 0.5);
    ASSERT_TRUE(f);
    Eigen::Matrix<double, 6, 1> e;
    const Eigen::AngleAxisd da(q.conjugate() * f->att);
    e << f->pos_m - p, da.axis() * da.angle();
    d2 += e.dot(f->cov.ldlt().solve(e));
  }
  EXPECT_NEAR(d2 / 300, 6.0, 1.0);
  EXPECT_FALSE(locate_uav(cube, {px[0], px[1], px[2]}, cam, c, 0, nullptr));  // too few LEDs
}

TEST(GroundRobot, DrivesItsRouteAtItsSpeed) {
  sim::GroundRobot r({{0, 0}, {4, 0}, {4, 6}});
  for (int i = 0; i < 500; ++i) r.step(0.01);
  EXPECT_NEAR(r.pos_m().x(), 2.0, 0.05);
  EXPECT_NEAR(r.vel_mps().norm(), 0.4, 1e-9);
  for (int i = 0; i < 1500; ++i) r.step(0.01);
  EXPECT_GT(r.pos_m().y(), 1.0);  // turned the corner towards (4, 6)
  EXPECT_LE(std::abs(r.yaw_rate_radps()), sim::GroundRobotParams{}.max_turn_rate_radps);
}

TEST(CoopScenario, UavHoldsItsStationBehindTheRobotWithinThirtyCentimetres) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto f = follow(seed, {3.0, 0, -2.0});
    EXPECT_LT(f.max_m, 0.3) << "seed " << seed;
    EXPECT_GE(f.rate_hz, 20.0) << "seed " << seed;
  }
}

TEST(CoopScenario, FourAndAHalfMetresAway) {
  for (uint64_t seed : {4u, 5u}) {
    const auto f = follow(seed, {4.0, 0, -2.4});
    EXPECT_GT(f.range_m, 4.3) << "seed " << seed;
    EXPECT_LT(f.max_m, 0.3) << "seed " << seed;
    EXPECT_GE(f.rate_hz, 20.0) << "seed " << seed;
  }
}
