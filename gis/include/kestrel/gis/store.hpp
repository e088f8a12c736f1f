// The versioned SQLite store of a road network (WAL journal, R*Tree spatial index on disk). The
// schema is documented in docs/GIS.md; `kSchemaVersion` is written to the `meta` table and to
// PRAGMA user_version, and a store of any other version is refused with a clear GisError.
#pragma once

#include <string>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

inline constexpr int kSchemaVersion = 1;

/// Writes `net` to a new store at `path`: built in a temporary file beside it and renamed over it
/// when complete, so an existing store stays intact until then (and if the run is killed). Throws
/// GisError when `path` exists and is not a Kestrel store (it is never overwritten then).
void save_sqlite(const RoadNetwork& net, const std::string& path, const std::string& source_description = {});

/// Whether `path` is an SQLite file with a Kestrel `meta` table (of any schema version).
bool is_kestrel_store(const std::string& path);

/// Loads a store written by save_sqlite. Throws GisError when the file is missing, not a Kestrel
/// store, or of another schema version.
RoadNetwork load_sqlite(const std::string& path, ImportReport* report = nullptr);

/// Road indices whose bounding box intersects the box, through the store's R*Tree (for comparison
/// with the in-memory index, and for tools that query the file directly).
class SqliteRoadQuery {
 public:
  explicit SqliteRoadQuery(const std::string& path);
  ~SqliteRoadQuery();
  SqliteRoadQuery(const SqliteRoadQuery&) = delete;
  SqliteRoadQuery& operator=(const SqliteRoadQuery&) = delete;
  /// Ids (Road::id) of the roads with a bbox within `radius_m` of the point, nearest geometry first
  /// (exact distance computed from the stored geometry).
  std::vector<std::string> roads_near(const LatLonAlt& p, double radius_m);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::gis
