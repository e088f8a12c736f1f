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

Geofence::Geofence(std::vector<Eigen::Vector2d> polygon, double max_alt_m) : poly_(std::move(polygon)), max_alt_(max_alt_m) {
  if (poly_.size() < 3) throw std::invalid_argument("a geofence polygon needs at least 3 vertices");
  if (poly_.size() > kMaxVertices)
    throw std::invalid_argument("a geofence polygon has at most " + std::to_string(kMaxVertices) + " vertices");
}

Geofence Geofence::circle(double r, double max_alt_m) {
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 32; ++i) {
    double a = 2 * std::numbers::pi * i / 32;
    p.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return Geofence(std::move(p), max_alt_m);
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
  std::vector<Eigen::Vector2d> ne;
  for (const auto& v : poly) {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      return fail("every polygon vertex must be [lat,lon]", line_of("polygon"));
    gis::LatLonAlt p{v[0].get<double>(), v[1].get<double>(), 0};
    if (!gis::is_valid(p)) return fail("polygon vertex out of range", line_of("polygon"));
    auto n = frame.to_ned(p);
    ne.emplace_back(n.n_m, n.e_m);
  }
  double max_alt = 120;
  if (j.contains("max_alt_m")) {
    if (!j["max_alt_m"].is_number() || j["max_alt_m"].get<double>() <= 0)
      return fail("'max_alt_m' must be a positive number", line_of("max_alt_m"));
    max_alt = j["max_alt_m"].get<double>();
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "polygon" && it.key() != "max_alt_m")
      return fail("unknown key '" + it.key() + "' (expected polygon, max_alt_m)", line_of(it.key().c_str()));
  return Geofence(std::move(ne), max_alt);
}

bool Geofence::inside_2d(const Eigen::Vector2d& p) const {
  bool in = false;
  for (size_t i = 0, j = poly_.size() - 1; i < poly_.size(); j = i++) {
    const auto &a = poly_[i], &b = poly_[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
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

std::optional<std::string> Geofence::check_path(const std::vector<Eigen::Vector3d>& pts) const {
  if (!enabled() || pts.empty()) return std::nullopt;
  char buf[200];
  auto leaves = [&](const Eigen::Vector2d& p, size_t leg) {
    std::snprintf(buf, sizeof buf, "geofence: leg %zu leaves the fence at north %.1f m, east %.1f m", leg, p.x(), p.y());
    return std::string(buf);
  };
  auto climbs = [&](const Eigen::Vector3d& p, size_t leg) {
    std::snprintf(buf, sizeof buf, "geofence: leg %zu climbs to %.1f m, above the %.1f m ceiling", leg, -p.z(), max_alt_);
    return std::string(buf);
  };
  if (-pts[0].z() > max_alt_) return climbs(pts[0], 0);
  if (!inside_2d(pts[0].head<2>())) return leaves(pts[0].head<2>(), 0);
  // The first point is inside; a connected polyline that never meets the boundary stays inside.
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d a = pts[i].head<2>(), b = pts[i + 1].head<2>();
    const double x0 = std::min(a.x(), b.x()), x1 = std::max(a.x(), b.x());
    const double y0 = std::min(a.y(), b.y()), y1 = std::max(a.y(), b.y());
    std::optional<double> first;
    for (size_t k = 0, l = poly_.size() - 1; k < poly_.size(); l = k++) {
      const Eigen::Vector2d &c = poly_[l], &d = poly_[k];
      if (std::max(c.x(), d.x()) < x0 || std::min(c.x(), d.x()) > x1 || std::max(c.y(), d.y()) < y0 ||
          std::min(c.y(), d.y()) > y1)
        continue;  // bounding boxes apart
      if (auto t = meet(a, b, c, d); t && (!first || *t < *first)) first = t;
    }
    if (first) return leaves(a + (b - a) * *first, i + 1);
    if (-pts[i + 1].z() > max_alt_) return climbs(pts[i + 1], i + 1);
  }
  return std::nullopt;
}

}  // namespace kestrel::kernel
