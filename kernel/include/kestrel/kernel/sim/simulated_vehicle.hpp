// The simulated airframe: the rigid body (rigid_body.hpp) with its sensor suite (sensors.hpp) and
// battery and pan-tilt unit, placed at a home on the map. It implements `Airframe` (airframe.hpp):
// actuator commands in, raw sensor readings out; the estimator and the flight controller that fly it
// are the flight stack's (flight_stack.hpp), not the simulator's. Tests and reports compare the
// estimate with true_state().
#pragma once

#include <string>

#include "kestrel/kernel/airframe.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/sensors.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

namespace kestrel::kernel::sim {

using kernel::euler_rpy;  // io/vehicle_state.hpp

class SimulatedVehicle final : public Airframe {
 public:
  /// `home`: where the vehicle stands at the start (the origin of its NED frame); `name` its id.
  explicit SimulatedVehicle(const VehicleParams& p, gis::LatLonAlt home = {}, std::string name = "uav");
  const std::string& name() const override { return name_; }
  gis::LatLonAlt home() const override { return home_; }
  double sensor_period_s() const override { return 1.0 / params_.sensors.imu_rate_hz; }
  void step(const ActuatorCommand& cmd, double dt_s, SensorReadings& out) override;
  VehicleStatus status() const override;
  bool point_gimbal(double pan_deg, double tilt_deg) override { return body_.ptu().command(pan_deg, tilt_deg); }
  const VehicleState* truth() const override { return &truth_; }

  const VehicleState& true_state() const { return truth_; }
  double t_s() const { return t_; }
  RigidBody& body() { return body_; }
  const RigidBody& body() const { return body_; }
  SensorSuite& sensors() { return sensors_; }
  const VehicleParams& params() const { return params_; }

 private:
  void refresh();
  VehicleParams params_;
  gis::LatLonAlt home_;
  std::string name_;
  RigidBody body_;
  SensorSuite sensors_;
  VehicleState truth_;
  double t_ = 0;
};

}  // namespace kestrel::kernel::sim
