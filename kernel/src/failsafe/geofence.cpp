// Geofence containment and path checks (see geofence.hpp).
#include "kestrel/kernel/failsafe/geofence.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace kestrel::kernel {

namespace {
bool finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

/// Ray-casting point-in-polygon (even-odd).
bool in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}
}  // namespace

bool GeofenceZone::covers(const Eigen::Vector2d& p) const {
  if (is_circle()) return (p - center_ne_m).squaredNorm() <= radius_m * radius_m;
  return in_polygon(polygon_ne_m, p);
}

Geofence::Geofence(std::vector<Eigen::Vector2d> polygon, double max_alt_m)
    : Geofence(std::vector<GeofenceZone>{GeofenceZone{true, std::move(polygon), Eigen::Vector2d::Zero(), 0}}, max_alt_m) {}

Geofence::Geofence(std::vector<GeofenceZone> zones, double max_alt_m) : zones_(std::move(zones)), max_alt_(max_alt_m) {
  if (zones_.size() > kMaxZones)
    throw std::invalid_argument("a geofence has at most " + std::to_string(kMaxZones) + " zones");
  std::size_t vertices = 0;
  for (const auto& z : zones_) {
    if (z.is_circle()) {
      if (!finite(z.center_ne_m) || !std::isfinite(z.radius_m) || z.radius_m <= 0)
        throw std::invalid_argument("a geofence circle needs a finite centre and a positive radius");
      continue;
    }
    if (z.polygon_ne_m.size() < 3) throw std::invalid_argument("a geofence polygon needs at least 3 vertices");
    vertices += z.polygon_ne_m.size();
    for (const auto& v : z.polygon_ne_m)
      if (!finite(v)) throw std::invalid_argument("a geofence vertex is not a finite number");
  }
  if (vertices > kMaxVertices)
    throw std::invalid_argument("a geofence polygon has at most " + std::to_string(kMaxVertices) + " vertices");
  if (std::isnan(max_alt_)) throw std::invalid_argument("a geofence ceiling is not a number");
}

Geofence Geofence::circle(double r, double max_alt_m) {
  return Geofence(std::vector<GeofenceZone>{GeofenceZone{true, {}, Eigen::Vector2d::Zero(), r}}, max_alt_m);
}

const std::vector<Eigen::Vector2d>& Geofence::polygon_ne_m() const {
  static const std::vector<Eigen::Vector2d> none;
  for (const auto& z : zones_)
    if (z.inclusion && !z.is_circle()) return z.polygon_ne_m;
  return none;
}

