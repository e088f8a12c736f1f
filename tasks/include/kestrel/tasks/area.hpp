// The operator's area of interest: a simple polygon of WGS84 vertices. Parsed from the command line
// (`lat1,lon1,lat2,lon2` for a rectangle between two corners, or `lat,lon;lat,lon;...` for a polygon)
// or from a file: a QGroundControl `.plan` (its survey polygon, else its geofence polygon) or a
// GeoJSON Polygon. Bad input throws AreaError naming the file (and line:col for JSON) and the problem.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/geodesy.hpp"

namespace kestrel::tasks {

/// An InputError: the CLI's one catch (exit 2). The message names the file and what is wrong.
struct AreaError : core::InputError {
  explicit AreaError(const std::string& message) : core::InputError("", message) {}
  const char* what() const noexcept override { return expected.c_str(); }  // the message as given
};

struct Area {
  std::vector<gis::LatLonAlt> vertices;  ///< open ring (first vertex not repeated), alt ignored
  std::string source;                    ///< where it came from, for reports
};

/// The built-in example area: a 240 m x 160 m field near Linköping.
Area default_area();

/// Parses a command-line area specification (see file comment).
Area parse_area_spec(std::string_view spec);

/// Loads an area from a .plan or .geojson/.json file.
Area load_area_file(const std::filesystem::path& file);

/// Checks a polygon: at least 3 valid vertices, non-zero area, at most `max_extent_m` across, no
/// self-intersections. Throws AreaError.
void validate_area(const Area& area, double max_extent_m = 20000.0);

}  // namespace kestrel::tasks
