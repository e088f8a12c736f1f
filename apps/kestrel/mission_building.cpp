// `kestrel mission run --building …`: a building inspection (docs/MISSIONS.md "Building inspection")
// — the building from an OSM file (--osm FILE, way id) or a GeoJSON polygon, the orbits that hold the
// camera on its facades layer by layer, and the mission configured to fly them.
#include "mission_building.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "kestrel/core/latlon.hpp"
#include "kestrel/tasks/inspection.hpp"

namespace kestrel::cli {

namespace {
constexpr double kDeg = std::numbers::pi / 180;

/// The building in `frame`: --osm FILE with a way id, or a GeoJSON file.
tasks::Structure load(const Args& args, const std::string& building, const gis::LocalFrame& frame) {
  if (auto osm = args.get("osm")) {
    std::size_t used = 0;
    long long id = 0;
    try {
      id = std::stoll(building, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != building.size() || id <= 0)
      throw UsageError("--building with --osm expects an OSM way id (a positive integer), got '" + building + "'");
    return tasks::load_building_osm(*osm, id, frame);
  }
  return tasks::load_building_geojson(building, frame);
}
}  // namespace

void configure_building(const Args& args, tasks::MissionConfig& cfg) {
  const std::string building = *args.get("building");
  const double distance = args.number("facade-distance", 15.0);
  if (distance < 3 || distance > 100) throw UsageError("--facade-distance must be between 3 and 100 m");
  cfg.camera.fov_across_deg = args.number("fov", cfg.camera.fov_across_deg);
  if (cfg.camera.fov_across_deg < 5 || cfg.camera.fov_across_deg > 150) throw UsageError("--fov must be in 5..150 degrees");
  cfg.camera.overlap = args.number("overlap", cfg.camera.overlap);
  if (cfg.camera.overlap < 0 || cfg.camera.overlap > 0.9) throw UsageError("--overlap must be in 0..0.9");
  cfg.scan_speed_mps = args.number("speed", 4.0);
  if (cfg.scan_speed_mps < 0.5 || cfg.scan_speed_mps > 15) throw UsageError("--speed must be between 0.5 and 15 m/s");
  // Home: --home, or 20 m beyond the orbit south of the building (found in a frame at its first vertex).
  if (auto h = args.get("home")) {
    const auto ll = core::parse_latlon(*h);
    if (!ll) throw UsageError("--home expects LAT,LON in degrees, got '" + *h + "'");
    cfg.home = gis::LatLonAlt{ll->lat_deg, ll->lon_deg, 0};
  } else {
    // A first look in any frame finds the outline roughly (a local frame is exact only near its
    // origin); two looks from near it place it, then it is read again in home's frame.
    gis::LatLonAlt c0{0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      const gis::LocalFrame f(c0);
      const auto s0 = load(args, building, f);
      c0 = f.to_geodetic(gis::Enu{s0.footprint_en[0].x(), s0.footprint_en[0].y(), 0});
      c0.alt_m = 0;
    }
    const gis::LocalFrame near(c0);
    const auto s1 = load(args, building, near);
    double emin = 1e18, emax = -1e18, nmin = 1e18;
    for (const auto& p : s1.footprint_en) emin = std::min(emin, p.x()), emax = std::max(emax, p.x()), nmin = std::min(nmin, p.y());
    auto home = near.to_geodetic(gis::Enu{(emin + emax) / 2, nmin - distance - 20, 0});
    home.alt_m = 0;
    cfg.home = home;
  }
  const gis::LocalFrame frame(*cfg.home);
  tasks::Structure s = load(args, building, frame);
  // The facade camera: --fov across, 3:4 of it upwards; layers one upward footprint (less overlap) apart.
  cfg.facade_camera.hfov_deg = cfg.camera.fov_across_deg;
  cfg.facade_camera.vfov_deg = 0.75 * cfg.camera.fov_across_deg;
  cfg.facade_camera.max_range_m = 3 * distance;
  const double step = 2 * distance * std::tan(cfg.facade_camera.vfov_deg * kDeg / 2) * (1 - cfg.camera.overlap);
  auto layers = tasks::inspection_layers(s, step);
  std::reverse(layers.begin(), layers.end());  // top first
  const double entrance = s.top_m + 5;
  cfg.path_enu_m = tasks::inspection_path(s, distance, layers, entrance);
  cfg.path_kind = "structure";
  cfg.alt_m = entrance;
  cfg.transit_speed_mps = std::max(cfg.transit_speed_mps, cfg.scan_speed_mps);
  cfg.area = tasks::Area{};
  cfg.area.source = args.get("osm") ? *args.get("osm") + " way " + building : building;
  cfg.structure = s;
}

}  // namespace kestrel::cli
