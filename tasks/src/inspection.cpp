// Building inspection: facade aim and coverage, orbits, building footprints (see structure.hpp and
// inspection.hpp).
#include "kestrel/tasks/inspection.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/import.hpp"
#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace kestrel::tasks {

namespace {

constexpr double kDeg = std::numbers::pi / 180;

double wrap_pi(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

Eigen::Vector2d nearest_on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return a + ab * t;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Whether the open segments p-q and a-b cross (touching ends do not count).
bool crosses(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double d1 = cross2(q - p, a - p), d2 = cross2(q - p, b - p);
  const double d3 = cross2(b - a, p - a), d4 = cross2(b - a, q - a);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

double signed_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) a += cross2(p[j], p[i]);
  return a / 2;
}

void check(const Structure& s) {
  if (s.footprint_en.size() < 3) throw std::invalid_argument("a structure footprint needs at least 3 vertices");
  if (!(s.top_m > s.bottom_m)) throw std::invalid_argument("a structure's facade band needs top above bottom");
}

}  // namespace

FacadeCamera FacadeCamera::from_footprint(double side_m, double frontal_m, double distance_m, double margin) {
  FacadeCamera c;
  c.hfov_deg = 2 * std::atan(side_m * (1 + margin) / 2 / distance_m) / kDeg;
  c.vfov_deg = 2 * std::atan(frontal_m * (1 + margin) / 2 / distance_m) / kDeg;
  c.max_range_m = 3 * distance_m;
  return c;
}

std::pair<double, double> facade_aim(const Structure& s, const Eigen::Vector3d& pos_ned, double yaw_rad) {
  const Eigen::Vector2d p(pos_ned.y(), pos_ned.x());  // east, north
  Eigen::Vector2d best = s.footprint_en.front();
  for (std::size_t i = 0; i < s.footprint_en.size(); ++i) {
    const Eigen::Vector2d q = nearest_on_segment(s.footprint_en[i], s.footprint_en[(i + 1) % s.footprint_en.size()], p);
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  }
  const Eigen::Vector2d d = best - p;
  const double alt = -pos_ned.z();
  const double aim_h = std::clamp(alt, s.bottom_m, s.top_m);
  const double azimuth = std::atan2(d.x(), d.y());  // clockwise from north
  const double pan = wrap_pi(azimuth - yaw_rad) / kDeg;
  const double tilt = std::atan2(aim_h - alt, std::max(d.norm(), 1e-6)) / kDeg;
  return {pan, tilt};
}

FacadeCoverage facade_coverage(const Structure& s, const std::vector<CameraPose>& poses, const FacadeCamera& cam,
                               double cell_m) {
  check(s);
  FacadeCoverage out;
  const auto& fp = s.footprint_en;
  const std::size_t n = fp.size();
  const double ccw = signed_area(fp) > 0 ? 1.0 : -1.0;  // outward normal side
  const double half_h = cam.hfov_deg * kDeg / 2, half_v = cam.vfov_deg * kDeg / 2;
  const double cos_incidence = std::cos(cam.max_incidence_deg * kDeg);
  const int rows = std::max(1, static_cast<int>(std::ceil((s.top_m - s.bottom_m) / cell_m)));
  long seen_all = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d a = fp[k], b = fp[(k + 1) % n];
    const double len = (b - a).norm();
    const Eigen::Vector2d along = (b - a) / std::max(len, 1e-9);
    const Eigen::Vector2d normal = ccw * Eigen::Vector2d(along.y(), -along.x());  // outward
    const int cols = std::max(1, static_cast<int>(std::ceil(len / cell_m)));
    long seen = 0;
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d x2 = a + along * (len * (c + 0.5) / cols);
      // Poses that see this column at all (outer side, no other facade in the way), then its cells.
      std::vector<const CameraPose*> facing;
      for (const auto& pose : poses) {
        const Eigen::Vector2d c2(pose.pos_ned_m.y(), pose.pos_ned_m.x());
        const Eigen::Vector2d v = x2 - c2;
        if (normal.dot(-v) <= 0 || v.norm() > cam.max_range_m) continue;
        if (std::abs(wrap_pi(std::atan2(v.x(), v.y()) - pose.azimuth_rad)) > half_h) continue;
        bool blocked = false;
        for (std::size_t j = 0; j < n && !blocked; ++j)
          if (j != k) blocked = crosses(c2, x2, fp[j], fp[(j + 1) % n]);
        if (!blocked) facing.push_back(&pose);
      }
      for (int r = 0; r < rows; ++r) {
        const double h = s.bottom_m + (s.top_m - s.bottom_m) * (r + 0.5) / rows;
        for (const CameraPose* pose : facing) {
          const Eigen::Vector2d c2(pose->pos_ned_m.y(), pose->pos_ned_m.x());
          const double dv = h - (-pose->pos_ned_m.z());
          const double elev = std::atan2(dv, (x2 - c2).norm());
          const double range = std::hypot((x2 - c2).norm(), dv);
          if (range > cam.max_range_m || normal.dot(c2 - x2) < cos_incidence * range) continue;
          if (std::abs(elev - pose->tilt_rad) <= half_v) {
            ++seen;
            break;
          }
        }
      }
    }
    out.per_facade.push_back(static_cast<double>(seen) / (static_cast<double>(cols) * rows));
    out.cells += static_cast<std::size_t>(cols) * rows;
    seen_all += seen;
  }
  out.fraction = out.cells ? static_cast<double>(seen_all) / static_cast<double>(out.cells) : 0;
  return out;
}

