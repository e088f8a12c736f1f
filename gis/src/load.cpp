// load_road_network: picks the reader by file extension.
#include <algorithm>
#include <cctype>

#include "kestrel/gis/import.hpp"
#include "kestrel/gis/store.hpp"

namespace kestrel::gis {

namespace {
bool ends_with(std::string s, std::string_view suffix) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

RoadNetwork load_road_network(const std::string& path, ImportReport* report) {
  ImportReport local;
  ImportReport& rep = report ? *report : local;
  if (ends_with(path, ".sqlite") || ends_with(path, ".db") || ends_with(path, ".sqlite3"))
    return load_sqlite(path, &rep);
  RoadNetworkBuilder b;
  if (ends_with(path, ".geojson") || ends_with(path, ".json")) {
    read_geojson_file(path, b, rep);
  } else if (ends_with(path, ".osm") || ends_with(path, ".pbf") || ends_with(path, ".osm.bz2") ||
             ends_with(path, ".osm.gz") || ends_with(path, ".osm.pbf")) {
    read_osm(path, b, rep);
  } else {
    throw GisError(path + ": unknown road network format (expected .sqlite, .osm, .osm.pbf or .geojson)");
  }
  return std::move(b).build(rep);
}

}  // namespace kestrel::gis
