// Traffic scenes: roads and FCD vehicles as Scene content (traffic_scene.hpp).
#include "kestrel/vision/traffic_scene.hpp"

#include <cmath>
#include <functional>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::vision {

Scene traffic_scene(const gis::RoadNetwork& roads, const gis::LatLonAlt& centre, double half_extent_m, std::uint64_t seed,
                    double ground_res_m) {
  Scene s;
  s.origin = centre;
  s.seed = seed;
  s.half_extent_m = half_extent_m;
  s.ground_res_m = ground_res_m;
  s.add_roads(roads);
  return s;
}

cv::Vec3b vehicle_colour(const std::string& id) {
  static const cv::Vec3b kPalette[] = {{40, 40, 200},  {200, 60, 30},  {30, 200, 230}, {240, 240, 240}, {30, 150, 30},
                                       {160, 40, 160}, {20, 110, 230}, {200, 200, 40}, {25, 25, 25},    {120, 40, 220}};
  // FNV-1a: the same colour on every platform and run.
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : id) h = (h ^ c) * 1099511628211ULL;
  return kPalette[h % (sizeof kPalette / sizeof kPalette[0])];
}

std::vector<SceneObject> vehicle_objects(const std::vector<VehicleState>& vehicles, const Scene& scene, double engine_c) {
  const gis::LocalFrame frame(scene.origin);
  std::vector<SceneObject> out;
  out.reserve(vehicles.size());
  for (const auto& v : vehicles) {
    const gis::Enu e = frame.to_enu({v.lat_deg, v.lon_deg, scene.origin.alt_m});
    if (std::abs(e.e_m) > scene.half_extent_m || std::abs(e.n_m) > scene.half_extent_m) continue;
    SceneObject o;
    o.kind = ObjectKind::Car;
    o.e_m = e.e_m;
    o.n_m = e.n_m;
    o.heading_deg = v.heading_deg;
    o.temperature_c = engine_c;
    o.colour_bgr = vehicle_colour(v.id);
    out.push_back(o);
  }
  return out;
}

}  // namespace kestrel::vision
