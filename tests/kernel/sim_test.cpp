// The rigid-body simulator, its sensors, parameter files and the EKF flying it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/sensors.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

using namespace kestrel::kernel;
using namespace kestrel::kernel::sim;

TEST(Rng, SameSeedSameSequenceAndUnitNormal) {
  Rng a(42), b(42), c(43);
  double sum = 0, sq = 0;
  for (int i = 0; i < 20000; ++i) {
    double x = a.normal();
    EXPECT_EQ(x, b.normal());
    sum += x, sq += x * x;
  }
  EXPECT_NE(Rng(42).next(), c.next());
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.05);
}

TEST(RigidBody, RestsOnTheGroundUntilThrustExceedsWeight) {
  auto p = rmax_params();
  RigidBody body(p);
  ActuatorCommand c;
  c.thrust_N = 0.9 * body.hover_thrust_N();
  body.step(c, 2.0);
  EXPECT_TRUE(body.state().on_ground);
  EXPECT_EQ(body.state().pos_ned_m.z(), 0.0);
  c.thrust_N = 1.2 * body.hover_thrust_N();
  body.step(c, 2.0);
  EXPECT_FALSE(body.state().on_ground);
  EXPECT_LT(body.state().pos_ned_m.z(), -1.0);  // climbed
}

TEST(RigidBody, FreeFallAndTouchdown) {
  RigidBody body(quadrotor_params());
  RigidBodyState s;
  s.pos_ned_m = {0, 0, -5};
  s.on_ground = false;
  body.reset(s);
  body.step(ActuatorCommand{}, 0.5);
  // ~g t^2 / 2 minus a little drag
  // reset() starts at hover thrust, which decays through the 40 ms lag: a little less than g t^2/2.
  EXPECT_NEAR(body.state().pos_ned_m.z(), -5 + 0.5 * kGravity_mps2 * 0.25, 0.3);
  body.step(ActuatorCommand{}, 2.0);
  EXPECT_TRUE(body.state().on_ground);
  EXPECT_GT(body.state().last_touchdown_speed_mps, 5.0);
}

TEST(RigidBody, TorqueRotatesAboutTheRightAxis) {
  RigidBody body(quadrotor_params());
  RigidBodyState s;
  s.pos_ned_m = {0, 0, -50};
  s.on_ground = false;
  body.reset(s);
  ActuatorCommand c;
  c.thrust_N = body.hover_thrust_N();
  c.torque_Nm = {0.05, 0, 0};
  body.step(c, 0.3);
  auto rpy = euler_rpy(body.state().att);
  EXPECT_GT(rpy.x(), 0.05);  // positive roll
  EXPECT_NEAR(rpy.y(), 0.0, 0.01);
}

TEST(Wind, GustsAreSeededAndHaveTheirDeviation) {
  WindParams w;
  w.mean_ned_mps = {2, 0, 0};
  w.gust_sigma_mps = 1.5;
  w.gust_tau_s = 1.0;
  Wind a(w, 7), b(w, 7);
  double sq = 0;
  int n = 0;
  for (int i = 0; i < 200000; ++i) {
    a.step(0.01);
    b.step(0.01);
    ASSERT_EQ(a.velocity_ned_mps(), b.velocity_ned_mps());
    double g = a.velocity_ned_mps().y();
    sq += g * g, ++n;
  }
  EXPECT_NEAR(std::sqrt(sq / n), 1.5, 0.3);
}

TEST(Battery, DrainsWithPowerAndPtuMovesAtItsRate) {
  auto bp = rmax_params().battery;
  bp.capacity_Wh = 1200;
  Battery b(bp);
  for (int i = 0; i < 600; ++i) b.step(900, 900, true, 1.0);  // 10 min of hover
  // 9.2 kW for 1/6 h out of 1.2 kWh = 128 %: empties
  EXPECT_EQ(b.percent(), 0.0);
  PanTiltUnit ptu(rmax_params().ptu);
  EXPECT_FALSE(ptu.command(0, -120));  // clamped to -90
  ptu.step(1.0);
  EXPECT_NEAR(ptu.tilt_deg(), -60, 1e-9);
  ptu.step(1.0);
  EXPECT_NEAR(ptu.tilt_deg(), -90, 1e-9);
  EXPECT_TRUE(ptu.at_target());
}

