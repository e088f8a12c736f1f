// A plan's fences for the flight node (see failsafe.hpp).
#include "kestrel/tasks/failsafe.hpp"

#include <stdexcept>

namespace kestrel::tasks {

kernel::Geofence geofence_of(const PlanFlight& f, const std::string& source) {
  if (f.fence.empty()) return {};
  std::vector<kernel::GeofenceZone> zones;
  for (const auto& z : f.fence) {
    kernel::GeofenceZone k;
    k.inclusion = z.inclusion;
    for (const auto& p : z.polygon_en) k.polygon_ne_m.emplace_back(p.y(), p.x());
    k.center_ne_m = {z.center_en.y(), z.center_en.x()};
    k.radius_m = z.radius_m;
    zones.push_back(std::move(k));
  }
  try {
    return kernel::Geofence(std::move(zones), 1e9);
  } catch (const std::invalid_argument& e) {
    throw PlanError(source, std::string("geoFence: ") + e.what());
  }
}

}  // namespace kestrel::tasks