std::vector<double> inspection_layers(const Structure& s, double step_m) {
  check(s);
  if (!(step_m > 0)) throw std::invalid_argument("the layer step must be positive");
  const int n = std::max(1, static_cast<int>(std::ceil((s.top_m - s.bottom_m) / step_m - 1e-9)));
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(s.bottom_m + step_m / 2 + i * step_m);
  return out;
}

std::vector<Eigen::Vector3d> inspection_path(const Structure& s, double distance_m, const std::vector<double>& layers,
                                             double entrance_alt_m) {
  check(s);
  const auto orbit = offset_polygon(s.footprint_en, distance_m);
  std::vector<Eigen::Vector3d> path;
  auto add = [&](const Eigen::Vector2d& p, double alt) { path.emplace_back(p.x(), p.y(), alt); };
  add(orbit.front(), entrance_alt_m);
  for (double a : layers) {
    for (const auto& p : orbit) add(p, a);
    add(orbit.front(), a);
  }
  add(orbit.front(), entrance_alt_m);
  return path;
}

std::optional<std::pair<Structure, FacadeCamera>> structure_of(const PlanFlight& f) {
  if (f.structure_en.size() < 3 || !(f.facade_distance_m > 0) || !(f.structure_top_m > f.structure_bottom_m))
    return std::nullopt;
  Structure s{f.structure_en, f.structure_bottom_m, f.structure_top_m};
  return std::pair{s, FacadeCamera::from_footprint(f.structure_side_m, f.structure_frontal_m, f.facade_distance_m)};
}

namespace {

/// The facade band from a building's properties / tags (strings or numbers).
template <class Get>
void band_from(Structure& s, const Get& get, const std::string& source) {
  auto num = [&](const char* key) -> std::optional<double> {
    const auto v = get(key);
    if (!v) return std::nullopt;
    try {
      std::size_t used = 0;
      const double d = std::stod(*v, &used);  // "12", "12.5", "12 m"
      if (std::isfinite(d) && d >= 0) return d;
    } catch (const std::exception&) {
    }
    throw core::InputError(source, std::string("\"") + key + "\": expected a height in metres, got '" + *v + "'");
  };
  s.bottom_m = num("min_height").value_or(0.0);
  if (auto h = num("height")) s.top_m = *h;
  else if (auto l = num("building:levels")) s.top_m = 3.0 * *l;
  else s.top_m = 10.0;
  if (!(s.top_m > s.bottom_m)) throw core::InputError(source, "expected \"height\" above \"min_height\"");
}

void finish_ring(Structure& s, const std::string& source) {
  if (s.footprint_en.size() >= 2 && (s.footprint_en.front() - s.footprint_en.back()).norm() < 1e-6)
    s.footprint_en.pop_back();
  if (s.footprint_en.size() < 3 || polygon_area_m2(s.footprint_en) < 1.0)
    throw core::InputError(source, "expected a building outline of at least 3 vertices enclosing an area");
}

}  // namespace

