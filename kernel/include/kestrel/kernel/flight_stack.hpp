// Kestrel's own flight software below the control laws: the navigation EKF fusing an airframe's
// sensor readings and the flight controller turning set-points into actuator commands, flown from the
// *estimate*, never the truth. Over an `Airframe` (airframe.hpp) it is a `Vehicle` (vehicle.hpp): what
// a flight node is handed when Kestrel flies the airframe itself (the simulator's rigid body today). A
// vehicle with its own autopilot (MAVLink) is a Vehicle without this stack.
//
// advance(dt): the controller runs once on the estimate at the start of the period; the airframe is
// then stepped in sensor periods (about dt / sensor_period_s of them), and after each the filter
// predicts on the IMU samples and corrects with GPS, barometer, magnetometer and (skids loaded) the
// ground contact. Ground contact in the state comes from the skid switch.
#pragma once

#include <string>

#include "kestrel/kernel/airframe.hpp"
#include "kestrel/kernel/control/flight_controller.hpp"
#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel {

struct FlightStackParams {
  EkfParams ekf;
  FlightControllerParams controller;
  /// The Earth's magnetic field direction at home, NED (from the declination and inclination there).
  Eigen::Vector3d field_ned = Eigen::Vector3d::UnitX();
};

class FlightStack final : public Vehicle {
 public:
  /// `airframe` must outlive the stack.
  FlightStack(Airframe& airframe, const FlightStackParams& p);
  const std::string& name() const override { return airframe_.name(); }
  gis::LatLonAlt home() const override { return airframe_.home(); }
  double max_speed_mps() const override { return ctl_.params().max_horiz_speed_mps; }
  const VehicleState& state() const override { return est_; }
  const VehicleState& true_state() const override;
  VehicleStatus status() const override;
  void send(const Setpoint& sp) override { sp_ = sp; }
  void advance(double dt_s) override;
  bool point_gimbal(double pan_deg, double tilt_deg) override { return airframe_.point_gimbal(pan_deg, tilt_deg); }

  const NavEstimate& nav() const { return ekf_.estimate(); }
  /// Seconds since the filter last accepted a GPS fix.
  double gps_age_s() const { return t_ - ekf_.last_gps_t_s(); }
  double t_s() const { return t_; }

 private:
  void refresh();
  Airframe& airframe_;
  NavEkf ekf_;
  FlightController ctl_;
  Setpoint sp_;
  SensorReadings readings_;
  VehicleState est_;
  double t_ = 0;
};

}  // namespace kestrel::kernel
