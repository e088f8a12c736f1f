// Lawnmower coverage planning and coverage analysis (see coverage.hpp).
#include "kestrel/tasks/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace kestrel::tasks {

double CameraFootprint::swath_width_m(double alt_m) const {
  return 2.0 * alt_m * std::tan(fov_across_deg * std::numbers::pi / 360.0);
}

double CameraFootprint::line_spacing_m(double alt_m) const {
  return swath_width_m(alt_m) * (1.0 - std::clamp(overlap, 0.0, 0.9));
}

double polygon_area_m2(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return std::abs(a) / 2;
}

double distance_to_polygon_m(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  double best = INFINITY;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i], ab = poly[(i + 1) % poly.size()] - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + ab * t - p).norm());
  }
  return best;
}

bool point_in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

namespace {

using Segment = std::pair<Eigen::Vector2d, Eigen::Vector2d>;

/// Lines along `u` across the polygon, spread evenly (never wider apart than `spacing_m`), the first
/// and last half a step inside; each spans its outermost crossings with the boundary. Ordered by
/// their offset along v = u rotated +90 degrees; each runs in +u.
std::vector<Segment> transect_segments(const std::vector<Eigen::Vector2d>& poly, double spacing_m,
                                       const Eigen::Vector2d& u) {
  if (poly.size() < 3) throw std::invalid_argument("lawnmower: polygon needs at least 3 vertices");
  if (!(spacing_m > 0)) throw std::invalid_argument("lawnmower: spacing must be positive");
  const Eigen::Vector2d v(-u.y(), u.x());
  double vmin = INFINITY, vmax = -INFINITY;
  for (const auto& p : poly) {
    vmin = std::min(vmin, p.dot(v));
    vmax = std::max(vmax, p.dot(v));
  }
  double width = vmax - vmin;
  int lines = std::max(1, static_cast<int>(std::ceil(width / spacing_m - 1e-9)));
  double step = width / lines;
  std::vector<Segment> segments;
  for (int k = 0; k < lines; ++k) {
    double c = vmin + step * (k + 0.5);
    double tmin = INFINITY, tmax = -INFINITY;
    for (size_t i = 0; i < poly.size(); ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % poly.size()];
      double da = a.dot(v) - c, db = b.dot(v) - c;
      if ((da < 0) == (db < 0) || da == db) continue;
      Eigen::Vector2d x = a + (b - a) * (da / (da - db));
      tmin = std::min(tmin, x.dot(u));
      tmax = std::max(tmax, x.dot(u));
    }
    if (tmin < tmax) segments.push_back({u * tmin + v * c, u * tmax + v * c});
  }
  return segments;
}

std::vector<Eigen::Vector2d> boustrophedon(std::vector<Segment> segments, bool flip) {
  std::vector<Eigen::Vector2d> path;
  for (auto& [a, b] : segments) {
    if (flip) std::swap(a, b);
    path.push_back(a);
    path.push_back(b);
    flip = !flip;
  }
  return path;
}

}  // namespace

std::vector<Eigen::Vector2d> plan_lawnmower(const std::vector<Eigen::Vector2d>& poly, double spacing_m,
                                            const Eigen::Vector2d& start_en) {
  if (poly.size() < 3) throw std::invalid_argument("lawnmower: polygon needs at least 3 vertices");
  // Sweep lines parallel to the longest edge: fewest turns for typical fields.
  size_t best = 0;
  double best_len = -1;
  for (size_t i = 0; i < poly.size(); ++i) {
    double len = (poly[(i + 1) % poly.size()] - poly[i]).norm();
    if (len > best_len) best_len = len, best = i;
  }
  const Eigen::Vector2d u = (poly[(best + 1) % poly.size()] - poly[best]).normalized();
  auto segments = transect_segments(poly, spacing_m, u);
  if (segments.empty()) return {};

  // Start from the corner of the pattern nearest the start point, then alternate.
  auto nearest_end = [&](const Segment& seg) {
    return std::min((seg.first - start_en).norm(), (seg.second - start_en).norm());
  };
  if (nearest_end(segments.back()) < nearest_end(segments.front())) std::reverse(segments.begin(), segments.end());
  bool flip = (segments.front().second - start_en).norm() < (segments.front().first - start_en).norm();
  return boustrophedon(std::move(segments), flip);
}

double lawnmower_angle_deg(const std::vector<Eigen::Vector2d>& poly) {
  size_t best = 0;
  double best_len = -1;
  for (size_t i = 0; i < poly.size(); ++i) {
    double len = (poly[(i + 1) % poly.size()] - poly[i]).norm();
    if (len > best_len) best_len = len, best = i;
  }
  const Eigen::Vector2d d = poly[(best + 1) % poly.size()] - poly[best];
  double a = std::atan2(d.x(), d.y()) * 180.0 / std::numbers::pi;  // clockwise from north
  a = std::fmod(a + 360.0, 180.0);
  return a;
}

