// Readers that turn source files into raw roads for a RoadNetworkBuilder: OpenStreetMap XML and PBF
// (libosmium) and GeoJSON FeatureCollections. Structural errors throw GisError naming the file,
// line or feature and what was expected; data that is better skipped (a way with missing nodes, a
// zero-length road, an unsupported geometry) is a counted warning in the ImportReport.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/gis/road_network_builder.hpp"

namespace kestrel::gis {

/// `highway=*` values imported as roads (vehicle roads; footways, paths, steps... are not).
bool is_vehicle_highway(std::string_view highway);

/// OSM XML (`.osm`, `.osm.bz2`, `.osm.gz`) or PBF (`.osm.pbf`, `.pbf`), chosen by extension.
void read_osm(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report);

/// One OSM way with its nodes' locations (in order; a closed way repeats its first node) and its tags.
struct OsmWay {
  std::int64_t id = 0;
  std::vector<LatLonAlt> nodes;
  std::map<std::string, std::string> tags;
  std::size_t missing_nodes = 0;  ///< node references the file has no location for
};
/// The way `way_id` of an OSM XML or PBF file, or nullopt when the file has none (e.g. a building
/// outline for an inspection). Two passes: the way, then its nodes. Throws GisError like read_osm.
std::optional<OsmWay> read_osm_way(const std::string& path, std::int64_t way_id);

/// A GeoJSON FeatureCollection: LineString roads and `"kind":"crossing"` Polygon crossings.
void read_geojson_file(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report);
/// The same from text; `source_name` names it in messages.
void read_geojson_text(std::string_view text, const std::string& source_name, RoadNetworkBuilder& builder,
                       ImportReport& report);

/// Writes the network as GeoJSON (roads, then crossings) in the format read_geojson_* reads.
std::string to_geojson(const RoadNetwork& net);

}  // namespace kestrel::gis
