// Simulated flight stack: body, sensors, EKF, controller (see simulated_vehicle.hpp).
#include "kestrel/kernel/sim/simulated_vehicle.hpp"

#include <cmath>

namespace kestrel::kernel::sim {

Eigen::Vector3d euler_rpy(const Eigen::Quaterniond& q) {
  Eigen::Matrix3d R = q.toRotationMatrix();
  double pitch = -std::asin(std::clamp(R(2, 0), -1.0, 1.0));
  double roll = std::atan2(R(2, 1), R(2, 2));
  double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

SimulatedVehicle::SimulatedVehicle(const VehicleParams& p, EkfParams ekf)
    : params_(p), body_(p), sensors_(p.sensors, p.seed), ekf_(ekf, sensors_.field_ned()), ctl_(p) {
  readings_.imu.reserve(64);
  refresh();
}

void SimulatedVehicle::step(const Setpoint& sp, double dt_s) {
  ActuatorCommand cmd = ctl_.update(sp, ekf_.estimate(), est_.on_ground, dt_s);
  const double imu_dt = 1.0 / params_.sensors.imu_rate_hz;
  int n = std::max(1, static_cast<int>(std::lround(dt_s / imu_dt)));
  for (int i = 0; i < n; ++i) {
    body_.step(cmd, dt_s / n);
    t_ += dt_s / n;
    sensors_.sample(body_, t_, readings_);
    for (const auto& m : readings_.imu) ekf_.predict(m);
    if (readings_.gps) ekf_.update_gps(*readings_.gps);
    if (readings_.baro) ekf_.update_baro(*readings_.baro);
    if (readings_.mag) ekf_.update_mag(*readings_.mag);
    if (readings_.contact && body_.thrust_N() < 0.9 * body_.hover_thrust_N()) ekf_.update_ground_contact();
  }
  refresh();
}

void SimulatedVehicle::refresh() {
  const auto& s = body_.state();
  truth_.pos_ned_m = s.pos_ned_m;
  truth_.vel_ned_mps = s.vel_ned_mps;
  Eigen::Vector3d rpy = euler_rpy(s.att);
  truth_.roll_rad = rpy.x(), truth_.pitch_rad = rpy.y(), truth_.yaw_rad = rpy.z();
  truth_.on_ground = s.on_ground;
  const auto& x = ekf_.estimate();
  est_.pos_ned_m = x.pos_ned_m;
  est_.vel_ned_mps = x.vel_ned_mps;
  rpy = euler_rpy(x.att);
  est_.roll_rad = rpy.x(), est_.pitch_rad = rpy.y(), est_.yaw_rad = rpy.z();
  est_.on_ground = s.on_ground;  // skid contact switch
  if (est_.on_ground) est_.pos_ned_m.z() = std::max(est_.pos_ned_m.z(), -0.05);
}

}  // namespace kestrel::kernel::sim
