// An airframe that Kestrel flies itself, below the set-point level of `Vehicle` (vehicle.hpp): it
// takes actuator commands (rotor thrust, body torques) and gives raw sensor readings (IMU, GPS, baro,
// magnetometer, skid switch). The simulator's rigid body with its sensor suite implements it
// (sim/simulated_vehicle.hpp); `FlightStack` (flight_stack.hpp) runs the estimator and the flight
// controller over it and is the Vehicle a flight node is handed.
#pragma once

#include <optional>
#include <string>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/io/commands.hpp"
#include "kestrel/kernel/io/sensor_samples.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel {

class Airframe {
 public:
  virtual ~Airframe() = default;
  virtual const std::string& name() const = 0;
  virtual gis::LatLonAlt home() const = 0;
  /// The sensor cycle: the flight stack steps the airframe in periods of about this length (the IMU's).
  virtual double sensor_period_s() const = 0;
  /// Holds `cmd` for `dt_s` seconds (a simulated airframe integrates its dynamics) and fills `out` with
  /// the readings that fell due meanwhile.
  virtual void step(const ActuatorCommand& cmd, double dt_s, SensorReadings& out) = 0;
  /// Battery and pan-tilt unit (gps_age_s is the estimator's, left empty here).
  virtual VehicleStatus status() const = 0;
  virtual bool point_gimbal(double pan_deg, double tilt_deg) = 0;
  /// Where a simulated airframe really is; null for a real one.
  virtual const VehicleState* truth() const { return nullptr; }
};

}  // namespace kestrel::kernel
