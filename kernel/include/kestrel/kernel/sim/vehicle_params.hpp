// Parameters of a simulated vehicle: airframe (mass, inertia, thrust and torque authority, drag),
// flight-controller tuning, battery, sensors, pan-tilt unit and the default wind. They are read from a
// JSON file (examples/vehicles/rmax.json, examples/vehicles/quadrotor.json); the built-in defaults
// describe an RMAX-class helicopter. Every field is optional in the file; unknown keys and values out
// of range are errors naming the file, the line and what was expected.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "kestrel/kernel/flight_stack.hpp"

namespace kestrel::kernel::sim {

struct AirframeParams {
  double mass_kg = 94.0;
  Eigen::Vector3d inertia_kgm2{10.0, 30.0, 35.0};
  double max_thrust_N = 1800.0;              ///< rotor thrust authority (about 2 g for the RMAX)
  double thrust_time_constant_s = 0.12;     ///< first-order lag of the collective
  Eigen::Vector3d max_torque_Nm{220.0, 450.0, 250.0};
  double torque_time_constant_s = 0.06;
  double drag_h_Ns_per_m = 6.0;             ///< linear drag on air-relative velocity, horizontal
  double drag_v_Ns_per_m = 12.0;
  double drag_quad_h_Ns2_per_m2 = 1.2;      ///< quadratic drag, horizontal
  Eigen::Vector3d rot_damping_Nms{20.0, 40.0, 30.0};
  double max_tilt_deg = 25.0;
  double max_horiz_speed_mps = 15.0;
  double max_climb_mps = 3.0;
  double max_descent_mps = 2.0;
  double max_yaw_rate_dps = 45.0;
};

/// The flight controller's gains are the flight stack's type; a vehicle file carries them ("controller").
using ControllerParams = kernel::FlightControllerGains;

struct BatteryParams {
  double capacity_Wh = 9000.0;   ///< about an hour at hover, like the RMAX's fuel
  double hover_power_W = 9000.0;   ///< power drawn at hover thrust
  double avionics_W = 200.0;
  double low_pct = 25.0;           ///< failsafe: return home below this
  double critical_pct = 10.0;      ///< failsafe: land below this
  double initial_pct = 100.0;
};

struct SensorParams {
  double imu_rate_hz = 200.0;
  double accel_noise_mps2 = 0.05;
  double gyro_noise_radps = 0.002;
  double accel_bias_mps2 = 0.05;     ///< initial bias magnitude per axis (seeded)
  double gyro_bias_radps = 0.002;
  double accel_bias_walk = 0.0005;   ///< bias random walk per sqrt(s)
  double gyro_bias_walk = 0.00005;
  double gps_rate_hz = 5.0;
  double gps_noise_h_m = 0.05;       ///< white position noise (differential GPS class)
  double gps_noise_v_m = 0.10;
  double gps_bias_m = 0.05;          ///< slowly wandering position error (Gauss-Markov)
  double gps_bias_tau_s = 120.0;
  double gps_vel_noise_mps = 0.05;
  double baro_rate_hz = 25.0;
  double baro_noise_m = 0.15;
  double baro_bias_m = 0.3;
  double mag_rate_hz = 25.0;
  double mag_noise = 0.01;           ///< on the unit field vector
  double mag_declination_deg = 5.0;
  double mag_inclination_deg = 70.0;
};

struct PtuParams {
  double pan_rate_dps = 60.0;
  double tilt_rate_dps = 60.0;
  double pan_min_deg = -180, pan_max_deg = 180;
  double tilt_min_deg = -90, tilt_max_deg = 30;
};

struct WindParams {
  Eigen::Vector3d mean_ned_mps = Eigen::Vector3d::Zero();
  double gust_sigma_mps = 0.0;  ///< standard deviation of each gust component
  double gust_tau_s = 3.0;      ///< correlation time of the gusts
};

struct VehicleParams {
  std::string name = "rmax";
  AirframeParams airframe;
  ControllerParams controller;
  BatteryParams battery;
  SensorParams sensors;
  PtuParams ptu;
  WindParams wind;
  double sim_rate_hz = 400.0;   ///< integration rate of the rigid body
  uint64_t seed = 1;            ///< noise and gusts
};

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Built-in defaults for an RMAX-class helicopter (94 kg) and a small quadrotor (1.5 kg).
VehicleParams rmax_params();
VehicleParams quadrotor_params();

/// Reads a vehicle file. The file may start from a preset with "base": "rmax"|"quadrotor" and
/// override fields. Throws ConfigError "file:line: message".
VehicleParams load_vehicle_params(const std::filesystem::path& file);
VehicleParams parse_vehicle_params(std::string_view json_text, const std::string& source_name);

/// What Kestrel's flight stack needs to fly this vehicle: the controller's limits and gains from the
/// airframe and "controller" sections, the magnetic field at home from the sensor section.
kernel::FlightStackParams flight_stack_params(const VehicleParams& p, const kernel::EkfParams& ekf = {});

}  // namespace kestrel::kernel::sim
