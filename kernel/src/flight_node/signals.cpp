// The flight node's signal table (see signals.hpp).
#include "signals.hpp"

#include "kestrel/hcsm/bindings.hpp"

namespace kestrel::kernel::detail {

NodeSignals::NodeSignals(std::map<std::string, double>& parameters) {
  table_ = {{"state.alt_m", &alt_m, nullptr},
            {"state.speed_mps", &speed_mps, nullptr},
            {"state.climb_mps", &climb_mps, nullptr, false},
            {"state.dist_home_m", &dist_home_m, nullptr},
            {"state.on_ground", nullptr, &on_ground},
            {"battery.pct", &battery_pct, nullptr},
            {"gps.ok", nullptr, &gps_ok},
            {"link.ground_up", nullptr, &ground_up},
            {"link.node_up", nullptr, &node_up},
            {"fence.inside", nullptr, &fence_inside}};
  for (auto& [name, value] : parameters) table_.push_back({"mission." + name, &value, nullptr});
}

void NodeSignals::refresh(const VehicleState& s, const VehicleStatus& status, const FailsafeMonitor& failsafes) {
  alt_m = s.alt_m();
  speed_mps = s.vel_ned_mps.norm();
  climb_mps = -s.vel_ned_mps.z();
  dist_home_m = s.pos_ned_m.head<2>().norm();
  on_ground = s.on_ground;
  if (status.battery_pct) battery_pct = *status.battery_pct;
  gps_ok = failsafes.gps_ok();
  fence_inside = failsafes.fence_inside();
}

void NodeSignals::bind(hcsm::HostBindings& b) const {
  for (const auto& s : table_) {
    if (!s.chart) continue;
    if (s.number) b.signal(s.name, s.number);
    else b.signal(s.name, s.flag);
  }
}

std::vector<std::string> NodeSignals::names() const {
  std::vector<std::string> out;
  for (const auto& s : table_) out.push_back(s.name);
  return out;
}

void NodeSignals::values(double* out) const {
  for (const auto& s : table_) *out++ = s.number ? *s.number : (*s.flag ? 1.0 : 0.0);
}

}  // namespace kestrel::kernel::detail
