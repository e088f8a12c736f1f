// Fault injection for simulated runs: a schedule of faults in simulated time — the battery's charge
// set (a failing cell, a battery that was not full), the GPS receiver off for a while, the ground
// link (the operator's station) down for a while. `apply` is called once per control period; it acts
// on the simulated airframe and says whether the simulated ground link is up, which the host hands to
// its flight node (FlightNode::set_ground_link). Faults are data, parsed from short specs
// (`parse_fault`) so a command line or a test can give them.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace kestrel::kernel::sim {

class SimulatedVehicle;

struct Fault {
  enum class Kind { kBatteryPct, kGpsOff, kLinkOff };
  Kind kind = Kind::kGpsOff;
  double at_s = 0;                                         ///< from when (simulated seconds)
  double until_s = std::numeric_limits<double>::infinity();  ///< to when (GPS and link faults)
  double value = 0;                                        ///< the charge set, percent (battery)
};

/// Reads one fault: `battery:PCT@T` (the charge becomes PCT percent at T s), `gps-off@T[-T2]` (no GPS
/// fix from T to T2 s, or to the end), `link-off@T[-T2]` (the ground link down). Throws
/// std::invalid_argument naming the spec and what was expected.
Fault parse_fault(const std::string& spec);
/// The spec parse_fault reads back as `f`.
std::string to_string(const Fault& f);

class FaultSchedule {
 public:
  FaultSchedule() = default;
  explicit FaultSchedule(std::vector<Fault> faults) : faults_(std::move(faults)), done_(faults_.size(), false) {}
  /// Applies the faults due at `t_s` (battery charges once, the GPS on or off) to `vehicle`; returns
  /// whether the ground link is up at `t_s`.
  bool apply(double t_s, SimulatedVehicle& vehicle);
  const std::vector<Fault>& faults() const { return faults_; }

 private:
  std::vector<Fault> faults_;
  std::vector<bool> done_;
};

}  // namespace kestrel::kernel::sim
