// Rigid-body dynamics, wind, battery and pan-tilt unit (see rigid_body.hpp).
#include "kestrel/kernel/sim/rigid_body.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::kernel::sim {

void Wind::step(double dt_s) {
  if (p_.gust_sigma_mps <= 0) {
    gust_.setZero();
    return;
  }
  // Exact discretisation of dg = -g/tau dt + sigma sqrt(2/tau) dW.
  double a = std::exp(-dt_s / p_.gust_tau_s);
  double b = p_.gust_sigma_mps * std::sqrt(1 - a * a);
  for (int i = 0; i < 3; ++i) gust_[i] = a * gust_[i] + b * rng_.normal() * (i == 2 ? 0.3 : 1.0);
}

void Battery::step(double thrust_N, double hover_thrust_N, bool motors_on, double dt_s) {
  double ratio = hover_thrust_N > 0 ? std::max(0.0, thrust_N / hover_thrust_N) : 0;
  power_W_ = p_.avionics_W + (motors_on ? p_.hover_power_W * std::pow(ratio, 1.5) : 0.0);
  charge_pct_ = std::max(0.0, charge_pct_ - 100.0 * power_W_ * dt_s / (p_.capacity_Wh * 3600.0));
}

bool PanTiltUnit::command(double pan_deg, double tilt_deg) {
  pan_target_ = std::clamp(pan_deg, p_.pan_min_deg, p_.pan_max_deg);
  tilt_target_ = std::clamp(tilt_deg, p_.tilt_min_deg, p_.tilt_max_deg);
  return pan_target_ == pan_deg && tilt_target_ == tilt_deg;
}

void PanTiltUnit::step(double dt_s) {
  auto move = [dt_s](double& x, double target, double rate) {
    double d = std::clamp(target - x, -rate * dt_s, rate * dt_s);
    x = std::abs(target - x) <= rate * dt_s ? target : x + d;
  };
  move(pan_, pan_target_, p_.pan_rate_dps);
  move(tilt_, tilt_target_, p_.tilt_rate_dps);
}

RigidBody::RigidBody(const VehicleParams& p)
    : p_(p), wind_(p.wind, p.seed), battery_(p.battery), ptu_(p.ptu) {}

void RigidBody::reset(const RigidBodyState& s) {
  s_ = s;
  thrust_ = s.on_ground ? 0 : hover_thrust_N();
  torque_.setZero();
}

void RigidBody::step(const ActuatorCommand& cmd, double dt_s) {
  const double h = 1.0 / p_.sim_rate_hz;
  int n = std::max(1, static_cast<int>(std::ceil(dt_s / h - 1e-9)));
  for (int i = 0; i < n; ++i) substep(cmd, dt_s / n);
  battery_.step(thrust_, hover_thrust_N(), thrust_ > 0.05 * hover_thrust_N(), dt_s);
  ptu_.step(dt_s);
}

void RigidBody::substep(const ActuatorCommand& cmd, double dt) {
  const auto& a = p_.airframe;
  wind_.step(dt);
  // Actuator lags (exact first-order discretisation).
  double kt = 1 - std::exp(-dt / a.thrust_time_constant_s);
  double kq = 1 - std::exp(-dt / a.torque_time_constant_s);
  double t_cmd = std::clamp(cmd.thrust_N, 0.0, a.max_thrust_N);
  if (battery_.percent() <= 0) t_cmd = 0;  // flat battery: the rotor stops
  thrust_ += kt * (t_cmd - thrust_);
  Eigen::Vector3d q_cmd = cmd.torque_Nm.cwiseMax(-a.max_torque_Nm).cwiseMin(a.max_torque_Nm);
  torque_ += kq * (q_cmd - torque_);

  const Eigen::Matrix3d R = s_.att.toRotationMatrix();
  const Eigen::Vector3d g(0, 0, kGravity_mps2);
  Eigen::Vector3d thrust_ned = R * Eigen::Vector3d(0, 0, -thrust_);
  Eigen::Vector3d v_air = s_.vel_ned_mps - wind_.velocity_ned_mps();
  Eigen::Vector3d drag(-a.drag_h_Ns_per_m * v_air.x(), -a.drag_h_Ns_per_m * v_air.y(),
                       -a.drag_v_Ns_per_m * v_air.z());
  double vh = v_air.head<2>().norm();
  drag.head<2>() -= a.drag_quad_h_Ns2_per_m2 * vh * v_air.head<2>();

  if (s_.on_ground) {
    // Resting on the skids: lift-off once thrust exceeds the weight, otherwise held level and still.
    if (-thrust_ned.z() <= a.mass_kg * kGravity_mps2) {
      s_.vel_ned_mps.setZero();
      s_.accel_ned_mps2.setZero();
      s_.rate_body_radps.setZero();
      s_.pos_ned_m.z() = 0;
      Eigen::Vector3d fwd = R.col(0);
      double yaw = std::atan2(fwd.y(), fwd.x());
      // Yaw torque may still turn a landed vehicle a little: ignore it, skids hold.
      s_.att = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
      return;
    }
    s_.on_ground = false;
  }

  Eigen::Vector3d acc = g + (thrust_ned + drag) / a.mass_kg;
  s_.accel_ned_mps2 = acc;
  s_.vel_ned_mps += acc * dt;
  s_.pos_ned_m += s_.vel_ned_mps * dt;

  // Euler's equations in body axes.
  const Eigen::Vector3d I = a.inertia_kgm2;
  Eigen::Vector3d w = s_.rate_body_radps;
  Eigen::Vector3d Iw = I.cwiseProduct(w);
  Eigen::Vector3d wdot = (torque_ - a.rot_damping_Nms.cwiseProduct(w) - w.cross(Iw)).cwiseQuotient(I);
  w += wdot * dt;
  s_.rate_body_radps = w;
  double angle = w.norm() * dt;
  if (angle > 0) s_.att = (s_.att * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized()))).normalized();

  if (s_.pos_ned_m.z() >= 0 && s_.vel_ned_mps.z() >= 0) {  // touchdown
    s_.last_touchdown_speed_mps = s_.vel_ned_mps.norm();
    s_.pos_ned_m.z() = 0;
    s_.vel_ned_mps.setZero();
    s_.rate_body_radps.setZero();
    s_.on_ground = true;
  }
}

}  // namespace kestrel::kernel::sim
