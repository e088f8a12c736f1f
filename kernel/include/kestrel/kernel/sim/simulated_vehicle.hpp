// The simulated flight stack below the control modes: the rigid body and its sensors, the EKF that
// estimates the state from them, and the flight controller that turns a velocity set-point into
// actuator commands from the *estimate* (never the truth). step() runs the IMU-rate inner cycle:
// integrate the body, sample the sensors, predict and correct the filter; the controller runs once
// per call with the estimate at its start. Control modes see estimated_state(); tests and reports
// compare against true_state().
#pragma once

#include "kestrel/kernel/control/flight_controller.hpp"
#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/sensors.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel::sim {

class SimulatedVehicle {
 public:
  explicit SimulatedVehicle(const VehicleParams& p, EkfParams ekf = {});
  void step(const Setpoint& sp, double dt_s);
  /// What the control laws see: the EKF estimate, with ground contact from the skid switch.
  const VehicleState& estimated_state() const { return est_; }
  const VehicleState& true_state() const { return truth_; }
  const NavEstimate& nav() const { return ekf_.estimate(); }
  double t_s() const { return t_; }
  /// Seconds since the filter last accepted a GPS fix.
  double gps_age_s() const { return t_ - ekf_.last_gps_t_s(); }
  RigidBody& body() { return body_; }
  const RigidBody& body() const { return body_; }
  SensorSuite& sensors() { return sensors_; }
  const VehicleParams& params() const { return params_; }

 private:
  void refresh();
  VehicleParams params_;
  RigidBody body_;
  SensorSuite sensors_;
  NavEkf ekf_;
  FlightController ctl_;
  SensorReadings readings_;
  VehicleState est_, truth_;
  double t_ = 0;
};

/// Roll, pitch, yaw (rad, ZYX) of a body-to-NED attitude.
Eigen::Vector3d euler_rpy(const Eigen::Quaterniond& q);

}  // namespace kestrel::kernel::sim
