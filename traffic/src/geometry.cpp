// Plane geometry of crossings for the traffic pipeline (filters.hpp): distances to polylines and
// polygon borders, inside tests, arm headings.
#include <algorithm>
#include <cmath>

#include "filters.hpp"

namespace kestrel::traffic::detail {

// Distance of (e, n) from a polyline and the along-line position of its closest point.
std::pair<double, double> to_line(const std::vector<Point2>& line, double e, double n) {
  double best = 1e300, best_s = 0, s0 = 0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double ax = line[i].e_m, ay = line[i].n_m, dx = line[i + 1].e_m - ax, dy = line[i + 1].n_m - ay;
    const double l2 = dx * dx + dy * dy, l = std::sqrt(l2);
    const double f = l2 > 0 ? std::clamp(((e - ax) * dx + (n - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    const double d = std::hypot(e - ax - f * dx, n - ay - f * dy);
    if (d < best) {
      best = d;
      best_s = s0 + f * l;
    }
    s0 += l;
  }
  return {best, best_s};
}

// Whether (e, n) lies inside a polygon (even-odd rule), and its distance from the polygon's border.
bool in_polygon(const std::vector<Point2>& poly, double e, double n) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Point2 &a = poly[i], &b = poly[j];
    if ((a.n_m > n) != (b.n_m > n) && e < a.e_m + (n - a.n_m) * (b.e_m - a.e_m) / (b.n_m - a.n_m)) inside = !inside;
  }
  return inside;
}
double to_border(const std::vector<Point2>& poly, double e, double n) {
  double best = 1e300;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const double ax = poly[j].e_m, ay = poly[j].n_m, dx = poly[i].e_m - ax, dy = poly[i].n_m - ay;
    const double l2 = dx * dx + dy * dy;
    const double f = l2 > 0 ? std::clamp(((e - ax) * dx + (n - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(e - ax - f * dx, n - ay - f * dy));
  }
  return best;
}

// Unit vector of an arm pointing away from its crossing (over its first ~20 m).
std::pair<double, double> arm_heading(const CrossingArm& a) {
  const auto& p = a.line[std::min<std::size_t>(2, a.line.size() - 1)];
  const double dx = p.e_m - a.line[0].e_m, dy = p.n_m - a.line[0].n_m, l = std::hypot(dx, dy);
  return l > 0 ? std::pair{dx / l, dy / l} : std::pair{0.0, 0.0};
}

}  // namespace kestrel::traffic::detail
