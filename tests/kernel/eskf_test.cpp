// The vision-aided error-state EKF (kernel/estimation/eskf.hpp) on synthetic IMU samples with known
// biases and noise: at rest and on a circle, fused with noisy pose fixes; the gate.
#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/kernel/estimation/eskf.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"
#include "kestrel/kernel/sim/rng.hpp"

using namespace kestrel::kernel;

namespace {

constexpr double kImuHz = 200;

struct Truth {
  Eigen::Vector3d p, v, a;  ///< world (z down)
  Eigen::Quaterniond q;     ///< body to world
  Eigen::Vector3d w;        ///< body rates
};

/// A horizontal circle of radius r at height h, yawing with the motion (or at rest when r = 0).
Truth circle(double t, double r, double h, double omega) {
  Truth x;
  const double c = std::cos(omega * t), s = std::sin(omega * t);
  x.p = {r * c, r * s, -h};
  x.v = {-r * omega * s, r * omega * c, 0};
  x.a = {-r * omega * omega * c, -r * omega * omega * s, 0};
  x.q = Eigen::Quaterniond(Eigen::AngleAxisd(omega * t, Eigen::Vector3d::UnitZ()));
  x.w = {0, 0, omega};
  return x;
}

struct ImuModel {
  Eigen::Vector3d ba{0.08, -0.05, 0.1}, bg{0.004, -0.003, 0.002};
  double accel_sigma = 0.05, gyro_sigma = 0.002;  // per sample at 200 Hz
  ImuSample sample(const Truth& x, double t, sim::Rng& rng) const {
    ImuSample m;
    m.t_s = t;
    const Eigen::Matrix3d Rt = x.q.toRotationMatrix().transpose();
    m.specific_force_mps2 = Rt * (x.a - Eigen::Vector3d(0, 0, kGravity_mps2)) + ba +
                            Eigen::Vector3d(rng.normal(accel_sigma), rng.normal(accel_sigma), rng.normal(accel_sigma));
    m.rate_radps = x.w + bg + Eigen::Vector3d(rng.normal(gyro_sigma), rng.normal(gyro_sigma), rng.normal(gyro_sigma));
    return m;
  }
};

EskfParams params_for(const ImuModel& imu) {
  EskfParams p;
  p.accel_noise_density = imu.accel_sigma / std::sqrt(kImuHz);
  p.gyro_noise_density = imu.gyro_sigma / std::sqrt(kImuHz);
  return p;
}

PoseFix noisy_fix(const Truth& x, double t, double pos_sigma, double att_sigma, sim::Rng& rng) {
  PoseFix f;
  f.t_s = t;
  f.pos_m = x.p + Eigen::Vector3d(rng.normal(pos_sigma), rng.normal(pos_sigma), rng.normal(pos_sigma));
  const Eigen::Vector3d th(rng.normal(att_sigma), rng.normal(att_sigma), rng.normal(att_sigma));
  f.att = x.q * Eigen::Quaterniond(Eigen::AngleAxisd(th.norm(), th.normalized()));
  f.cov.setZero();
  f.cov.diagonal() << Eigen::Vector3d::Constant(pos_sigma * pos_sigma), Eigen::Vector3d::Constant(att_sigma * att_sigma);
  return f;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

/// Flies `seconds` of the circle with fixes at 20 Hz; returns the position and attitude RMSE over the
/// second half.
std::pair<double, double> run(Eskf& f, const ImuModel& imu, double seconds, double r, double omega, uint64_t seed) {
  sim::Rng rng(seed);
  const Truth x0 = circle(0, r, 1.5, omega);
  f.reset(x0.p + Eigen::Vector3d(0.2, -0.1, 0.05), x0.q * Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX())));
  double se_p = 0, se_a = 0;
  int n = 0;
  const int steps = static_cast<int>(seconds * kImuHz);
  for (int i = 0; i <= steps; ++i) {
    const double t = i / kImuHz;
    const Truth x = circle(t, r, 1.5, omega);
    f.predict(imu.sample(x, t, rng));
    if (i % 10 == 0) f.update_pose(noisy_fix(x, t, 0.01, 0.01, rng));
    if (t > seconds / 2) {
      se_p += (f.estimate().pos_ned_m - x.p).squaredNorm();
      se_a += std::pow(angle_between(f.estimate().att, x.q), 2);
      ++n;
    }
  }
  return {std::sqrt(se_p / n), std::sqrt(se_a / n)};
}

}  // namespace

TEST(Eskf, AtRestConvergesAndEstimatesTheBiases) {
  ImuModel imu;
  Eskf f(params_for(imu));
  auto [pos_rmse, att_rmse] = run(f, imu, 60, 0, 0, 1);
  EXPECT_LT(pos_rmse, 0.006);  // fixes at 1 cm, 20 Hz, filtered
  EXPECT_LT(att_rmse, 0.006);
  const auto& x = f.estimate();
  EXPECT_LT((x.gyro_bias - imu.bg).norm(), 0.0005);
  EXPECT_NEAR(x.accel_bias.z(), imu.ba.z(), 0.02);  // vertical accelerometer bias: directly observable
  EXPECT_GT(f.accepted(), 1000);
}

