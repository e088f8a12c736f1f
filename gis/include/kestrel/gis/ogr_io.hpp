// GeoPackage and Shapefile import and export of road networks through GDAL/OGR (library
// kestrel::gis_ogr; only its users link GDAL). The features and properties are those of the GeoJSON
// contract (import.hpp: LineString roads with id, lanes_forward, lanes_backward, oneway, maxspeed_kmh,
// width_m, ...; Polygon crossings with "kind":"crossing"), so QGIS opens what Kestrel writes and Kestrel
// reads what a user draws or converts (ogr2ogr). Structural errors throw GisError naming the file.
#pragma once

#include <string>

#include "kestrel/gis/road_network_builder.hpp"

namespace kestrel::gis {

/// True for paths read and written through OGR: `.gpkg`, `.shp` (any case), or a directory holding
/// `.shp` files (a Shapefile dataset).
bool is_ogr_path(const std::string& path);

/// Every vector layer of the dataset (GeoPackage, Shapefile or a directory of them; any CRS, reprojected
/// to WGS84; a layer without a CRS is taken as WGS84 longitude/latitude): LineStrings (a MultiLineString
/// gives one road per part, ids "ID.1", "ID.2", ...) and crossing Polygons, with the fields as GeoJSON
/// properties. Shapefile's 10-character field names (lanes_fwd, lanes_bwd, maxspd_kmh, and GDAL's
/// truncations lanes_forw, lanes_back, maxspeed_k) are read as the full names.
void read_ogr(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report);

enum class OgrFormat { geopackage, shapefile };

/// Writes the network's roads and crossings (as to_geojson writes them) in WGS84: a GeoPackage file
/// with layers "roads" and "crossings", or a Shapefile directory with roads.shp and crossings.shp (field
/// names shortened as above). Complete or absent: written beside `path` and renamed; an existing
/// Shapefile directory is replaced only if it holds nothing but roads.* and crossings.* files.
void write_ogr(const RoadNetwork& net, const std::string& path, OgrFormat format);

}  // namespace kestrel::gis
