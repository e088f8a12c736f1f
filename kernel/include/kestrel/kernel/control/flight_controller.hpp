// The inner loops under every control mode: a velocity set-point (with optional acceleration
// feed-forward) and a heading become rotor thrust and body torques. Velocity error goes through a
// PI law (the integral absorbs steady wind and drag) to a desired acceleration, which with gravity
// fixes the thrust vector; its direction and the heading give the desired attitude (tilt limited),
// tracked by an attitude P loop over a body-rate P loop with gyroscopic compensation. Works for
// single-rotor helicopters and multirotors alike at this level of abstraction.
#pragma once

#include "kestrel/kernel/control/flight_controller_params.hpp"
#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/io/commands.hpp"

namespace kestrel::kernel {

class FlightController {
 public:
  explicit FlightController(const FlightControllerParams& p) : p_(p) {}
  /// One control period. `on_ground` freezes the integrator and idles the rotor unless a climb is asked.
  ActuatorCommand update(const Setpoint& sp, const NavEstimate& x, bool on_ground, double dt_s);
  void reset_integrator() { integral_.setZero(); }
  const FlightControllerParams& params() const { return p_; }

 private:
  FlightControllerParams p_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
};

}  // namespace kestrel::kernel
