// Simulated sensors on the rigid body: IMU (specific force and body rates with white noise and
// random-walk biases, at imu_rate_hz >= 100), GPS (NED position with white noise plus a slowly
// wandering error, velocity, at gps_rate_hz, with outages on request), barometer (height above home
// with bias and noise), magnetometer (unit Earth field in body axes with noise), and a skid contact
// switch. All noise comes from one seeded Rng, so a run is reproducible.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "kestrel/kernel/io/sensor_samples.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/rng.hpp"

namespace kestrel::kernel::sim {

// The samples are the flight stack's neutral types (io/sensor_samples.hpp).
using kernel::BaroSample;
using kernel::GpsFix;
using kernel::ImuSample;
using kernel::MagSample;
using kernel::SensorReadings;

/// The Earth field direction in NED for a declination and inclination.
Eigen::Vector3d earth_field_ned(double declination_deg, double inclination_deg);

class SensorSuite {
 public:
  SensorSuite(const SensorParams& p, uint64_t seed);
  /// Samples every sensor whose period elapsed up to `t_s` from the body's current state.
  /// Call after each RigidBody::step (at least as often as the IMU rate).
  void sample(const RigidBody& body, double t_s, SensorReadings& out);
  void set_gps_available(bool on) { gps_on_ = on; }
  bool gps_available() const { return gps_on_; }
  const SensorParams& params() const { return p_; }
  Eigen::Vector3d field_ned() const { return field_ned_; }

 private:
  SensorParams p_;
  Rng rng_;
  Eigen::Vector3d accel_bias_, gyro_bias_, gps_err_ = Eigen::Vector3d::Zero();
  double baro_bias_;
  Eigen::Vector3d field_ned_;
  double next_imu_ = 0, next_gps_ = 0, next_baro_ = 0, next_mag_ = 0, last_t_ = 0;
  bool gps_on_ = true;
};

}  // namespace kestrel::kernel::sim
