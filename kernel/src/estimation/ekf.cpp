// Error-state EKF (see ekf.hpp). Attitude error is a body-axis small angle: R_true = R_est (I + [dth]x).
#include "kestrel/kernel/estimation/ekf.hpp"

#include "kestrel/kernel/io/vehicle_state.hpp"
#include "imu_error_state.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace kestrel::kernel {

namespace {
using detail::skew;
}  // namespace

double NavEstimate::yaw_rad() const {
  Eigen::Vector3d fwd = att.toRotationMatrix().col(0);
  return std::atan2(fwd.y(), fwd.x());
}

NavEkf::NavEkf(EkfParams p, Eigen::Vector3d field_ned) : p_(p), field_ned_(field_ned.normalized()) {
  reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0);
}

void NavEkf::reset(const Eigen::Vector3d& pos, const Eigen::Vector3d& vel, double yaw) {
  x_ = NavEstimate{};
  x_.pos_ned_m = pos;
  x_.vel_ned_mps = vel;
  x_.att = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  P_.setZero();
  P_.diagonal() << 1, 1, 1, 0.25, 0.25, 0.25, 0.02, 0.02, 0.1, 0.01, 0.01, 0.01, 1e-5, 1e-5, 1e-5, 1.0;
}

void NavEkf::predict(const ImuSample& m) {
  if (t_ < 0) t_ = m.t_s;
  double dt = m.t_s - t_;
  t_ = m.t_s;
  Eigen::Vector3d f = m.specific_force_mps2 - x_.accel_bias;
  Eigen::Vector3d w = m.rate_radps - x_.gyro_bias;
  x_.rate_body_radps = w;
  if (dt <= 0) return;
  const Eigen::Matrix3d R = x_.att.toRotationMatrix();
  detail::strapdown(x_, f, w, dt);
  detail::propagate_error_state<16>(P_, R, f, w, dt,
                                    {p_.accel_noise_mps2, p_.gyro_noise_radps, p_.accel_bias_walk, p_.gyro_bias_walk});
  P_(15, 15) += p_.baro_bias_walk * p_.baro_bias_walk * dt;
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

template <int M>
bool NavEkf::correct(const Eigen::Matrix<double, M, 16>& H, const Eigen::Matrix<double, M, 1>& r,
                     const Eigen::Matrix<double, M, M>& Rm, double gate) {
  Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + Rm;
  Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  if (gate > 0) {
    double d2 = r.dot(llt.solve(r));
    if (d2 > gate * gate * M) return false;
  }
  Eigen::Matrix<double, 16, M> K = (llt.solve(H * P_)).transpose();
  inject(K * r);
  Matrix I_KH = Matrix::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * Rm * K.transpose();  // Joseph form
  return true;
}

void NavEkf::inject(const Eigen::Matrix<double, 16, 1>& dx) {
  x_.pos_ned_m += dx.segment<3>(0);
  x_.vel_ned_mps += dx.segment<3>(3);
  Eigen::Vector3d dth = dx.segment<3>(6);
  if (dth.norm() > 0) x_.att = (x_.att * Eigen::Quaterniond(Eigen::AngleAxisd(dth.norm(), dth.normalized()))).normalized();
  x_.accel_bias += dx.segment<3>(9);
  x_.gyro_bias += dx.segment<3>(12);
  x_.baro_offset_m += dx(15);
  x_.pos_sigma_h_m = std::sqrt(std::max(0.0, P_(0, 0) + P_(1, 1)));
}

bool NavEkf::update_gps(const GpsFix& g) {
  Eigen::Matrix<double, 6, 16> H = Eigen::Matrix<double, 6, 16>::Zero();
  H.block<3, 3>(0, 0).setIdentity();
  H.block<3, 3>(3, 3).setIdentity();
  Eigen::Matrix<double, 6, 1> r;
  r << g.pos_ned_m - x_.pos_ned_m, g.vel_ned_mps - x_.vel_ned_mps;
  Eigen::Matrix<double, 6, 6> Rm = Eigen::Matrix<double, 6, 6>::Zero();
  double h = p_.gps_pos_sigma_h_m, v = p_.gps_pos_sigma_v_m, s = p_.gps_vel_sigma_mps;
  Rm.diagonal() << h * h, h * h, v * v, s * s, s * s, 2.25 * s * s;
  // After a long gap the filter has drifted: accept the fix unconditionally (no gate).
  bool long_gap = g.t_s - last_gps_t_ > 5.0;
  bool ok = correct<6>(H, r, Rm, long_gap ? 0.0 : p_.gps_gate_sigma);
  if (ok) last_gps_t_ = g.t_s;
  x_.pos_sigma_h_m = std::sqrt(std::max(0.0, P_(0, 0) + P_(1, 1)));
  return ok;
}

void NavEkf::update_baro(const BaroSample& b) {
  // Measured height = -pz + offset.
  Eigen::Matrix<double, 1, 16> H = Eigen::Matrix<double, 1, 16>::Zero();
  H(0, 2) = -1;
  H(0, 15) = 1;
  Eigen::Matrix<double, 1, 1> r(b.alt_m - (-x_.pos_ned_m.z() + x_.baro_offset_m));
  Eigen::Matrix<double, 1, 1> Rm(p_.baro_sigma_m * p_.baro_sigma_m);
  correct<1>(H, r, Rm, 0.0);
}

void NavEkf::update_mag(const MagSample& m) {
  const Eigen::Matrix3d R = x_.att.toRotationMatrix();
  Eigen::Vector3d pred = R.transpose() * field_ned_;
  Eigen::Matrix<double, 3, 16> H = Eigen::Matrix<double, 3, 16>::Zero();
  H.block<3, 3>(0, 6) = skew(pred);
  Eigen::Matrix<double, 3, 1> r = m.field_body - pred;
  Eigen::Matrix<double, 3, 3> Rm = Eigen::Matrix3d::Identity() * p_.mag_sigma * p_.mag_sigma;
  correct<3>(H, r, Rm, 0.0);
}

void NavEkf::update_ground_contact() {
  Eigen::Matrix<double, 4, 16> H = Eigen::Matrix<double, 4, 16>::Zero();
  H(0, 2) = 1;
  H.block<3, 3>(1, 3).setIdentity();
  Eigen::Matrix<double, 4, 1> r;
  r << -x_.pos_ned_m.z(), -x_.vel_ned_mps;
  Eigen::Matrix<double, 4, 4> Rm = Eigen::Matrix<double, 4, 4>::Identity() * 0.02 * 0.02;
  correct<4>(H, r, Rm, 0.0);
}

}  // namespace kestrel::kernel
