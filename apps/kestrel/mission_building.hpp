// `kestrel mission run --building …` (mission_building.cpp): the inspection of one building.
#pragma once

#include "cli.hpp"
#include "kestrel/gis/geodesy.hpp"
#include "kestrel/tasks/mission.hpp"

namespace kestrel::cli {

/// Configures `cfg` to inspect the building of --building (an OSM way id with --osm FILE, or a
/// GeoJSON file) from --home (default: south of it), with --facade-distance, --fov, --overlap and
/// --speed. Throws UsageError for bad options and core::InputError for a bad building file.
void configure_building(const Args& args, tasks::MissionConfig& cfg);

}  // namespace kestrel::cli
