// The skeleton's vehicle model: a point mass in a local NED frame around home that follows velocity
// set-points through a first-order lag with acceleration limits, with ground contact at home height.
// The rigid-body simulator (sim/simulated_vehicle.hpp) flies behind the same VehicleState/Setpoint
// types; the point mass stays for fast unit tests of the control laws.
#pragma once

#include <Eigen/Core>

namespace kestrel::kernel {

/// Vehicle state in the local NED frame whose origin is home (the take-off point, on the ground).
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

/// What a control law asks of the vehicle.
struct Setpoint {
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_ned_mps2 = Eigen::Vector3d::Zero();  ///< feed-forward (path curvature); may be zero
  double yaw_rad = 0;
};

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
class PointMassVehicle {
 public:
  explicit PointMassVehicle(PointMassParams params = {}) : params_(params) {}
  const VehicleState& state() const { return state_; }
  void step(const Setpoint& sp, double dt_s);

 private:
  PointMassParams params_;
  VehicleState state_;
};

}  // namespace kestrel::kernel
