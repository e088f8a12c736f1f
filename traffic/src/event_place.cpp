#include "kestrel/traffic/event_place.hpp"

#include <memory>
#include <unordered_map>

#include "kestrel/gis/road_network.hpp"
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::traffic {

EventWriter::Where event_place(const gis::RoadNetwork& net, SymbolTable& symbols, const TrafficPipeline& pipe) {
  auto crossing_at = std::make_shared<std::unordered_map<Symbol, gis::LatLonAlt>>();
  for (const auto& x : net.crossings()) (*crossing_at)[symbols.intern(x.id)] = net.to_wgs84(x.centre);
  const SymbolTable* sym = &symbols;
  return [crossing_at, sym, &net, &pipe](Symbol car, Symbol crossing, double t, double& lat, double& lon) {
    if (auto it = crossing_at->find(crossing); crossing != kNoSymbol && it != crossing_at->end()) {
      lat = it->second.lat_deg;
      lon = it->second.lon_deg;
      return true;
    }
    double e = 0, n = 0;
    if (car == kNoSymbol) return false;
    if (!pipe.position_at(car, t, e, n)) {  // matched input without lat/lon: the car's place on its road
      Symbol road = kNoSymbol;
      double s = 0;
      if (!pipe.road_position_of(car, road, s)) return false;
      const auto r = net.find_road(sym->text(road));
      if (!r) return false;
      const gis::Enu p = net.point_at(*r, s);
      e = p.e_m;
      n = p.n_m;
    }
    const gis::LatLonAlt g = net.to_wgs84({e, n, 0});
    lat = g.lat_deg;
    lon = g.lon_deg;
    return true;
  };
}

}  // namespace kestrel::traffic
