// Builds an immutable RoadNetwork from raw roads (as the importers read them): cleans geometry,
// splits roads into routing edges at shared vertices, derives crossings from topology (or takes
// explicit polygons), connections with turn classes, directed lanes and the spatial index.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

/// A road as read from a source, before cleaning. `node_keys`, when not empty, has one key per point
/// (OSM node ids); otherwise points are joined by equal coordinates (to 1e-7 degrees).
struct RawRoad {
  std::string id;
  std::string name;
  std::string road_class = "road";
  int lanes_forward = 1;
  int lanes_backward = 1;
  double speed_limit_mps = 13.9;
  double width_m = 7.0;
  bool roundabout = false;
  std::vector<LatLonAlt> points;
  std::vector<std::int64_t> node_keys;
};

/// An explicit crossing area.
struct RawCrossing {
  std::string id;
  std::vector<LatLonAlt> polygon;
  bool derived = false;  ///< an area Kestrel derived from the topology and exported ("derived": true)
};

class RoadNetworkBuilder {
 public:
  /// Roads with invalid coordinates must be rejected by the caller; the builder skips (with a
  /// counted warning in the report) roads with fewer than two distinct points or zero length and
  /// warns about self-intersecting ones (kept: loops and bridges are real).
  void add_road(RawRoad road);
  void add_crossing(RawCrossing crossing);
  std::size_t road_count() const { return roads_.size(); }

  /// Builds the network; derived crossings only where no explicit crossing covers the junction.
  RoadNetwork build(ImportReport& report) &&;

 private:
  std::vector<RawRoad> roads_;
  std::vector<RawCrossing> crossings_;
};

/// Coordinate-derived node key used when a road has no node ids (GeoJSON).
std::int64_t coordinate_key(const LatLonAlt& p);

}  // namespace kestrel::gis
