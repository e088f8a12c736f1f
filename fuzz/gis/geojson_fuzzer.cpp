// libFuzzer target: arbitrary bytes as a GeoJSON road network. Reading may throw GisError (bad
// input, reported to the user); anything else - a crash, a sanitizer report, another exception -
// is a bug. Networks that build are also queried and matched against, and every road over the
// 1,000 km limit must have been warned about (issue 19).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "kestrel/gis/import.hpp"
#include "kestrel/gis/map_matching.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
  RoadNetworkBuilder b;
  ImportReport rep;
  try {
    read_geojson_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.geojson", b, rep);
  } catch (const GisError&) {
    return 0;
  }
  RoadNetwork net = std::move(b).build(rep);
  if (net.roads().empty()) return 0;
  if (rep.warnings <= 100)  // all warnings kept: each long road has its own
    for (const auto& road : net.roads()) {
      if (road.length_m <= 1000e3) continue;
      bool warned = false;
      for (const auto& m : rep.messages) warned = warned || (m.rfind("road " + road.id + ": ", 0) == 0 && m.find("km long") != std::string::npos);
      if (!warned) std::abort();
    }
  const auto& r = net.roads()[0];
  Enu p = r.geometry[r.geometry.size() / 2];
  std::vector<RoadHit> hits;
  net.roads_within(p, 50, hits);
  (void)net.nearest_lane(p, 50, HeadingFilter{90, 45});
  (void)net.crossing_at(p);
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  for (int k = 0; k < 5; ++k) {
    auto ll = net.to_wgs84({p.e_m + 3 * k, p.n_m - 2 * k, 0});
    m.push({static_cast<double>(k), "f", ll.lat_deg, ll.lon_deg}, out);
  }
  m.flush(out);
  (void)to_geojson(net);
  return 0;
}