TEST(Sensors, RatesAreAsConfigured) {
  auto p = rmax_params();
  RigidBody body(p);
  SensorSuite s(p.sensors, 1);
  SensorReadings r;
  int imu = 0, gps = 0, baro = 0, mag = 0;
  for (int i = 1; i <= 1000; ++i) {  // 10 s
    body.step(ActuatorCommand{}, 0.01);
    s.sample(body, i * 0.01, r);
    imu += static_cast<int>(r.imu.size()), gps += r.gps.has_value(), baro += r.baro.has_value(), mag += r.mag.has_value();
    if (!r.imu.empty()) {
      EXPECT_NEAR(r.imu.back().specific_force_mps2.z(), -kGravity_mps2, 0.5);
    }
  }
  EXPECT_NEAR(imu, 2000, 2);   // 200 Hz
  EXPECT_NEAR(gps, 50, 1);     // 5 Hz
  EXPECT_NEAR(baro, 250, 1);
  EXPECT_NEAR(mag, 250, 1);
  s.set_gps_available(false);
  body.step(ActuatorCommand{}, 1.0);
  s.sample(body, 11.0, r);
  EXPECT_FALSE(r.gps.has_value());
}

TEST(VehicleParams, PresetsFilesAndErrors) {
  auto dir = std::string(KESTREL_SOURCE_DIR) + "/examples/vehicles/";
  auto rmax = load_vehicle_params(dir + "rmax.json");
  EXPECT_EQ(rmax.name, "rmax");
  EXPECT_NEAR(rmax.airframe.mass_kg, 94, 1e-9);
  auto quad = load_vehicle_params(dir + "quadrotor.json");
  EXPECT_LT(quad.airframe.mass_kg, 5);
  auto parse_err = [](const std::string& text) {
    try {
      parse_vehicle_params(text, "v.json");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(parse_err("{\n  \"airframe\": {\n    \"mass_kg\": -3\n  }\n}").rfind("v.json:3: 'mass_kg'", 0), 0u);
  EXPECT_NE(parse_err("{\"airframe\": {\"mas_kg\": 3}}").find("unknown key 'mas_kg'"), std::string::npos);
  EXPECT_NE(parse_err("{\n\"base\": \"rmax\",\n\"wind\": [1,2]\n}").find("v.json:3:"), std::string::npos);
  EXPECT_NE(parse_err("{\"a\": }").find("v.json:1: invalid JSON"), std::string::npos);
  EXPECT_NE(parse_err(R"({"airframe": {"mass_kg": 1e999}})").find("v.json: invalid JSON"), std::string::npos);
  EXPECT_NE(parse_err(R"({"airframe":{"mass_kg":100,"max_thrust_N":1000}})").find("1.2 times the weight"), std::string::npos);
  EXPECT_THROW(load_vehicle_params("/nonexistent.json"), ConfigError);
}

// The EKF and the flight controller (the flight stack) flying the simulated airframe.
TEST(Ekf, TracksTheTruthInFlightAndRidesThroughAGpsGap) {
  SimulatedUav uav(rmax_params());
  struct View {  // the flight stack's estimate beside the simulator's truth
    SimulatedUav& u;
    void step(const Setpoint& sp, double dt) {
      u.vehicle().send(sp);
      u.vehicle().advance(dt);
    }
    const VehicleState& estimated_state() const { return u.vehicle().state(); }
    const VehicleState& true_state() const { return u.airframe().true_state(); }
    SensorSuite& sensors() { return u.airframe().sensors(); }
    double gps_age_s() const { return u.flight_stack().gps_age_s(); }
  } v{uav};
  Setpoint sp;
  sp.vel_ned_mps = {0, 0, -2};
  for (int i = 0; i < 1000; ++i) v.step(sp, 0.01);  // climb for 10 s
  sp.vel_ned_mps = {6, 3, 0};
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    v.step(sp, 0.01);
    worst = std::max(worst, (v.estimated_state().pos_ned_m - v.true_state().pos_ned_m).norm());
  }
  EXPECT_LT(worst, 0.6);
  EXPECT_NEAR(v.true_state().vel_ned_mps.x(), 6, 0.2);  // the controller flies the estimate well
  v.sensors().set_gps_available(false);
  for (int i = 0; i < 500; ++i) v.step(sp, 0.01);  // 5 s without GPS
  double drift = (v.estimated_state().pos_ned_m - v.true_state().pos_ned_m).norm();
  EXPECT_LT(drift, 3.0);
  EXPECT_GT(v.gps_age_s(), 4.5);
  v.sensors().set_gps_available(true);
  for (int i = 0; i < 300; ++i) v.step(sp, 0.01);
  EXPECT_LT((v.estimated_state().pos_ned_m - v.true_state().pos_ned_m).norm(), 0.6);
  EXPECT_LT(v.gps_age_s(), 0.3);
  double yaw_err = std::remainder(v.estimated_state().yaw_rad - v.true_state().yaw_rad, 2 * M_PI);
  EXPECT_LT(std::abs(yaw_err), 0.05);
}
