// Building inspection missions (thesis 2.3.2): the orbits that cover a structure's facades — its
// footprint moved out by the facade distance, one closed orbit per layer, layers one camera footprint
// apart across the facade band — and structures read from a GeoJSON polygon or an OpenStreetMap
// building way. The mission holds the camera on the facade (structure.hpp, facade_aim) while it
// flies them and reports the facades' coverage.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/tasks/plan_flight.hpp"
#include "kestrel/tasks/structure.hpp"

namespace kestrel::tasks {

/// Layer heights over the band [bottom, top]: the first half a step above the bottom, then one step
/// apart, as many as cover the band (at least one). Throws std::invalid_argument for a step <= 0.
std::vector<double> inspection_layers(const Structure& s, double step_m);

/// The path (east, north, up from home): in at `entrance_alt_m` above the first orbit vertex, each
/// layer of `layers_m` (in the order given) as a closed orbit `distance_m` from every facade, out at
/// the entrance height.
std::vector<Eigen::Vector3d> inspection_path(const Structure& s, double distance_m, const std::vector<double>& layers_m,
                                             double entrance_alt_m);

/// The structure of a plan's first StructureScan (its footprint and facade band) and the camera its
/// CameraCalc describes, or nullopt for a plan without one.
std::optional<std::pair<Structure, FacadeCamera>> structure_of(const PlanFlight& flight);

/// A building from a GeoJSON file: a Polygon geometry, a Feature or the first Polygon feature of a
/// FeatureCollection (outer ring), its facade band from properties "min_height" (default 0) and
/// "height" (or "building:levels" x 3 m; default 10 m). Vertices through `frame` (home). Throws
/// core::InputError naming the file and what was expected.
Structure load_building_geojson(const std::filesystem::path& file, const gis::LocalFrame& frame);

/// The building way `way_id` of an OpenStreetMap file (XML or PBF): its closed outline, its band
/// from the tags "min_height"/"height" (or "building:levels" x 3 m; default 10 m). Throws
/// core::InputError when the way is missing, not closed or not a building.
Structure load_building_osm(const std::filesystem::path& file, std::int64_t way_id, const gis::LocalFrame& frame);

}  // namespace kestrel::tasks
