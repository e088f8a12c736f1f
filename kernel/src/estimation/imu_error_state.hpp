// Internal to the estimators: what NavEkf (ekf.hpp) and Eskf (eskf.hpp) share — the strapdown step
// of the nominal state on one IMU sample and the propagation of the 15 error states they have in
// common (position, velocity, body-axis attitude, accelerometer bias, gyro bias, in that order at the
// top-left of their covariance), first order in dt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"

namespace kestrel::kernel::detail {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Integrates position, velocity and attitude over `dt` on the bias-corrected specific force `f` and
/// rates `w` (body axes); gravity along +z of the frame.
inline void strapdown(NavEstimate& x, const Eigen::Vector3d& f, const Eigen::Vector3d& w, double dt) {
  const Eigen::Matrix3d R = x.att.toRotationMatrix();
  Eigen::Vector3d acc = R * f + Eigen::Vector3d(0, 0, kGravity_mps2);
  x.pos_ned_m += x.vel_ned_mps * dt + 0.5 * acc * dt * dt;
  x.vel_ned_mps += acc * dt;
  double ang = w.norm() * dt;
  if (ang > 0) x.att = (x.att * Eigen::Quaterniond(Eigen::AngleAxisd(ang, w / w.norm()))).normalized();
}

struct ImuNoise {
  double accel, gyro, accel_bias_walk, gyro_bias_walk;  ///< densities (per sqrt(s))
};

/// P <- F P F^T + Q over the first 15 states (the rest carried by identity, their noise the caller's),
/// with `R` the attitude before the step. Not symmetrised: the caller does once it added its own noise.
template <int N>
void propagate_error_state(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix3d& R, const Eigen::Vector3d& f,
                           const Eigen::Vector3d& w, double dt, const ImuNoise& q) {
  using Matrix = Eigen::Matrix<double, N, N>;
  Matrix F = Matrix::Identity();
  F.template block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() * dt;
  F.template block<3, 3>(3, 6) = -R * skew(f) * dt;
  F.template block<3, 3>(3, 9) = -R * dt;
  F.template block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() - skew(w) * dt;
  F.template block<3, 3>(6, 12) = -Eigen::Matrix3d::Identity() * dt;
  P = F * P * F.transpose();
  auto add = [&](int i, double density) {
    for (int k = 0; k < 3; ++k) P(i + k, i + k) += density * density * dt;
  };
  add(3, q.accel);
  add(6, q.gyro);
  add(9, q.accel_bias_walk);
  add(12, q.gyro_bias_walk);
}

}  // namespace kestrel::kernel::detail
