// Geofence containment and path checks (see geofence.hpp).
#include "kestrel/kernel/failsafe/geofence.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace kestrel::kernel {

Geofence::Geofence(std::vector<Eigen::Vector2d> polygon, double max_alt_m) : poly_(std::move(polygon)), max_alt_(max_alt_m) {
  if (poly_.size() < 3) throw std::invalid_argument("a geofence polygon needs at least 3 vertices");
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
  }
  auto line_of = [&](const char* key) { return text.find(std::string("\"") + key + "\""); };
  if (!j.is_object() || !j.contains("polygon"))
    return fail("expected {\"polygon\":[[lat,lon],...],\"max_alt_m\":M}");
  const auto& poly = j["polygon"];
  if (!poly.is_array() || poly.size() < 3) return fail("'polygon' needs at least 3 [lat,lon] vertices", line_of("polygon"));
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

std::optional<std::string> Geofence::check_path(const std::vector<Eigen::Vector3d>& pts) const {
  if (!enabled()) return std::nullopt;
  char buf[200];
  auto why = [&](const Eigen::Vector3d& p, size_t leg) {
    if (-p.z() > max_alt_)
      std::snprintf(buf, sizeof buf, "geofence: leg %zu climbs to %.1f m, above the %.1f m ceiling", leg, -p.z(), max_alt_);
    else
      std::snprintf(buf, sizeof buf, "geofence: leg %zu leaves the fence at north %.1f m, east %.1f m", leg, p.x(), p.y());
    return std::string(buf);
  };
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!contains(pts[i])) return why(pts[i], i);
    if (i + 1 == pts.size()) break;
    Eigen::Vector3d d = pts[i + 1] - pts[i];
    int n = static_cast<int>(std::ceil(d.norm()));
    if (n > 200000) return std::string("geofence: a leg is too long to check (over 200 km)");
    for (int k = 1; k < n; ++k) {
      Eigen::Vector3d p = pts[i] + d * (double(k) / n);
      if (!contains(p)) return why(p, i + 1);
    }
  }
  return std::nullopt;
}

}  // namespace kestrel::kernel