namespace {
/// A GeoJSON object's "type" ("" when it is not an object with a string type).
std::string type_of(const nlohmann::json& j) {
  return j.is_object() && j.contains("type") && j["type"].is_string() ? j["type"].get<std::string>() : "";
}
}  // namespace

Structure load_building_geojson(const std::filesystem::path& file, const gis::LocalFrame& frame) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw core::InputError(name, "cannot open the building file");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw core::InputError(name, std::string("invalid JSON: ") + e.what());
  }
  nlohmann::json props = nlohmann::json::object();
  const nlohmann::json* geom = &j;
  if (type_of(j) == "FeatureCollection" && j.contains("features") && j["features"].is_array()) {
    geom = nullptr;
    for (const auto& f : j["features"])
      if (f.is_object() && f.contains("geometry") && type_of(f["geometry"]) == "Polygon") {
        geom = &f;
        break;
      }
    if (!geom) throw core::InputError(name, "expected a Polygon feature in the FeatureCollection");
  }
  if (type_of(*geom) == "Feature") {
    if (geom->contains("properties") && (*geom)["properties"].is_object()) props = (*geom)["properties"];
    if (!geom->contains("geometry")) throw core::InputError(name, "expected the feature's \"geometry\"");
    geom = &(*geom)["geometry"];
  }
  if (type_of(*geom) != "Polygon" || !geom->contains("coordinates") ||
      !(*geom)["coordinates"].is_array() || (*geom)["coordinates"].empty() || !(*geom)["coordinates"][0].is_array())
    throw core::InputError(name, "expected a GeoJSON Polygon (a geometry, a Feature or a FeatureCollection)");
  Structure s;
  std::size_t i = 0;
  for (const auto& v : (*geom)["coordinates"][0]) {
    if (!v.is_array() || v.size() < 2 || !v[0].is_number() || !v[1].is_number())
      throw core::InputError(name, "coordinates[0][" + std::to_string(i) + "]: expected [lon, lat]");
    const gis::LatLonAlt p{v[1].get<double>(), v[0].get<double>(), 0};
    if (!gis::is_valid(p)) throw core::InputError(name, "coordinates[0][" + std::to_string(i) + "]: expected a longitude and a latitude in range");
    const auto e = frame.to_enu(p);
    s.footprint_en.emplace_back(e.e_m, e.n_m);
    ++i;
  }
  finish_ring(s, name);
  band_from(s, [&](const char* key) -> std::optional<std::string> {
    if (!props.contains(key)) return std::nullopt;
    const auto& v = props[key];
    if (v.is_number()) return std::to_string(v.get<double>());
    if (v.is_string()) return v.get<std::string>();
    return std::string(v.dump());
  }, name);
  return s;
}

Structure load_building_osm(const std::filesystem::path& file, std::int64_t way_id, const gis::LocalFrame& frame) {
  const std::string name = file.string();
  const auto way = gis::read_osm_way(name, way_id);
  const std::string where = name + ": way " + std::to_string(way_id);
  if (!way) throw core::InputError(name, "expected a way with id " + std::to_string(way_id) + " (--building)");
  if (!way->tags.count("building") && !way->tags.count("building:part"))
    throw core::InputError(where, "expected a building (a \"building\" tag)");
  if (way->missing_nodes) throw core::InputError(where, "expected every node of the way in the file");
  if (way->nodes.size() < 4 || gis::geodesic_inverse(way->nodes.front(), way->nodes.back()).distance_m > 0.01)
    throw core::InputError(where, "expected a closed outline (first node = last node)");
  Structure s;
  for (const auto& p : way->nodes) {
    const auto e = frame.to_enu(p);
    s.footprint_en.emplace_back(e.e_m, e.n_m);
  }
  finish_ring(s, where);
  band_from(s, [&](const char* key) -> std::optional<std::string> {
    auto it = way->tags.find(key);
    return it == way->tags.end() ? std::nullopt : std::optional<std::string>(it->second);
  }, where);
  return s;
}

}  // namespace kestrel::tasks
