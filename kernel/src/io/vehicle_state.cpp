// Attitude conversion shared by the estimator's users and the simulator (see io/vehicle_state.hpp).
#include "kestrel/kernel/io/vehicle_state.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::kernel {

Eigen::Vector3d euler_rpy(const Eigen::Quaterniond& q) {
  Eigen::Matrix3d R = q.toRotationMatrix();
  double pitch = -std::asin(std::clamp(R(2, 0), -1.0, 1.0));
  double roll = std::atan2(R(2, 1), R(2, 2));
  double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

VehicleState vehicle_state(const Eigen::Vector3d& pos_ned_m, const Eigen::Vector3d& vel_ned_mps,
                           const Eigen::Quaterniond& att, bool on_ground) {
  VehicleState s;
  s.pos_ned_m = pos_ned_m;
  s.vel_ned_mps = vel_ned_mps;
  const Eigen::Vector3d rpy = euler_rpy(att);
  s.roll_rad = rpy.x(), s.pitch_rad = rpy.y(), s.yaw_rad = rpy.z();
  s.on_ground = on_ground;
  return s;
}

}  // namespace kestrel::kernel
