// Area of interest parsing and validation (see area.hpp).
#include "kestrel/tasks/area.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/tasks/coverage.hpp"

namespace kestrel::tasks {

namespace {

using nlohmann::json;

double parse_number(std::string_view s, std::string_view what) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  double d = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), d);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(d))
    throw AreaError("area: expected a number for " + std::string(what) + ", got '" + std::string(s) + "'");
  return d;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == sep) {
      out.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  }
  return out;
}

std::string line_col(const std::string& text, size_t byte) {
  int line = 1, col = 1;
  for (size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  return std::to_string(line) + ":" + std::to_string(col);
}

gis::LatLonAlt vertex_from(const json& j, bool lon_first, const std::string& where) {
  if (!j.is_array() || j.size() < 2 || !j[0].is_number() || !j[1].is_number())
    throw AreaError(where + ": expected a coordinate pair [number, number]");
  double a = j[0].get<double>(), b = j[1].get<double>();
  return lon_first ? gis::LatLonAlt{b, a, 0} : gis::LatLonAlt{a, b, 0};
}

std::vector<gis::LatLonAlt> ring_from(const json& ring, bool lon_first, const std::string& where) {
  if (!ring.is_array()) throw AreaError(where + ": expected an array of coordinates");
  std::vector<gis::LatLonAlt> out;
  for (size_t i = 0; i < ring.size(); ++i)
    out.push_back(vertex_from(ring[i], lon_first, where + "[" + std::to_string(i) + "]"));
  if (out.size() > 1 && out.front().lat_deg == out.back().lat_deg && out.front().lon_deg == out.back().lon_deg)
    out.pop_back();  // closed ring -> open ring
  return out;
}

std::vector<gis::LatLonAlt> from_plan(const json& d, const std::string& file) {
  // QGroundControl: mission.items[*] with complexItemType "survey" carry polygon [[lat,lon],...].
  if (d.contains("mission") && d["mission"].contains("items") && d["mission"]["items"].is_array()) {
    const auto& items = d["mission"]["items"];
    for (size_t i = 0; i < items.size(); ++i) {
      const auto& it = items[i];
      if (it.is_object() && it.value("type", "") == "ComplexItem" && it.contains("polygon"))
        return ring_from(it["polygon"], false, file + ": mission.items[" + std::to_string(i) + "].polygon");
    }
  }
  if (d.contains("geoFence") && d["geoFence"].contains("polygons") && d["geoFence"]["polygons"].is_array() &&
      !d["geoFence"]["polygons"].empty()) {
    const auto& p = d["geoFence"]["polygons"][0];
    if (p.contains("polygon")) return ring_from(p["polygon"], false, file + ": geoFence.polygons[0].polygon");
  }
  throw AreaError(file + ": the plan has no survey polygon (mission.items[].polygon) or geofence polygon");
}

std::vector<gis::LatLonAlt> from_geojson(const json& d, const std::string& file) {
  auto polygon_of = [&](const json& geom, const std::string& where) -> std::vector<gis::LatLonAlt> {
    if (!geom.is_object() || geom.value("type", "") != "Polygon" || !geom.contains("coordinates") ||
        !geom["coordinates"].is_array() || geom["coordinates"].empty())
      return {};
    return ring_from(geom["coordinates"][0], true, where + ".coordinates[0]");
  };
  std::string type = d.is_object() ? d.value("type", "") : "";
  if (type == "Polygon") return polygon_of(d, file + ": geometry");
  if (type == "Feature" && d.contains("geometry")) {
    auto r = polygon_of(d["geometry"], file + ": geometry");
    if (!r.empty()) return r;
  }
  if (type == "FeatureCollection" && d.contains("features") && d["features"].is_array()) {
    for (size_t i = 0; i < d["features"].size(); ++i) {
      const auto& f = d["features"][i];
      if (f.is_object() && f.contains("geometry")) {
        auto r = polygon_of(f["geometry"], file + ": features[" + std::to_string(i) + "].geometry");
        if (!r.empty()) return r;
      }
    }
  }
  throw AreaError(file + ": expected a GeoJSON Polygon (alone, in a Feature or in a FeatureCollection)");
}

}  // namespace

