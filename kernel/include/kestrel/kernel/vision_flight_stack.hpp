// Kestrel's flight software for flight without GPS: the vision-aided error-state EKF (estimation/
// eskf.hpp) fusing an airframe's IMU with the pose fixes of a camera looking at a marker map, and the
// flight controller, over an `Airframe`; like `FlightStack` (flight_stack.hpp) it is the `Vehicle` a
// flight node is handed, but it flies in the marker map's frame and never reads GPS, barometer or
// magnetometer. The fixes come from a `PoseFixSource` (on a real vehicle: the camera and the marker
// navigator of estimation/marker_nav.hpp; in the simulator: sim/marker_camera.hpp).
//
// advance(dt): the controller runs on the estimate; the airframe is stepped in sensor periods, the
// filter predicts on each IMU sample and takes the pose fixes the source delivered for that period.
// Without a start pose the filter is not initialised until the first fix: the vehicle reports its
// state at the origin and the controller idles on the ground; the first fix places it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "kestrel/kernel/airframe.hpp"
#include "kestrel/kernel/control/flight_controller.hpp"
#include "kestrel/kernel/estimation/eskf.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel {

class PoseFixSource {
 public:
  virtual ~PoseFixSource() = default;
  /// Called after each airframe step at time `t_s`: appends the fixes measured since the last call.
  /// `predicted` is the filter's estimate (null before it is placed), to resolve pose ambiguities.
  virtual void poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) = 0;
};

class VisionFlightStack final : public Vehicle {
 public:
  /// `airframe` and `source` must outlive the stack. With `start` (the known take-off pose, e.g. a
  /// spot marked on the floor) the filter is placed there at once, with the initial deviations of `eskf`;
  /// without, it waits for the first fix (and the vehicle idles until then).
  VisionFlightStack(Airframe& airframe, PoseFixSource& source, const FlightControllerParams& controller,
                    const EskfParams& eskf = {}, const std::optional<PoseFix>& start = std::nullopt);
  const std::string& name() const override { return airframe_.name(); }
  gis::LatLonAlt home() const override { return airframe_.home(); }
  double max_speed_mps() const override { return ctl_.params().max_horiz_speed_mps; }
  const VehicleState& state() const override { return est_; }
  const VehicleState& true_state() const override;
  VehicleStatus status() const override { return airframe_.status(); }
  void send(const Setpoint& sp) override { sp_ = sp; }
  void advance(double dt_s) override;
  bool point_gimbal(double pan_deg, double tilt_deg) override { return airframe_.point_gimbal(pan_deg, tilt_deg); }

  const Eskf& filter() const { return eskf_; }
  double t_s() const { return t_; }
  /// Seconds since the last accepted pose fix (since the start before the first).
  double fix_age_s() const { return t_ - last_fix_t_; }

 private:
  void refresh();
  Airframe& airframe_;
  PoseFixSource& source_;
  Eskf eskf_;
  FlightController ctl_;
  Setpoint sp_;
  SensorReadings readings_;
  std::vector<PoseFix> fixes_;
  VehicleState est_;
  double t_ = 0, last_fix_t_ = 0;
};

}  // namespace kestrel::kernel
