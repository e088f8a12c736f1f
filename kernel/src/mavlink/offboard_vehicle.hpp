// The vehicle as the flight node sees it on the MAVLink vehicle side: the simulated UAV, except that
// while a ground station or companion flies it in guided mode (SET_POSITION_TARGET_*), the
// set-point it is sent is the station's rather than the chart's control law's (as PX4's offboard
// mode overrides its navigator). Internal to the kernel.
#pragma once

#include <optional>

#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel::mavlink_io {

class OffboardVehicle final : public Vehicle {
 public:
  explicit OffboardVehicle(Vehicle& inner) : v_(inner) {}
  const std::string& name() const override { return v_.name(); }
  gis::LatLonAlt home() const override { return v_.home(); }
  double max_speed_mps() const override { return v_.max_speed_mps(); }
  const VehicleState& state() const override { return v_.state(); }
  const VehicleState& true_state() const override { return v_.true_state(); }
  VehicleStatus status() const override { return v_.status(); }
  void send(const Setpoint& sp) override { v_.send(override_ ? *override_ : sp); }
  void advance(double dt_s) override { v_.advance(dt_s); }
  bool point_gimbal(double pan_deg, double tilt_deg) override { return v_.point_gimbal(pan_deg, tilt_deg); }
  std::vector<std::string> take_events() override { return v_.take_events(); }
  /// The set-point to fly instead of the node's (none: the node's).
  void set_override(std::optional<Setpoint> sp) { override_ = sp; }
  bool overridden() const { return override_.has_value(); }

 private:
  Vehicle& v_;
  std::optional<Setpoint> override_;
};

}  // namespace kestrel::kernel::mavlink_io
