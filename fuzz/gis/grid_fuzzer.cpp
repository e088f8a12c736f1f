// libFuzzer target: arbitrary bytes as an ESRI ASCII elevation grid (`--elevation FILE.asc`). A grid
// that parses is queried and ray-traced as geolocation does. GisError is bad input; anything else -
// a crash, a sanitizer report, a hang in the ray march - is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/gis/road_network.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
  std::optional<ElevationGrid> grid;
  try {
    grid = ElevationGrid::parse_esri_ascii(std::string(reinterpret_cast<const char*>(data), size), "fuzz.asc");
  } catch (const GisError&) {
    return 0;
  }
  // Probe a few points spread over the grid's first bytes' notion of place: the queries must answer
  // or say "outside", never read out of bounds.
  for (double lat : {-90.0, -1.0, 0.0, 0.5, 45.0, 58.39, 90.0})
    for (double lon : {-180.0, -0.5, 0.0, 0.5, 15.57, 180.0}) {
      auto h = grid->height_m(lat, lon);
      if (h && std::isfinite(*h)) (void)grid->intersect({lat, lon, *h + 50}, Ned{3, 4, 10}, 500);
    }
  return 0;
}
