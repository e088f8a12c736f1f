// The EKF and the flight controller over an airframe (see flight_stack.hpp).
#include "kestrel/kernel/flight_stack.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::kernel {

FlightStack::FlightStack(Airframe& airframe, const FlightStackParams& p)
    : airframe_(airframe), ekf_(p.ekf, p.field_ned), ctl_(p.controller) {
  readings_.imu.reserve(64);
  refresh();
}

const VehicleState& FlightStack::true_state() const {
  const VehicleState* truth = airframe_.truth();
  return truth ? *truth : est_;
}

VehicleStatus FlightStack::status() const {
  VehicleStatus s = airframe_.status();
  s.gps_age_s = gps_age_s();
  return s;
}

void FlightStack::advance(double dt_s) {
  const ActuatorCommand cmd = ctl_.update(sp_, ekf_.estimate(), est_.on_ground, dt_s);
  const int n = std::max(1, static_cast<int>(std::lround(dt_s / airframe_.sensor_period_s())));
  for (int i = 0; i < n; ++i) {
    airframe_.step(cmd, dt_s / n, readings_);
    t_ += dt_s / n;
    for (const auto& m : readings_.imu) ekf_.predict(m);
    if (readings_.gps) ekf_.update_gps(*readings_.gps);
    if (readings_.baro) ekf_.update_baro(*readings_.baro);
    if (readings_.mag) ekf_.update_mag(*readings_.mag);
    if (readings_.skids_loaded) ekf_.update_ground_contact();
  }
  refresh();
}

void FlightStack::refresh() {
  const auto& x = ekf_.estimate();
  est_ = vehicle_state(x.pos_ned_m, x.vel_ned_mps, x.att, readings_.contact);  // contact: the skid switch
  if (est_.on_ground) est_.pos_ned_m.z() = std::max(est_.pos_ned_m.z(), -0.05);
}

}  // namespace kestrel::kernel
