// Point-mass vehicle dynamics: velocity lag with acceleration and speed limits, ground contact.
#include "kestrel/kernel/sim/point_mass.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace kestrel::kernel {

namespace {
double wrap_pi(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}
}  // namespace

void PointMassVehicle::step(const Setpoint& sp, double dt_s) {
  const auto& p = params_;
  Eigen::Vector3d target = sp.vel_ned_mps;
  // Saturate the commanded velocity to the airframe's envelope.
  Eigen::Vector2d h = target.head<2>();
  if (h.norm() > p.max_horiz_speed_mps) h *= p.max_horiz_speed_mps / h.norm();
  target.head<2>() = h;
  target.z() = std::clamp(target.z(), -p.max_climb_mps, p.max_descent_mps);

  Eigen::Vector3d accel = (target - state_.vel_ned_mps) / p.vel_time_constant_s;
  Eigen::Vector2d ah = accel.head<2>();
  if (ah.norm() > p.max_horiz_accel_mps2) ah *= p.max_horiz_accel_mps2 / ah.norm();
  accel.head<2>() = ah;
  accel.z() = std::clamp(accel.z(), -p.max_vert_accel_mps2, p.max_vert_accel_mps2);

  if (state_.on_ground) {
    // On the ground only a climb command moves the vehicle; it sits still otherwise.
    if (target.z() >= 0) {
      state_.vel_ned_mps.setZero();
      return;
    }
    state_.on_ground = false;
  }

  state_.vel_ned_mps += accel * dt_s;
  state_.pos_ned_m += state_.vel_ned_mps * dt_s;
  double dyaw = std::clamp(wrap_pi(sp.yaw_rad - state_.yaw_rad), -p.max_yaw_rate_radps * dt_s,
                           p.max_yaw_rate_radps * dt_s);
  state_.yaw_rad = wrap_pi(state_.yaw_rad + dyaw);

  if (state_.pos_ned_m.z() >= 0 && state_.vel_ned_mps.z() >= 0) {  // touchdown
    state_.pos_ned_m.z() = 0;
    state_.vel_ned_mps.setZero();
    state_.on_ground = true;
  }
}

}  // namespace kestrel::kernel
