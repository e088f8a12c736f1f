// The vehicle state the control laws fly on and telemetry reports: position and velocity in the local
// NED frame whose origin is home (the take-off point, on the ground), attitude as roll/pitch/yaw, and
// ground contact. Also the physical constant and the attitude conversion every side shares.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::kernel {

inline constexpr double kGravity_mps2 = 9.80665;

struct VehicleState {
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  double roll_rad = 0;   ///< zero for the point-mass model
  double pitch_rad = 0;
  bool on_ground = true;

  double alt_m() const { return -pos_ned_m.z(); }  ///< height above home
  double ground_speed_mps() const { return vel_ned_mps.head<2>().norm(); }
};

/// Roll, pitch, yaw (rad, ZYX) of a body-to-NED attitude.
Eigen::Vector3d euler_rpy(const Eigen::Quaterniond& q);

/// The state of a navigation solution or a simulated body: position and velocity as given, the
/// attitude as roll/pitch/yaw (euler_rpy).
VehicleState vehicle_state(const Eigen::Vector3d& pos_ned_m, const Eigen::Vector3d& vel_ned_mps,
                           const Eigen::Quaterniond& att, bool on_ground);

}  // namespace kestrel::kernel