Geofence Geofence::load(const std::filesystem::path& file, const gis::LocalFrame& frame) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ":1: cannot open the geofence file");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto fail = [&](const std::string& m, size_t byte = 0) -> Geofence {
    int line = 1;
    for (size_t i = 0; i < byte && i < text.size(); ++i) line += text[i] == '\n';
    throw std::runtime_error(file.string() + ":" + std::to_string(line) + ": " + m);
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return fail(std::string("invalid JSON: ") + e.what(), e.byte);
  } catch (const nlohmann::json::exception& e) {  // a number beyond double's range (406), say
    return fail(std::string("invalid JSON: ") + e.what(), 0);
  }
  auto line_of = [&](const char* key) { return text.find(std::string("\"") + key + "\""); };
  if (!j.is_object() || !j.contains("polygon"))
    return fail("expected {\"polygon\":[[lat,lon],...],\"max_alt_m\":M}");
  const auto& poly = j["polygon"];
  if (!poly.is_array() || poly.size() < 3) return fail("'polygon' needs at least 3 [lat,lon] vertices", line_of("polygon"));
  if (poly.size() > kMaxVertices)
    return fail("'polygon' has " + std::to_string(poly.size()) + " vertices (at most " + std::to_string(kMaxVertices) + ")",
                line_of("polygon"));
  // A polygon's [lat,lon] vertices into north/east metres; `key` names it in messages.
  auto vertices = [&](const nlohmann::json& arr, const char* key) {
    std::vector<Eigen::Vector2d> ne;
    for (const auto& v : arr) {
      if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
        fail(std::string("every ") + key + " vertex must be [lat,lon]", line_of(key));
      gis::LatLonAlt p{v[0].get<double>(), v[1].get<double>(), 0};
      if (!gis::is_valid(p)) fail(std::string(key) + " vertex out of range", line_of(key));
      auto n = frame.to_ned(p);
      ne.emplace_back(n.n_m, n.e_m);
    }
    return ne;
  };
  std::vector<GeofenceZone> zones{GeofenceZone{true, vertices(poly, "polygon"), Eigen::Vector2d::Zero(), 0}};
  if (j.contains("exclusions")) {
    const auto& ex = j["exclusions"];
    const char* shape = "'exclusions' is a list of {\"polygon\":[[lat,lon],...]} or {\"center\":[lat,lon],\"radius_m\":R}";
    if (!ex.is_array() || ex.size() > kMaxZones - 1) return fail(shape, line_of("exclusions"));
    for (const auto& z : ex) {
      if (z.is_object() && z.size() == 1 && z.contains("polygon") && z["polygon"].is_array() && z["polygon"].size() >= 3 &&
          z["polygon"].size() <= kMaxVertices) {
        zones.push_back({false, vertices(z["polygon"], "polygon"), Eigen::Vector2d::Zero(), 0});
      } else if (z.is_object() && z.size() == 2 && z.contains("center") && z.contains("radius_m") &&
                 z["center"].is_array() && z["center"].size() == 2 && z["center"][0].is_number() &&
                 z["center"][1].is_number() && z["radius_m"].is_number() && z["radius_m"].get<double>() > 0) {
        const gis::LatLonAlt c{z["center"][0].get<double>(), z["center"][1].get<double>(), 0};
        if (!gis::is_valid(c)) return fail("exclusion centre out of range", line_of("center"));
        const auto n = frame.to_ned(c);
        zones.push_back({false, {}, {n.n_m, n.e_m}, z["radius_m"].get<double>()});
      } else {
        return fail(shape, line_of("exclusions"));
      }
    }
  }
  double max_alt = 120;
  if (j.contains("max_alt_m")) {
    if (!j["max_alt_m"].is_number() || j["max_alt_m"].get<double>() <= 0)
      return fail("'max_alt_m' must be a positive number", line_of("max_alt_m"));
    max_alt = j["max_alt_m"].get<double>();
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "polygon" && it.key() != "max_alt_m" && it.key() != "exclusions")
      return fail("unknown key '" + it.key() + "' (expected polygon, exclusions, max_alt_m)", line_of(it.key().c_str()));
  try {
    return Geofence(std::move(zones), max_alt);
  } catch (const std::invalid_argument& e) {
    return fail(e.what(), line_of("exclusions"));
  }
}

bool Geofence::inside_2d(const Eigen::Vector2d& p) const {
  bool any_inclusion = false, included = false;
  for (const auto& z : zones_) {
    if (z.inclusion) {
      any_inclusion = true;
      included = included || z.covers(p);
    } else if (z.covers(p)) {
      return false;
    }
  }
  return !any_inclusion || included;
}

bool Geofence::boundary_point_inside(const Eigen::Vector2d& p, std::size_t on) const {
  if (!zones_[on].inclusion) return false;
  bool included = false;
  for (std::size_t k = 0; k < zones_.size(); ++k) {
    if (k == on) continue;
    if (!zones_[k].inclusion && zones_[k].covers(p)) return false;
    if (zones_[k].inclusion && zones_[k].covers(p)) included = true;
  }
  return included;
}

bool Geofence::contains(const Eigen::Vector3d& ned) const {
  if (!enabled()) return true;
  return -ned.z() <= max_alt_ && inside_2d(ned.head<2>());
}

namespace {
double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Where along a->b (t in [0,1]) the segment meets c->d, touching included; nullopt when it does not.
std::optional<double> meet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                           const Eigen::Vector2d& d) {
  const Eigen::Vector2d r = b - a, q = d - c, ac = c - a;
  const double den = cross2(r, q);
  const double scale = std::max({r.squaredNorm(), q.squaredNorm(), 1e-12});
  if (std::abs(den) <= 1e-12 * scale) {
    // Parallel: they meet only if collinear and overlapping.
    if (std::abs(cross2(ac, r)) > 1e-9 * std::sqrt(scale) * std::max(1.0, ac.norm())) return std::nullopt;
    const double rr = r.squaredNorm();
    if (rr == 0) return ac.squaredNorm() == 0 ? std::optional<double>(0.0) : std::nullopt;
    double t0 = ac.dot(r) / rr, t1 = (d - a).dot(r) / rr;
    if (t0 > t1) std::swap(t0, t1);
    if (t1 < 0 || t0 > 1) return std::nullopt;
    return std::max(0.0, t0);
  }
  const double t = cross2(ac, q) / den, u = cross2(ac, r) / den;
  if (t < 0 || t > 1 || u < 0 || u > 1) return std::nullopt;
  return t;
}
}  // namespace

