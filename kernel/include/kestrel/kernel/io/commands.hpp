// What the flight software asks of a vehicle, at two levels. `Setpoint`: a velocity (with
// acceleration feed-forward) and a heading, what the control laws emit and what an autopilot
// behind MAVLink accepts (SET_POSITION_TARGET_LOCAL_NED). `ActuatorCommand`: rotor thrust and body
// torques, what Kestrel's own flight controller (control/flight_controller.hpp) emits when it flies an
// airframe directly (the simulator's rigid body).
#pragma once

#include <Eigen/Core>

namespace kestrel::kernel {

/// What a control law asks of the vehicle, in the local NED frame around home.
struct Setpoint {
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_ned_mps2 = Eigen::Vector3d::Zero();  ///< feed-forward (path curvature); may be zero
  double yaw_rad = 0;
};

/// What the flight controller asks of the actuators.
struct ActuatorCommand {
  double thrust_N = 0;                                   ///< along body -z, clamped to [0, max]
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();   ///< body axes, clamped per axis
};

}  // namespace kestrel::kernel
