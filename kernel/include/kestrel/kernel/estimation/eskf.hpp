// Vision-aided navigation filter (thesis 3.5.4): an error-state EKF whose nominal state is position,
// velocity, attitude quaternion, accelerometer bias and gyro bias, propagated on the IMU (specific
// force, body rates), and corrected by full 6-DoF pose fixes of the vehicle in the world frame — the
// pose a camera's view of a marker map gives once the camera-to-body calibration is applied
// (estimation/marker_nav.hpp) — or by position-only fixes (the ground robot's relative-pose
// corrections of cooperative navigation). Its 15 error states are position, velocity, attitude (small
// angle, body axes: R_true = R_est (I + [dth]x)), accelerometer bias, gyro bias. Every fix is gated
// on its Mahalanobis distance (chi-square, 6 or 3 degrees of freedom). No GPS, barometer or
// magnetometer: indoors the marker map is the only absolute reference.
//
// World frame: any right-handed frame with z down along gravity (the marker map's, NED-aligned);
// the estimate is reported as the flight stack's NavEstimate so the flight controller flies on it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/io/sensor_samples.hpp"

namespace kestrel::kernel {

struct EskfParams {
  double accel_noise_density = 0.01;   ///< m/s^2/sqrt(Hz): velocity random walk
  double gyro_noise_density = 0.0005;  ///< rad/s/sqrt(Hz): angle random walk
  double accel_bias_walk = 0.001;      ///< m/s^2 per sqrt(s)
  double gyro_bias_walk = 0.0001;      ///< rad/s per sqrt(s)
  double init_pos_sigma_m = 1.0, init_vel_sigma_mps = 0.3, init_att_sigma_rad = 0.1;
  double init_accel_bias_sigma = 0.1, init_gyro_bias_sigma = 0.005;
  double gate_chi2_6 = 22.46;  ///< 6 dof, 99.9 %: a pose fix with a larger Mahalanobis distance is rejected
  double gate_chi2_3 = 16.27;  ///< 3 dof, 99.9 %
};

/// A pose of the body in the world frame measured at t_s, with its covariance over (position error in
/// world axes, attitude error in body axes) — the filter's own error coordinates.
struct PoseFix {
  double t_s = 0;
  Eigen::Vector3d pos_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond att = Eigen::Quaterniond::Identity();  ///< body to world
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
  int markers = 0;  ///< how many markers (or points) it was computed from, for reports
};

/// A position of the body in the world frame with its covariance (world axes).
struct PositionFix {
  double t_s = 0;
  Eigen::Vector3d pos_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * 1e-2;
};

class Eskf {
 public:
  static constexpr int kStates = 15;
  using Matrix = Eigen::Matrix<double, kStates, kStates>;
  explicit Eskf(const EskfParams& p = {});
  /// Starts (or restarts) the filter at a pose (velocity zero, biases zero, initial deviations).
  void reset(const Eigen::Vector3d& pos_m, const Eigen::Quaterniond& att);
  bool initialised() const { return initialised_; }
  /// Propagates the nominal state and the covariance to the sample's time on its readings.
  void predict(const ImuSample& m);
  /// Returns false when the fix was gated out (or the filter is not initialised: call reset first).
  bool update_pose(const PoseFix& f);
  bool update_position(const PositionFix& f);
  /// Resting on the ground: velocity zero (deviation 2 cm/s).
  void update_zero_velocity();
  const NavEstimate& estimate() const { return x_; }
  const Matrix& covariance() const { return P_; }
  double t_s() const { return t_; }
  int accepted() const { return accepted_; }
  int rejected() const { return rejected_; }
  /// The squared Mahalanobis distance of the last fix offered (accepted or not).
  double last_mahalanobis2() const { return last_d2_; }

 private:
  template <int M>
  bool correct(const Eigen::Matrix<double, M, kStates>& H, const Eigen::Matrix<double, M, 1>& r,
               const Eigen::Matrix<double, M, M>& Rm, double gate_chi2);
  void inject(const Eigen::Matrix<double, kStates, 1>& dx);
  EskfParams p_;
  NavEstimate x_;
  Matrix P_ = Matrix::Identity();
  double t_ = -1, last_d2_ = 0;
  bool initialised_ = false;
  int accepted_ = 0, rejected_ = 0;
};

}  // namespace kestrel::kernel
