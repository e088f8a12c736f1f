// Sensor models (see sensors.hpp).
#include "kestrel/kernel/sim/sensors.hpp"

#include <cmath>
#include <numbers>

namespace kestrel::kernel::sim {

Eigen::Vector3d earth_field_ned(double declination_deg, double inclination_deg) {
  double d = declination_deg * std::numbers::pi / 180, i = inclination_deg * std::numbers::pi / 180;
  return {std::cos(i) * std::cos(d), std::cos(i) * std::sin(d), std::sin(i)};
}

SensorSuite::SensorSuite(const SensorParams& p, uint64_t seed)
    : p_(p), rng_(seed ^ 0x53454e53ULL), field_ned_(earth_field_ned(p.mag_declination_deg, p.mag_inclination_deg)) {
  for (int i = 0; i < 3; ++i) accel_bias_[i] = rng_.normal(p.accel_bias_mps2);
  for (int i = 0; i < 3; ++i) gyro_bias_[i] = rng_.normal(p.gyro_bias_radps);
  for (int i = 0; i < 3; ++i) gps_err_[i] = rng_.normal(p.gps_bias_m) * (i == 2 ? 1.5 : 1.0);
  baro_bias_ = rng_.normal(p.baro_bias_m);
}

void SensorSuite::sample(const RigidBody& body, double t, SensorReadings& out) {
  out.imu.clear();
  out.gps.reset();
  out.baro.reset();
  out.mag.reset();
  const auto& s = body.state();
  out.contact = s.on_ground;
  out.skids_loaded = s.on_ground && body.thrust_N() < 0.9 * body.hover_thrust_N();
  const Eigen::Matrix3d Rt = s.att.toRotationMatrix().transpose();
  const double imu_dt = 1.0 / p_.imu_rate_hz;
  double elapsed = t - last_t_;
  last_t_ = t;
  // Biases wander with time.
  double sq = std::sqrt(std::max(elapsed, 0.0));
  for (int i = 0; i < 3; ++i) {
    accel_bias_[i] += rng_.normal(p_.accel_bias_walk) * sq;
    gyro_bias_[i] += rng_.normal(p_.gyro_bias_walk) * sq;
  }
  while (next_imu_ <= t + 1e-9) {
    ImuSample m;
    m.t_s = next_imu_;
    Eigen::Vector3d f = Rt * (s.accel_ned_mps2 - Eigen::Vector3d(0, 0, kGravity_mps2));
    if (s.on_ground) f = Rt * Eigen::Vector3d(0, 0, -kGravity_mps2);
    double an = p_.accel_noise_mps2, gn = p_.gyro_noise_radps;
    m.specific_force_mps2 = f + accel_bias_ + Eigen::Vector3d(rng_.normal(an), rng_.normal(an), rng_.normal(an));
    m.rate_radps = s.rate_body_radps + gyro_bias_ + Eigen::Vector3d(rng_.normal(gn), rng_.normal(gn), rng_.normal(gn));
    out.imu.push_back(m);
    next_imu_ += imu_dt;
  }
  if (next_gps_ <= t + 1e-9) {
    double gdt = 1.0 / p_.gps_rate_hz;
    double a = std::exp(-gdt / p_.gps_bias_tau_s), b = std::sqrt(1 - a * a);
    for (int i = 0; i < 3; ++i) gps_err_[i] = a * gps_err_[i] + b * rng_.normal(p_.gps_bias_m) * (i == 2 ? 1.5 : 1.0);
    if (gps_on_) {
      GpsFix g;
      g.t_s = next_gps_;
      g.pos_ned_m = s.pos_ned_m + gps_err_ +
                    Eigen::Vector3d(rng_.normal(p_.gps_noise_h_m), rng_.normal(p_.gps_noise_h_m), rng_.normal(p_.gps_noise_v_m));
      double vn = p_.gps_vel_noise_mps;
      g.vel_ned_mps = s.vel_ned_mps + Eigen::Vector3d(rng_.normal(vn), rng_.normal(vn), rng_.normal(vn) * 1.5);
      out.gps = g;
    }
    while (next_gps_ <= t + 1e-9) next_gps_ += gdt;
  }
  if (next_baro_ <= t + 1e-9) {
    out.baro = BaroSample{next_baro_, -s.pos_ned_m.z() + baro_bias_ + rng_.normal(p_.baro_noise_m)};
    while (next_baro_ <= t + 1e-9) next_baro_ += 1.0 / p_.baro_rate_hz;
  }
  if (next_mag_ <= t + 1e-9) {
    Eigen::Vector3d m = Rt * field_ned_;
    for (int i = 0; i < 3; ++i) m[i] += rng_.normal(p_.mag_noise);
    out.mag = MagSample{next_mag_, m.normalized()};
    while (next_mag_ <= t + 1e-9) next_mag_ += 1.0 / p_.mag_rate_hz;
  }
}

}  // namespace kestrel::kernel::sim
