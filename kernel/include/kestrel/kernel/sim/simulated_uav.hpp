// A simulated UAV flown by Kestrel's own flight stack: the simulator's airframe (rigid body, sensors,
// battery, pan-tilt unit) under the EKF and the flight controller. `vehicle()` is what a flight node is
// handed; `airframe()` is the simulator's side, for scenarios (wind, battery, GPS outages) and for the
// truth. Several can fly in one simulation, each with its own home and name.
#pragma once

#include <string>
#include <utility>

#include "kestrel/kernel/flight_stack.hpp"
#include "kestrel/kernel/sim/simulated_vehicle.hpp"

namespace kestrel::kernel::sim {

class SimulatedUav {
 public:
  explicit SimulatedUav(const VehicleParams& p, gis::LatLonAlt home = {}, std::string name = "uav",
                        const EkfParams& ekf = {})
      : airframe_(p, home, std::move(name)), stack_(airframe_, flight_stack_params(p, ekf)) {}
  SimulatedUav(const SimulatedUav&) = delete;
  SimulatedUav& operator=(const SimulatedUav&) = delete;

  Vehicle& vehicle() { return stack_; }
  const Vehicle& vehicle() const { return stack_; }
  FlightStack& flight_stack() { return stack_; }
  SimulatedVehicle& airframe() { return airframe_; }
  const SimulatedVehicle& airframe() const { return airframe_; }

 private:
  SimulatedVehicle airframe_;
  FlightStack stack_;
};

}  // namespace kestrel::kernel::sim
