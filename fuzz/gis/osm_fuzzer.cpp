// libFuzzer target: arbitrary bytes as an OSM XML file, read through libosmium into the road
// network builder (the path `kestrel gis import` takes). read_osm takes a path (libosmium picks the
// format by extension), so each input is written to one scratch file first. GisError is bad input
// reported to the user; anything else is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "kestrel/gis/import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
  static const std::string path = "/tmp/kestrel_osm_fuzz_" + std::to_string(::getpid()) + ".osm";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  RoadNetworkBuilder b;
  ImportReport rep;
  try {
    read_osm(path, b, rep);
  } catch (const GisError&) {
    return 0;
  }
  RoadNetwork net = std::move(b).build(rep);
  if (!net.roads().empty()) (void)to_geojson(net);
  return 0;
}
