// The usual OSM defaults and tag-value parsers (see road_defaults.hpp).
#include "road_defaults.hpp"

#include <charconv>
#include <cmath>
#include <string>

namespace kestrel::gis::defaults {

namespace {
bool major(std::string_view c) {
  return c.starts_with("motorway") || c.starts_with("trunk") || c.starts_with("primary") ||
         c.starts_with("secondary");
}
std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}
}  // namespace

int lanes_per_direction(std::string_view c, bool oneway) {
  if (oneway && (c == "motorway" || c == "trunk")) return 2;
  return 1;
}

double lane_width_m(std::string_view c) { return major(c) ? 3.5 : 3.0; }

double speed_kmh(std::string_view c) {
  if (c.starts_with("motorway")) return c == "motorway" ? 130 : 80;
  if (c.starts_with("trunk")) return c == "trunk" ? 110 : 70;
  if (c.starts_with("primary")) return 70;
  if (c.starts_with("secondary")) return 60;
  if (c.starts_with("tertiary")) return 50;
  if (c == "residential" || c == "unclassified" || c == "road") return 50;
  if (c == "living_street") return 20;
  if (c == "service" || c == "track") return 20;
  return 50;
}

bool implied_oneway(std::string_view c, bool roundabout) { return roundabout || c == "motorway"; }

std::optional<int> parse_int(std::string_view s) {
  s = trim(s);
  int v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_number(std::string_view s) {
  s = trim(s);
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<double> parse_maxspeed_kmh(std::string_view s) {
  s = trim(s);
  if (s == "walk") return 6;
  if (s == "none") return 130;
  if (auto colon = s.find(':'); colon != std::string_view::npos) {
    auto zone = s.substr(colon + 1);
    if (zone == "urban") return 50;
    if (zone == "rural") return 80;
    if (zone == "motorway") return 130;
    if (zone == "living_street") return 20;
    return std::nullopt;
  }
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || !std::isfinite(v) || v <= 0) return std::nullopt;
  std::string_view unit = trim(std::string_view(p, static_cast<size_t>(s.data() + s.size() - p)));
  if (unit.empty() || unit == "km/h" || unit == "kmh" || unit == "kph") return v;
  if (unit == "mph") return v * 1.609344;
  if (unit == "knots") return v * 1.852;
  return std::nullopt;
}

std::optional<double> parse_width_m(std::string_view s) {
  s = trim(s);
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || !std::isfinite(v) || v <= 0 || v > 200) return std::nullopt;
  std::string_view unit = trim(std::string_view(p, static_cast<size_t>(s.data() + s.size() - p)));
  if (unit.empty() || unit == "m") return v;
  if (unit == "km") return v * 1000;
  if (unit == "ft") return v * 0.3048;
  return std::nullopt;
}

}  // namespace kestrel::gis::defaults