TEST(Eskf, OnACircleTheAccelerometerBiasBecomesObservable) {
  ImuModel imu;
  Eskf f(params_for(imu));
  auto [pos_rmse, att_rmse] = run(f, imu, 90, 1.5, 0.5, 2);
  EXPECT_LT(pos_rmse, 0.008);
  EXPECT_LT(att_rmse, 0.006);
  EXPECT_LT((f.estimate().accel_bias - imu.ba).norm(), 0.03);
  EXPECT_LT((f.estimate().gyro_bias - imu.bg).norm(), 0.001) << (f.estimate().gyro_bias - imu.bg).transpose();
}

TEST(Eskf, WithoutFixesTheCovarianceGrowsAndTheEstimateDrifts) {
  ImuModel imu;
  Eskf f(params_for(imu));
  run(f, imu, 20, 0, 0, 3);
  const double sigma0 = std::sqrt(f.covariance()(0, 0));
  sim::Rng rng(4);
  const Truth x = circle(0, 0, 1.5, 0);
  for (int i = 1; i <= 400; ++i) f.predict(imu.sample(x, 20 + i / kImuHz, rng));
  EXPECT_GT(std::sqrt(f.covariance()(0, 0)), 3 * sigma0);
}

TEST(Eskf, GateRejectsAnOutlierAndKeepsTheState) {
  ImuModel imu;
  Eskf f(params_for(imu));
  run(f, imu, 20, 0, 0, 5);
  const Eigen::Vector3d before = f.estimate().pos_ned_m;
  const int rejected = f.rejected();
  sim::Rng rng(6);
  PoseFix bad = noisy_fix(circle(20, 0, 1.5, 0), 20, 0.01, 0.01, rng);
  bad.pos_m += Eigen::Vector3d(0.5, 0, 0);  // a wrong marker match: 50 cm off
  EXPECT_FALSE(f.update_pose(bad));
  EXPECT_EQ(f.rejected(), rejected + 1);
  EXPECT_GT(f.last_mahalanobis2(), EskfParams{}.gate_chi2_6);
  EXPECT_EQ(f.estimate().pos_ned_m, before);
  PoseFix good = noisy_fix(circle(20, 0, 1.5, 0), 20, 0.01, 0.01, rng);
  EXPECT_TRUE(f.update_pose(good));
}

TEST(Eskf, AttitudeOutlierIsGatedToo) {
  ImuModel imu;
  Eskf f(params_for(imu));
  run(f, imu, 20, 0, 0, 7);
  sim::Rng rng(8);
  PoseFix bad = noisy_fix(circle(20, 0, 1.5, 0), 20, 0.01, 0.01, rng);
  bad.att = bad.att * Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));  // the IPPE mirror
  EXPECT_FALSE(f.update_pose(bad));
}

TEST(Eskf, PositionFixesAloneHoldThePosition) {
  ImuModel imu;
  Eskf f(params_for(imu));
  sim::Rng rng(9);
  const Truth x = circle(0, 0, 1.5, 0);
  f.reset(x.p + Eigen::Vector3d(0.3, 0.3, 0), x.q);
  for (int i = 0; i <= 30 * 200; ++i) {
    const double t = i / kImuHz;
    f.predict(imu.sample(x, t, rng));
    if (i % 10 == 0) {
      PositionFix pf;
      pf.t_s = t;
      pf.pos_m = x.p + Eigen::Vector3d(rng.normal(0.05), rng.normal(0.05), rng.normal(0.05));
      pf.cov = Eigen::Matrix3d::Identity() * 0.05 * 0.05;
      f.update_position(pf);
    }
  }
  EXPECT_LT((f.estimate().pos_ned_m - x.p).norm(), 0.05);
  // Tilt from gravity under position fixes, up to the horizontal accelerometer bias (at rest the two
  // cannot be told apart: a tilt of b/g looks like a bias b); yaw is unobservable at rest without
  // attitude fixes.
  const Eigen::Vector3d down_est = f.estimate().att.toRotationMatrix().col(2), down = x.q.toRotationMatrix().col(2);
  const double tilt_limit = imu.ba.head<2>().norm() / kGravity_mps2 + 0.003;
  EXPECT_LT(std::acos(std::min(1.0, down_est.dot(down))), tilt_limit);
}

TEST(Eskf, NotInitialisedRefusesFixes) {
  Eskf f;
  EXPECT_FALSE(f.initialised());
  EXPECT_FALSE(f.update_pose(PoseFix{}));
  EXPECT_FALSE(f.update_position(PositionFix{}));
}
