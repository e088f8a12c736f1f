// Cascaded velocity/attitude/rate controller (see flight_controller.hpp).
#include "kestrel/kernel/control/flight_controller.hpp"

#include "kestrel/kernel/io/vehicle_state.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace kestrel::kernel {

namespace {
double wrap_pi(double a) { return std::remainder(a, 2 * std::numbers::pi); }
Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }
}  // namespace

ActuatorCommand FlightController::update(const Setpoint& sp, const NavEstimate& x, bool on_ground,
                                              double dt) {
  const double m = p_.mass_kg, g = kGravity_mps2;
  Eigen::Vector3d v_sp = sp.vel_ned_mps;
  Eigen::Vector2d vh = v_sp.head<2>();
  if (vh.norm() > p_.max_horiz_speed_mps) vh *= p_.max_horiz_speed_mps / vh.norm();
  v_sp.head<2>() = vh;
  v_sp.z() = std::clamp(v_sp.z(), -p_.max_climb_mps, p_.max_descent_mps);

  ActuatorCommand out;
  if (on_ground && v_sp.z() >= -0.05) {  // stay on the ground: rotor idle, no torques
    integral_.setZero();
    return out;
  }
  Eigen::Vector3d err = v_sp - x.vel_ned_mps;
  if (!on_ground) {
    integral_ += err * p_.gains.vel_int_gain_per_s2 * dt;
    double lim = p_.gains.vel_int_limit_mps2;
    integral_ = integral_.cwiseMax(-lim).cwiseMin(lim);
  }
  Eigen::Vector3d acc = sp.accel_ned_mps2 + err * p_.gains.vel_gain_per_s + integral_;
  Eigen::Vector3d F = m * (acc - Eigen::Vector3d(0, 0, g));  // wanted thrust force, NED
  // Limit tilt: keep the vertical component, shrink the horizontal one.
  double up = std::max(-F.z(), 0.3 * m * g);
  double max_h = up * std::tan(p_.max_tilt_deg * std::numbers::pi / 180);
  Eigen::Vector2d Fh = F.head<2>();
  if (Fh.norm() > max_h) Fh *= max_h / Fh.norm();
  F = Eigen::Vector3d(Fh.x(), Fh.y(), -up);

  const Eigen::Matrix3d R = x.att.toRotationMatrix();
  Eigen::Vector3d zb = -F.normalized();
  Eigen::Vector3d xc(std::cos(sp.yaw_rad), std::sin(sp.yaw_rad), 0);
  Eigen::Vector3d yb = zb.cross(xc).normalized();
  Eigen::Vector3d xb = yb.cross(zb);
  Eigen::Matrix3d Rd;
  Rd.col(0) = xb;
  Rd.col(1) = yb;
  Rd.col(2) = zb;
  out.thrust_N = std::clamp(F.dot(-R.col(2)), 0.0, p_.max_thrust_N);

  // Attitude error (body axes); heading gets its own, gentler gain and a rate limit.
  Eigen::Vector3d eR = 0.5 * vee(Rd.transpose() * R - R.transpose() * Rd);
  Eigen::Vector3d w_cmd = -p_.gains.att_gain_per_s * eR;
  double yaw_err = wrap_pi(sp.yaw_rad - x.yaw_rad());
  double max_yaw_rate = p_.max_yaw_rate_dps * std::numbers::pi / 180;
  w_cmd.z() = std::clamp(p_.gains.yaw_gain_per_s * yaw_err, -max_yaw_rate, max_yaw_rate);
  const Eigen::Vector3d I = p_.inertia_kgm2;
  Eigen::Vector3d w = x.rate_body_radps;
  out.torque_Nm = I.cwiseProduct(p_.gains.rate_gain_per_s * (w_cmd - w)) + w.cross(I.cwiseProduct(w)) +
                  p_.rot_damping_Nms.cwiseProduct(w);
  return out;
}

}  // namespace kestrel::kernel
