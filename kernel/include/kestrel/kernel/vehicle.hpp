// What a flight node needs from a vehicle, whatever flies it: the vehicle's name and home (the origin
// of its local NED frame), its speed envelope, the state it believes it is in, its status (battery,
// GPS, pan-tilt unit), and a way to send it velocity set-points and point its camera. This is the level
// an autopilot behind MAVLink works at (set-points in, telemetry out), so a MAVLink backend implements
// it directly; so does the point-mass model (sim/point_mass.hpp). A simulated or real airframe that
// Kestrel flies itself implements the lower-level `Airframe` (airframe.hpp) instead, and
// `FlightStack` (flight_stack.hpp: the EKF and the flight controller) turns it into a Vehicle.
//
// Time: `advance(dt_s)` is called once per control period after the set-point was sent. A simulated
// vehicle integrates dt_s seconds under the last set-point there; a connected one takes in the telemetry
// that has arrived. Nothing here reads a clock.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/io/commands.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"

namespace kestrel::kernel {

/// Travel limits of a pan-tilt unit (degrees; tilt negative looks down).
struct GimbalLimits {
  double pan_min_deg = -180, pan_max_deg = 180;
  double tilt_min_deg = -90, tilt_max_deg = 30;
};

struct GimbalState {
  double pan_deg = 0, tilt_deg = 0;
  bool at_target = true;
  GimbalLimits limits;
};

/// What a vehicle reports besides its state; every part is absent when the vehicle has no such thing.
struct VehicleStatus {
  std::optional<double> battery_pct;               ///< charge left
  double battery_low_pct = 25, battery_critical_pct = 10;  ///< the vehicle's own thresholds
  std::optional<double> gps_age_s;                 ///< seconds since the last accepted GPS fix
  std::optional<GimbalState> gimbal;               ///< the pan-tilt unit
};

class Vehicle {
 public:
  virtual ~Vehicle() = default;
  /// A name unique among the vehicles of one run ("uav1").
  virtual const std::string& name() const = 0;
  /// The origin of the vehicle's local NED frame (the take-off point, on the ground).
  virtual gis::LatLonAlt home() const = 0;
  /// The fastest horizontal speed a command may ask for.
  virtual double max_speed_mps() const = 0;
  /// What the vehicle believes (its estimate): what the control laws fly on and telemetry reports.
  virtual const VehicleState& state() const = 0;
  /// Where a simulated vehicle really is; the estimate for a real one.
  virtual const VehicleState& true_state() const { return state(); }
  virtual VehicleStatus status() const = 0;
  /// The set-point to fly until the next one.
  virtual void send(const Setpoint& sp) = 0;
  /// One control period (see the file comment).
  virtual void advance(double dt_s) = 0;
  /// Events the vehicle raised itself since the last call — an autopilot's own failsafe taking over
  /// ("autopilot.failsafe"), its link lost ("autopilot.link_lost") — which the flight node delivers to
  /// its chart. None for a vehicle Kestrel flies itself.
  virtual std::vector<std::string> take_events() { return {}; }
  /// Points the pan-tilt unit (clamped to its limits); false when clamped or when there is none.
  virtual bool point_gimbal(double pan_deg, double tilt_deg) {
    (void)pan_deg, (void)tilt_deg;
    return false;
  }
};

}  // namespace kestrel::kernel
