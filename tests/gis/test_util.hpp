// Shared helpers for the gis tests: fixture paths and networks built from fixture files.
#pragma once

#include <string>

#include "kestrel/gis/import.hpp"

namespace kestrel::gis::test {

inline std::string fixture(const std::string& name) { return std::string(KESTREL_SOURCE_DIR) + "/tests/gis/data/" + name; }
inline std::string shared(const std::string& name) { return std::string(KESTREL_SHARED_DATA) + "/" + name; }

inline RoadNetwork geojson_network(const std::string& file, ImportReport& rep) {
  RoadNetworkBuilder b;
  read_geojson_file(fixture(file), b, rep);
  return std::move(b).build(rep);
}

}  // namespace kestrel::gis::test
