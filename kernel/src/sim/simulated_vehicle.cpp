// The simulated airframe: body, sensors, battery, pan-tilt unit (see simulated_vehicle.hpp).
#include "kestrel/kernel/sim/simulated_vehicle.hpp"

#include <utility>

namespace kestrel::kernel::sim {

SimulatedVehicle::SimulatedVehicle(const VehicleParams& p, gis::LatLonAlt home, std::string name)
    : params_(p), home_(home), name_(std::move(name)), body_(p), sensors_(p.sensors, p.seed) {
  refresh();
}

void SimulatedVehicle::step(const ActuatorCommand& cmd, double dt_s, SensorReadings& out) {
  body_.step(cmd, dt_s);
  t_ += dt_s;
  sensors_.sample(body_, t_, out);
  refresh();
}

VehicleStatus SimulatedVehicle::status() const {
  VehicleStatus s;
  s.battery_pct = body_.battery().percent();
  s.battery_low_pct = params_.battery.low_pct;
  s.battery_critical_pct = params_.battery.critical_pct;
  const auto& ptu = body_.ptu();
  const auto& lim = ptu.params();
  s.gimbal = GimbalState{ptu.pan_deg(), ptu.tilt_deg(), ptu.at_target(),
                         {lim.pan_min_deg, lim.pan_max_deg, lim.tilt_min_deg, lim.tilt_max_deg}};
  return s;
}

void SimulatedVehicle::refresh() {
  const auto& s = body_.state();
  truth_ = vehicle_state(s.pos_ned_m, s.vel_ned_mps, s.att, s.on_ground);
}

}  // namespace kestrel::kernel::sim
