// Sensor samples as the estimator reads them: IMU (specific force and body rates), GPS fix (NED
// position and velocity around home), barometric height, magnetometer field direction, and the skid
// switch. These are the neutral types between whatever produces them (the simulator's sensor suite
// today, a real airframe's drivers later) and the flight stack (estimation/ekf.hpp): neither side
// sees the other.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

namespace kestrel::kernel {

struct ImuSample {
  double t_s = 0;
  Eigen::Vector3d specific_force_mps2 = Eigen::Vector3d::Zero();  ///< body axes
  Eigen::Vector3d rate_radps = Eigen::Vector3d::Zero();
};
struct GpsFix {
  double t_s = 0;
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();  ///< around home
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
};
struct BaroSample {
  double t_s = 0;
  double alt_m = 0;  ///< height above home
};
struct MagSample {
  double t_s = 0;
  Eigen::Vector3d field_body = Eigen::Vector3d::UnitX();  ///< unit vector
};

/// Readings that fell due during one sensor period; absent when the sensor did not sample.
struct SensorReadings {
  std::vector<ImuSample> imu;  ///< in time order
  std::optional<GpsFix> gps;
  std::optional<BaroSample> baro;
  std::optional<MagSample> mag;
  bool contact = true;        ///< skid switch: the skids touch the ground
  bool skids_loaded = true;   ///< the skids carry weight (contact and rotor thrust below 90 % of the weight)
};

}  // namespace kestrel::kernel