Area default_area() {
  Area a;
  a.vertices = {{58.40000, 15.52000, 0}, {58.40000, 15.52412, 0}, {58.40144, 15.52412, 0}, {58.40144, 15.52000, 0}};
  a.source = "built-in example area (240 m x 160 m near Linköping)";
  return a;
}

Area parse_area_spec(std::string_view spec) {
  Area a;
  a.source = std::string(spec);
  if (spec.find(';') != std::string_view::npos) {
    for (auto pair : split(spec, ';')) {
      auto ll = split(pair, ',');
      if (ll.size() != 2) throw AreaError("area: expected 'lat,lon' in '" + std::string(pair) + "'");
      a.vertices.push_back({parse_number(ll[0], "latitude"), parse_number(ll[1], "longitude"), 0});
    }
  } else {
    auto v = split(spec, ',');
    if (v.size() != 4)
      throw AreaError("area: expected lat1,lon1,lat2,lon2 (two opposite corners) or lat,lon;lat,lon;... , got '" +
                      std::string(spec) + "'");
    double lat1 = parse_number(v[0], "lat1"), lon1 = parse_number(v[1], "lon1");
    double lat2 = parse_number(v[2], "lat2"), lon2 = parse_number(v[3], "lon2");
    a.vertices = {{lat1, lon1, 0}, {lat1, lon2, 0}, {lat2, lon2, 0}, {lat2, lon1, 0}};
  }
  validate_area(a);
  return a;
}

Area load_area_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw AreaError(file.string() + ": cannot open the area file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  json d;
  try {
    d = json::parse(text);
  } catch (const json::parse_error& e) {
    throw AreaError(file.string() + ":" + line_col(text, e.byte == 0 ? 0 : e.byte - 1) +
                    ": invalid JSON: " + e.what());
  } catch (const json::exception& e) {  // a number beyond double's range (406), say
    throw AreaError(file.string() + ": invalid JSON: " + e.what());
  }
  Area a;
  a.source = file.string();
  bool is_plan = file.extension() == ".plan" || (d.is_object() && d.value("fileType", "") == "Plan");
  try {
    a.vertices = is_plan ? from_plan(d, file.string()) : from_geojson(d, file.string());
  } catch (const json::exception& e) {
    throw AreaError(file.string() + ": unexpected JSON structure: " + e.what());
  }
  try {
    validate_area(a);
  } catch (const AreaError& e) {
    throw AreaError(file.string() + ": " + e.what());
  }
  return a;
}

void validate_area(const Area& area, double max_extent_m) {
  if (area.vertices.size() < 3) throw AreaError("area: a polygon needs at least 3 vertices");
  if (area.vertices.size() > 10000) throw AreaError("area: more than 10000 vertices");
  for (size_t i = 0; i < area.vertices.size(); ++i) {
    if (!gis::is_valid(area.vertices[i]))
      throw AreaError("area: vertex " + std::to_string(i + 1) +
                      " is out of range (latitude must be in [-90,90], longitude in [-180,180])");
  }
  gis::LocalFrame frame(area.vertices.front());
  std::vector<Eigen::Vector2d> en;
  for (const auto& v : area.vertices) {
    auto e = frame.to_enu(v);
    en.emplace_back(e.e_m, e.n_m);
  }
  for (size_t i = 0; i < en.size(); ++i)
    for (size_t j = i + 1; j < en.size(); ++j)
      if ((en[i] - en[j]).norm() > max_extent_m)
        throw AreaError("area: wider than " + std::to_string(static_cast<int>(max_extent_m)) + " m");
  // Self-intersection: any two non-adjacent edges crossing.
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  };
  size_t n = en.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      const auto &a = en[i], &b = en[(i + 1) % n], &c = en[j], &d = en[(j + 1) % n];
      double d1 = cross(a, b, c), d2 = cross(a, b, d), d3 = cross(c, d, a), d4 = cross(c, d, b);
      if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)))
        throw AreaError("area: edges " + std::to_string(i + 1) + " and " + std::to_string(j + 1) + " cross");
    }
  }
  if (polygon_area_m2(en) < 1.0) throw AreaError("area: the polygon has no area (degenerate vertices)");
}

}  // namespace kestrel::tasks