std::vector<Eigen::Vector2d> plan_transects(const std::vector<Eigen::Vector2d>& poly, double spacing_m,
                                            const TransectOptions& o) {
  if (!std::isfinite(o.angle_deg)) throw std::invalid_argument("transects: the angle must be finite");
  if (o.turnaround_m < 0) throw std::invalid_argument("transects: the turnaround distance must be >= 0");
  if (o.entry_location < 0 || o.entry_location > 3) throw std::invalid_argument("transects: entry location is 0..3");
  const double a = o.angle_deg * std::numbers::pi / 180.0;
  const Eigen::Vector2d u(std::sin(a), std::cos(a));  // east, north
  auto segments = transect_segments(poly, spacing_m, u);
  for (auto& [p, q] : segments) p -= u * o.turnaround_m, q += u * o.turnaround_m;
  if (o.entry_location & 2) std::reverse(segments.begin(), segments.end());
  if (o.alternate && segments.size() > 2) {
    // Every other transect out, the skipped ones on the way back: turns twice as wide, none tight.
    std::vector<Segment> order;
    for (size_t i = 0; i < segments.size(); i += 2) order.push_back(segments[i]);
    for (size_t i = (segments.size() % 2 == 0 ? segments.size() - 1 : segments.size() - 2);; i -= 2) {
      order.push_back(segments[i]);
      if (i < 2) break;
    }
    segments = std::move(order);
  }
  return boustrophedon(std::move(segments), (o.entry_location & 1) != 0);
}

double coverage_fraction(const std::vector<Eigen::Vector2d>& poly, const std::vector<Eigen::Vector2d>& path,
                         double swath_width_m, double cell_m) {
  return coverage_fraction(poly, std::vector<SwathPath>{{path, swath_width_m}}, cell_m);
}

double coverage_fraction(const std::vector<Eigen::Vector2d>& poly, const std::vector<SwathPath>& paths,
                         double cell_m) {
  if (poly.size() < 3 || !(cell_m > 0)) return 0;
  Eigen::Vector2d lo = poly.front(), hi = poly.front();
  for (const auto& p : poly) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_m));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_m));
  if (nx <= 0 || ny <= 0 || static_cast<double>(nx) * ny > 4e8) return 0;
  auto centre = [&](int ix, int iy) { return Eigen::Vector2d(lo + Eigen::Vector2d((ix + 0.5) * cell_m, (iy + 0.5) * cell_m)); };
  // A cell counts when its centre is inside the polygon and within half a swath of some segment of a
  // path. Each segment marks the cells of its bounding box grown by half its swath (cost: the
  // segments' swept cells, not cells x segments).
  std::vector<unsigned char> seen(static_cast<size_t>(nx) * ny, 0);
  for (const auto& sp : paths) {
    const double half = sp.swath_width_m / 2;
    if (!(half > 0)) continue;
    for (size_t i = 0; i + 1 < sp.path_en.size(); ++i) {
      const Eigen::Vector2d a = sp.path_en[i], ab = sp.path_en[i + 1] - a;
      const double l2 = ab.squaredNorm();
      const Eigen::Vector2d bl = a.cwiseMin(a + ab) - Eigen::Vector2d(half, half) - lo;
      const Eigen::Vector2d tr = a.cwiseMax(a + ab) + Eigen::Vector2d(half, half) - lo;
      const int x0 = std::max(0, static_cast<int>(std::floor(bl.x() / cell_m - 0.5)));
      const int x1 = std::min(nx - 1, static_cast<int>(std::ceil(tr.x() / cell_m)));
      const int y0 = std::max(0, static_cast<int>(std::floor(bl.y() / cell_m - 0.5)));
      const int y1 = std::min(ny - 1, static_cast<int>(std::ceil(tr.y() / cell_m)));
      for (int iy = y0; iy <= y1; ++iy)
        for (int ix = x0; ix <= x1; ++ix) {
          unsigned char& s = seen[static_cast<size_t>(iy) * nx + ix];
          if (s) continue;
          const Eigen::Vector2d c = centre(ix, iy);
          const double t = l2 > 0 ? std::clamp((c - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
          if ((a + ab * t - c).norm() <= half) s = 1;
        }
    }
  }
  long inside = 0, covered = 0;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      if (!point_in_polygon(poly, centre(ix, iy))) continue;
      ++inside;
      covered += seen[static_cast<size_t>(iy) * nx + ix];
    }
  return inside ? static_cast<double>(covered) / inside : 0;
}

}  // namespace kestrel::tasks
