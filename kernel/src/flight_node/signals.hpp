// The flight node's signals (flight_node.hpp lists them), in one table: the chart's bindings, the
// execution monitor's signal names and the values it reads every tick all come from it, so they cannot
// disagree. Refreshed once per tick from the vehicle's state and status and the failsafe monitor.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "kestrel/kernel/failsafe/failsafe.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::hcsm {
class HostBindings;
}

namespace kestrel::kernel::detail {

class NodeSignals {
 public:
  /// `parameters` become the signals mission.<name>; the map must outlive this table.
  explicit NodeSignals(std::map<std::string, double>& parameters);
  NodeSignals(const NodeSignals&) = delete;
  NodeSignals& operator=(const NodeSignals&) = delete;

  void refresh(const VehicleState& s, const VehicleStatus& status, const FailsafeMonitor& failsafes);
  /// Binds every signal the chart sees (all but state.climb_mps).
  void bind(hcsm::HostBindings& b) const;
  /// Every signal's name, in table order (the execution monitor's first columns).
  std::vector<std::string> names() const;
  /// Every signal's value, in table order, written to out[0..size()).
  void values(double* out) const;
  std::size_t size() const { return table_.size(); }

  double alt_m = 0, speed_mps = 0, climb_mps = 0, dist_home_m = 0, battery_pct = 100;
  bool on_ground = true, gps_ok = true, ground_up = false, node_up = true, fence_inside = true;

 private:
  struct Signal {
    std::string name;
    const double* number = nullptr;  // one of the two
    const bool* flag = nullptr;
    bool chart = true;               // bound for the chart (monitors see every signal)
  };
  std::vector<Signal> table_;
};

}  // namespace kestrel::kernel::detail
