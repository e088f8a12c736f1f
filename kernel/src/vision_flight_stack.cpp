// The vision-aided EKF and the flight controller over an airframe (see vision_flight_stack.hpp).
#include "kestrel/kernel/vision_flight_stack.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::kernel {

VisionFlightStack::VisionFlightStack(Airframe& airframe, PoseFixSource& source, const FlightControllerParams& controller,
                                     const EskfParams& eskf, const std::optional<PoseFix>& start)
    : airframe_(airframe), source_(source), eskf_(eskf), ctl_(controller) {
  readings_.imu.reserve(64);
  if (start) eskf_.reset(start->pos_m, start->att);
  refresh();
}

const VehicleState& VisionFlightStack::true_state() const {
  const VehicleState* truth = airframe_.truth();
  return truth ? *truth : est_;
}

void VisionFlightStack::advance(double dt_s) {
  // Not placed yet: hold the rotor at idle on the ground (a zero set-point on the ground idles it).
  const Setpoint sp = eskf_.initialised() ? sp_ : Setpoint{};
  const ActuatorCommand cmd = ctl_.update(sp, eskf_.estimate(), est_.on_ground, dt_s);
  const int n = std::max(1, static_cast<int>(std::lround(dt_s / airframe_.sensor_period_s())));
  for (int i = 0; i < n; ++i) {
    airframe_.step(cmd, dt_s / n, readings_);
    t_ += dt_s / n;
    for (const auto& m : readings_.imu) eskf_.predict(m);
    fixes_.clear();
    source_.poll(t_, eskf_.initialised() ? &eskf_.estimate() : nullptr, fixes_);
    for (const auto& f : fixes_) {
      if (!eskf_.initialised()) eskf_.reset(f.pos_m, f.att);
      if (eskf_.update_pose(f)) last_fix_t_ = t_;
    }
    if (readings_.skids_loaded) eskf_.update_zero_velocity();
  }
  refresh();
}

void VisionFlightStack::refresh() {
  const auto& x = eskf_.estimate();
  est_ = vehicle_state(x.pos_ned_m, x.vel_ned_mps, x.att, readings_.contact);
}

}  // namespace kestrel::kernel
