// Internal: the usual OSM defaults when a tag is missing (lanes, width, speed by road class) and
// tolerant parsers for OSM tag values (maxspeed "50", "30 mph", "FR:urban"; width "7", "7.5 m").
#pragma once

#include <optional>
#include <string_view>

namespace kestrel::gis::defaults {

/// Lanes per direction when `lanes` is absent.
int lanes_per_direction(std::string_view road_class, bool oneway);
/// Width of one lane in metres.
double lane_width_m(std::string_view road_class);
/// Speed limit in km/h when `maxspeed` is absent.
double speed_kmh(std::string_view road_class);
/// One-way by implication (motorway, roundabout).
bool implied_oneway(std::string_view road_class, bool roundabout);

std::optional<int> parse_int(std::string_view s);
std::optional<double> parse_number(std::string_view s);
/// km/h from an OSM maxspeed value; nullopt when not understood.
std::optional<double> parse_maxspeed_kmh(std::string_view s);
/// metres from an OSM width value; nullopt when not understood.
std::optional<double> parse_width_m(std::string_view s);

}  // namespace kestrel::gis::defaults
