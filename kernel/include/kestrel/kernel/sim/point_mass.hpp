// The skeleton's vehicle model: a point mass in a local NED frame around home that follows velocity
// set-points through a first-order lag with acceleration limits, with ground contact at home height.
// It works at the set-point level, as an autopilot behind MAVLink would, so it is a `Vehicle`
// (vehicle.hpp) itself: no sensors, no estimator (its state is the truth), no battery, no GPS. It stays
// for fast unit tests of the control laws.
#pragma once

#include <string>
#include <utility>

#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel {

struct PointMassParams {
  double vel_time_constant_s = 0.6;    ///< first-order lag from set-point to velocity
  double max_horiz_accel_mps2 = 3.0;
  double max_vert_accel_mps2 = 2.0;
  double max_horiz_speed_mps = 15.0;
  double max_climb_mps = 3.0;
  double max_descent_mps = 2.5;
  double max_yaw_rate_radps = 0.8;
};

/// Deterministic point-mass vehicle. `step` advances by dt seconds under a set-point.
class PointMassVehicle final : public Vehicle {
 public:
  explicit PointMassVehicle(PointMassParams params = {}, gis::LatLonAlt home = {}, std::string name = "point-mass")
      : params_(params), home_(home), name_(std::move(name)) {}
  void step(const Setpoint& sp, double dt_s);

  const std::string& name() const override { return name_; }
  gis::LatLonAlt home() const override { return home_; }
  double max_speed_mps() const override { return params_.max_horiz_speed_mps; }
  const VehicleState& state() const override { return state_; }
  VehicleStatus status() const override { return {}; }
  void send(const Setpoint& sp) override { sp_ = sp; }
  void advance(double dt_s) override { step(sp_, dt_s); }

 private:
  PointMassParams params_;
  gis::LatLonAlt home_;
  std::string name_;
  Setpoint sp_;
  VehicleState state_;
};

namespace sim {
using kernel::PointMassParams;
using kernel::PointMassVehicle;
}  // namespace sim

}  // namespace kestrel::kernel
