// The simulated vehicle: a 6-DoF rigid body (position, velocity, attitude quaternion, body rates) in
// the local NED frame around home, driven by a collective thrust along body -z and body torques, both
// through first-order actuator lags; translational drag on the air-relative velocity with wind and
// seeded gusts (first-order Gauss-Markov per axis); rotational damping; ground contact at home height
// (the vehicle rests level until thrust exceeds its weight); a battery drained by rotor power; a
// pan-tilt unit with rate limits. Deterministic: the same parameters, seed and inputs give the same
// trajectory bit for bit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/io/commands.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"
#include "kestrel/kernel/sim/rng.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

namespace kestrel::kernel::sim {

using kernel::ActuatorCommand;  // io/commands.hpp: what the rigid body is driven by
using kernel::kGravity_mps2;

struct RigidBodyState {
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond att = Eigen::Quaterniond::Identity();  ///< body to NED
  Eigen::Vector3d rate_body_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_ned_mps2 = Eigen::Vector3d::Zero(); ///< last kinematic acceleration
  bool on_ground = true;
  double last_touchdown_speed_mps = 0;
};

class Wind {
 public:
  Wind(WindParams p, uint64_t seed) : p_(p), rng_(seed ^ 0x57494e44ULL) {}
  void set(const WindParams& p) { p_ = p; }
  const WindParams& params() const { return p_; }
  void step(double dt_s);
  Eigen::Vector3d velocity_ned_mps() const { return p_.mean_ned_mps + gust_; }

 private:
  WindParams p_;
  Rng rng_;
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
};

class Battery {
 public:
  explicit Battery(BatteryParams p) : p_(p), charge_pct_(p.initial_pct) {}
  /// Drains for `dt_s` at the power drawn by `thrust_N` (hover power scaled by (T/T_hover)^1.5).
  void step(double thrust_N, double hover_thrust_N, bool motors_on, double dt_s);
  double percent() const { return charge_pct_; }
  void set_percent(double pct) { charge_pct_ = pct; }
  double power_W() const { return power_W_; }
  const BatteryParams& params() const { return p_; }

 private:
  BatteryParams p_;
  double charge_pct_;
  double power_W_ = 0;
};

class PanTiltUnit {
 public:
  explicit PanTiltUnit(PtuParams p) : p_(p) {}
  /// Sets the target (clamped to the limits); returns false when it had to clamp.
  bool command(double pan_deg, double tilt_deg);
  void step(double dt_s);
  double pan_deg() const { return pan_; }
  double tilt_deg() const { return tilt_; }
  bool at_target() const { return pan_ == pan_target_ && tilt_ == tilt_target_; }
  const PtuParams& params() const { return p_; }

 private:
  PtuParams p_;
  double pan_ = 0, tilt_ = 0, pan_target_ = 0, tilt_target_ = 0;
};

class RigidBody {
 public:
  explicit RigidBody(const VehicleParams& p);
  /// Advances by `dt_s` (internally in steps of at most 1/sim_rate_hz) under a held command.
  void step(const ActuatorCommand& cmd, double dt_s);
  const RigidBodyState& state() const { return s_; }
  /// Places the vehicle (e.g. to start a scenario airborne); clears the actuator lags to hover.
  void reset(const RigidBodyState& s);
  double thrust_N() const { return thrust_; }
  double hover_thrust_N() const { return p_.airframe.mass_kg * kGravity_mps2; }
  Wind& wind() { return wind_; }
  const Wind& wind() const { return wind_; }
  Battery& battery() { return battery_; }
  const Battery& battery() const { return battery_; }
  PanTiltUnit& ptu() { return ptu_; }
  const PanTiltUnit& ptu() const { return ptu_; }
  const VehicleParams& params() const { return p_; }

 private:
  void substep(const ActuatorCommand& cmd, double dt_s);
  VehicleParams p_;
  RigidBodyState s_;
  double thrust_ = 0;
  Eigen::Vector3d torque_ = Eigen::Vector3d::Zero();
  Wind wind_;
  Battery battery_;
  PanTiltUnit ptu_;
};

}  // namespace kestrel::kernel::sim
