// Vision-aided error-state EKF (see eskf.hpp).
#include "kestrel/kernel/estimation/eskf.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "kestrel/kernel/io/vehicle_state.hpp"
#include "imu_error_state.hpp"

namespace kestrel::kernel {

namespace {
Eigen::Quaterniond exp_q(const Eigen::Vector3d& th) {
  const double a = th.norm();
  return a > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, th / a)) : Eigen::Quaterniond::Identity();
}
}  // namespace

Eskf::Eskf(const EskfParams& p) : p_(p) { reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()); initialised_ = false; }

void Eskf::reset(const Eigen::Vector3d& pos, const Eigen::Quaterniond& att) {
  x_ = NavEstimate{};
  x_.pos_ned_m = pos;
  x_.att = att.normalized();
  P_.setZero();
  auto set = [&](int i, double s) { P_.block<3, 3>(i, i) = Eigen::Matrix3d::Identity() * s * s; };
  set(0, p_.init_pos_sigma_m);
  set(3, p_.init_vel_sigma_mps);
  set(6, p_.init_att_sigma_rad);
  set(9, p_.init_accel_bias_sigma);
  set(12, p_.init_gyro_bias_sigma);
  initialised_ = true;
  x_.pos_sigma_h_m = std::sqrt(P_(0, 0) + P_(1, 1));
}

void Eskf::predict(const ImuSample& m) {
  if (t_ < 0) t_ = m.t_s;
  const double dt = m.t_s - t_;
  t_ = m.t_s;
  const Eigen::Vector3d f = m.specific_force_mps2 - x_.accel_bias;
  const Eigen::Vector3d w = m.rate_radps - x_.gyro_bias;
  x_.rate_body_radps = w;
  if (dt <= 0 || !initialised_) return;
  const Eigen::Matrix3d R = x_.att.toRotationMatrix();
  detail::strapdown(x_, f, w, dt);
  // Error dynamics: d(dp) = dv, d(dv) = -R [f]x dth - R dba, d(dth) = -[w]x dth - dbg.
  detail::propagate_error_state<kStates>(
      P_, R, f, w, dt, {p_.accel_noise_density, p_.gyro_noise_density, p_.accel_bias_walk, p_.gyro_bias_walk});
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

template <int M>
bool Eskf::correct(const Eigen::Matrix<double, M, kStates>& H, const Eigen::Matrix<double, M, 1>& r,
                   const Eigen::Matrix<double, M, M>& Rm, double gate_chi2) {
  const Eigen::Matrix<double, M, M> S = H * P_ * H.transpose() + Rm;
  Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  last_d2_ = r.dot(llt.solve(r));
  if (gate_chi2 > 0 && last_d2_ > gate_chi2) {
    ++rejected_;
    return false;
  }
  const Eigen::Matrix<double, kStates, M> K = llt.solve(H * P_).transpose();
  inject(K * r);
  const Matrix I_KH = Matrix::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * Rm * K.transpose();  // Joseph form
  if (gate_chi2 > 0) ++accepted_;  // counts fixes, not the zero-velocity pseudo-measurement
  return true;
}

void Eskf::inject(const Eigen::Matrix<double, kStates, 1>& dx) {
  x_.pos_ned_m += dx.segment<3>(0);
  x_.vel_ned_mps += dx.segment<3>(3);
  x_.att = (x_.att * exp_q(dx.segment<3>(6))).normalized();
  x_.accel_bias += dx.segment<3>(9);
  x_.gyro_bias += dx.segment<3>(12);
  // The reset Jacobian of the attitude error (I - [dth/2]x) is left out: dth is small after each fix.
  x_.pos_sigma_h_m = std::sqrt(std::max(0.0, P_(0, 0) + P_(1, 1)));
}

bool Eskf::update_pose(const PoseFix& f) {
  if (!initialised_) return false;
  Eigen::Matrix<double, 6, kStates> H = Eigen::Matrix<double, 6, kStates>::Zero();
  H.block<3, 3>(0, 0).setIdentity();
  H.block<3, 3>(3, 6).setIdentity();
  Eigen::Matrix<double, 6, 1> r;
  const Eigen::AngleAxisd e(x_.att.conjugate() * f.att.normalized());  // R_est^T R_meas = exp([dth]x)
  r << f.pos_m - x_.pos_ned_m, e.axis() * e.angle();
  const bool ok = correct<6>(H, r, f.cov, p_.gate_chi2_6);
  x_.pos_sigma_h_m = std::sqrt(std::max(0.0, P_(0, 0) + P_(1, 1)));
  return ok;
}

bool Eskf::update_position(const PositionFix& f) {
  if (!initialised_) return false;
  Eigen::Matrix<double, 3, kStates> H = Eigen::Matrix<double, 3, kStates>::Zero();
  H.block<3, 3>(0, 0).setIdentity();
  const Eigen::Matrix<double, 3, 1> r = f.pos_m - x_.pos_ned_m;
  const bool ok = correct<3>(H, r, f.cov, p_.gate_chi2_3);
  x_.pos_sigma_h_m = std::sqrt(std::max(0.0, P_(0, 0) + P_(1, 1)));
  return ok;
}

void Eskf::update_zero_velocity() {
  if (!initialised_) return;
  Eigen::Matrix<double, 3, kStates> H = Eigen::Matrix<double, 3, kStates>::Zero();
  H.block<3, 3>(0, 3).setIdentity();
  const Eigen::Matrix<double, 3, 1> r = -x_.vel_ned_mps;
  const Eigen::Matrix3d Rm = Eigen::Matrix3d::Identity() * 0.02 * 0.02;
  correct<3>(H, r, Rm, 0.0);
}

}  // namespace kestrel::kernel