namespace {
/// Where along a->b (t in [0,1]) the segment meets the circle (tangent included), in order.
void meet_circle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double r,
                 std::vector<double>& out) {
  const Eigen::Vector2d d = b - a, f = a - c;
  const double A = d.squaredNorm(), B = 2 * f.dot(d), C = f.squaredNorm() - r * r;
  if (A == 0) {
    if (std::abs(C) <= 1e-9 * r * r) out.push_back(0);
    return;
  }
  const double disc = B * B - 4 * A * C;
  if (disc < 0) return;
  const double s = std::sqrt(disc);
  for (double t : {(-B - s) / (2 * A), (-B + s) / (2 * A)})
    if (t >= 0 && t <= 1) out.push_back(t);
}

struct Touch {
  double t;
  std::size_t zone;
};
}  // namespace

std::optional<std::string> Geofence::check_path(const std::vector<Eigen::Vector3d>& pts) const {
  if (!enabled() || pts.empty()) return std::nullopt;
  char buf[200];
  auto leaves = [&](const Eigen::Vector2d& p, size_t leg, std::optional<std::size_t> zone) {
    const bool into = zone && !zones_[*zone].inclusion;
    if (into)
      std::snprintf(buf, sizeof buf, "geofence: leg %zu enters exclusion zone %zu at north %.1f m, east %.1f m", leg,
                    *zone, p.x(), p.y());
    else
      std::snprintf(buf, sizeof buf, "geofence: leg %zu leaves the fence at north %.1f m, east %.1f m", leg, p.x(), p.y());
    return std::string(buf);
  };
  auto climbs = [&](const Eigen::Vector3d& p, size_t leg) {
    std::snprintf(buf, sizeof buf, "geofence: leg %zu climbs to %.1f m, above the %.1f m ceiling", leg, -p.z(), max_alt_);
    return std::string(buf);
  };
  auto exclusion_at = [&](const Eigen::Vector2d& p) -> std::optional<std::size_t> {
    for (std::size_t k = 0; k < zones_.size(); ++k)
      if (!zones_[k].inclusion && zones_[k].covers(p)) return k;
    return std::nullopt;
  };
  if (-pts[0].z() > max_alt_) return climbs(pts[0], 0);
  if (!inside_2d(pts[0].head<2>())) return leaves(pts[0].head<2>(), 0, exclusion_at(pts[0].head<2>()));
  // The first point is inside, and inside-ness changes only where a leg meets a zone boundary: each
  // leg's touches are checked in order (and the stretch after each), so a polyline that meets no
  // boundary stays inside. Cost per leg: the zones' edges, plus the other zones per touch.
  std::vector<Touch> touches;
  std::vector<double> ts;
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d a = pts[i].head<2>(), b = pts[i + 1].head<2>();
    const double x0 = std::min(a.x(), b.x()), x1 = std::max(a.x(), b.x());
    const double y0 = std::min(a.y(), b.y()), y1 = std::max(a.y(), b.y());
    touches.clear();
    for (std::size_t z = 0; z < zones_.size(); ++z) {
      const auto& zone = zones_[z];
      if (zone.is_circle()) {
        ts.clear();
        meet_circle(a, b, zone.center_ne_m, zone.radius_m, ts);
        for (double t : ts) touches.push_back({t, z});
        continue;
      }
      const auto& poly = zone.polygon_ne_m;
      for (size_t k = 0, l = poly.size() - 1; k < poly.size(); l = k++) {
        const Eigen::Vector2d &c = poly[l], &d = poly[k];
        if (std::max(c.x(), d.x()) < x0 || std::min(c.x(), d.x()) > x1 || std::max(c.y(), d.y()) < y0 ||
            std::min(c.y(), d.y()) > y1)
          continue;  // bounding boxes apart
        if (auto t = meet(a, b, c, d)) touches.push_back({*t, z});
      }
    }
    if (!touches.empty()) {
      std::sort(touches.begin(), touches.end(), [](const Touch& l, const Touch& r) { return l.t < r.t; });
      if (zones_.size() == 1) return leaves(a + (b - a) * touches.front().t, i + 1, touches.front().zone);
      for (std::size_t k = 0; k < touches.size(); ++k) {
        const Eigen::Vector2d p = a + (b - a) * touches[k].t;
        if (!boundary_point_inside(p, touches[k].zone)) return leaves(p, i + 1, touches[k].zone);
        const double next = k + 1 < touches.size() ? touches[k + 1].t : 1.0;
        const Eigen::Vector2d mid = a + (b - a) * (0.5 * (touches[k].t + next));
        if (!inside_2d(mid)) return leaves(p, i + 1, exclusion_at(mid));
      }
    }
    if (-pts[i + 1].z() > max_alt_) return climbs(pts[i + 1], i + 1);
  }
  return std::nullopt;
}

}  // namespace kestrel::kernel
