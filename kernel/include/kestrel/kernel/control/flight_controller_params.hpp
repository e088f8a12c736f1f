// Tuning and limits of the flight controller (control/flight_controller.hpp): the airframe figures the
// inner loops need (mass, inertia, thrust authority, rotational damping, the envelope) and the loop
// gains. A value type of the flight stack: the simulator's vehicle files fill it (sim/vehicle_params.hpp
// `flight_controller_params`), a real airframe's configuration would too.
#pragma once

#include <Eigen/Core>

namespace kestrel::kernel {

/// Cascaded flight controller gains: velocity (PI) -> thrust vector -> attitude (P) -> body rate (P).
struct FlightControllerGains {
  double vel_gain_per_s = 2.2;
  double vel_int_gain_per_s2 = 0.8;
  double vel_int_limit_mps2 = 3.0;
  double att_gain_per_s = 7.0;
  double rate_gain_per_s = 18.0;
  double yaw_gain_per_s = 2.0;
};

/// Defaults: an RMAX-class helicopter (94 kg).
struct FlightControllerParams {
  double mass_kg = 94.0;
  Eigen::Vector3d inertia_kgm2{10.0, 30.0, 35.0};
  double max_thrust_N = 1800.0;
  Eigen::Vector3d rot_damping_Nms{20.0, 40.0, 30.0};  ///< compensated in the rate loop
  double max_tilt_deg = 25.0;
  double max_horiz_speed_mps = 15.0;
  double max_climb_mps = 3.0;
  double max_descent_mps = 2.0;
  double max_yaw_rate_dps = 45.0;
  FlightControllerGains gains;
};

}  // namespace kestrel::kernel
