// Navigation filter: an error-state extended Kalman filter (Eigen, fixed-size) that propagates
// position, velocity and attitude on the IMU (specific force, body rates) and corrects them with GPS
// position and velocity, barometric height, the magnetometer's field direction and, while the skids
// touch the ground, a zero-velocity/zero-height update. Its 16 error states are position, velocity,
// attitude (small angle, body axes), accelerometer bias, gyro bias and barometer offset. Without GPS
// it keeps integrating the IMU, held vertically by the barometer: short gaps cost a slow drift,
// reported by the growing position deviation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/io/sensor_samples.hpp"

namespace kestrel::kernel {

struct EkfParams {
  double accel_noise_mps2 = 0.1;     ///< process noise densities
  double gyro_noise_radps = 0.004;
  double accel_bias_walk = 0.001;
  double gyro_bias_walk = 0.0001;
  double baro_bias_walk = 0.01;
  double gps_pos_sigma_h_m = 0.12;   ///< measurement deviations
  double gps_pos_sigma_v_m = 0.25;
  double gps_vel_sigma_mps = 0.08;
  double baro_sigma_m = 0.3;
  double mag_sigma = 0.03;
  double gps_gate_sigma = 8.0;       ///< innovations beyond this many deviations are rejected
};

struct NavEstimate {
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond att = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_body_radps = Eigen::Vector3d::Zero();  ///< gyro minus estimated bias
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero(), gyro_bias = Eigen::Vector3d::Zero();
  double baro_offset_m = 0;
  double pos_sigma_h_m = 0;  ///< 1-sigma horizontal position uncertainty
  double yaw_rad() const;
};

class NavEkf {
 public:
  using Matrix = Eigen::Matrix<double, 16, 16>;
  NavEkf(EkfParams p, Eigen::Vector3d field_ned);
  /// Starts (or restarts) the filter at a known position, velocity and yaw (level attitude).
  void reset(const Eigen::Vector3d& pos_ned_m, const Eigen::Vector3d& vel_ned_mps, double yaw_rad);
  void predict(const ImuSample& m);
  /// Returns false when the fix was rejected by the innovation gate.
  bool update_gps(const GpsFix& g);
  void update_baro(const BaroSample& b);
  void update_mag(const MagSample& m);
  /// On the ground: velocity zero, height zero.
  void update_ground_contact();
  const NavEstimate& estimate() const { return x_; }
  const Matrix& covariance() const { return P_; }
  double last_gps_t_s() const { return last_gps_t_; }
  double t_s() const { return t_; }

 private:
  template <int M>
  bool correct(const Eigen::Matrix<double, M, 16>& H, const Eigen::Matrix<double, M, 1>& r,
               const Eigen::Matrix<double, M, M>& Rm, double gate_sigma);
  void inject(const Eigen::Matrix<double, 16, 1>& dx);
  EkfParams p_;
  Eigen::Vector3d field_ned_;
  NavEstimate x_;
  Matrix P_;
  double t_ = -1, last_gps_t_ = 0;  // reset() places the filter on a known point: as good as a fix at t=0
};

}  // namespace kestrel::kernel
