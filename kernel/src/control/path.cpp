// Blended-corner spline path and its speed profile (see path.hpp).
#include "kestrel/kernel/control/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace kestrel::kernel {

SplinePath::SplinePath(const std::vector<Eigen::Vector3d>& wps_in, const PathLimits& lim, double ds) : ds_(ds) {
  std::vector<Eigen::Vector3d> w;
  for (const auto& p : wps_in)
    if (w.empty() || (p - w.back()).norm() > 1e-3) w.push_back(p);
  if (w.size() < 2) throw std::invalid_argument("a path needs at least two distinct points");
  if (w.size() > kMaxWaypoints)
    throw std::invalid_argument("a path has at most " + std::to_string(kMaxWaypoints) + " points");
  if (!(ds_ > 0)) throw std::invalid_argument("the sample spacing must be positive");
  // Spacing: the requested one unless the path would need more than kMaxSamples. Legs and corners
  // together are at most the polyline's length; each leg takes one sample more and each corner
  // four at least, whatever the spacing.
  double polyline_m = 0;
  for (size_t i = 1; i < w.size(); ++i) polyline_m += (w[i] - w[i - 1]).norm();
  const double fixed = 5.0 * static_cast<double>(w.size()) + 2;
  ds_ = std::max(ds_, polyline_m / (static_cast<double>(kMaxSamples) - fixed));
  ds = ds_;

  // Dense polyline of the geometry: legs and Bezier corners.
  std::vector<Eigen::Vector3d> pts{w.front()};
  pts.reserve(static_cast<size_t>(polyline_m / ds) + static_cast<size_t>(fixed));
  auto line_to = [&](const Eigen::Vector3d& b) {
    Eigen::Vector3d a = pts.back();
    int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / ds)));
    for (int i = 1; i <= n; ++i) pts.push_back(a + (b - a) * (double(i) / n));
  };
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    Eigen::Vector3d din = w[i] - w[i - 1], dout = w[i + 1] - w[i];
    double lin = din.norm(), lout = dout.norm();
    din /= lin, dout /= lout;
    double d = std::min({lim.corner_blend_m, 0.45 * lin, 0.45 * lout});
    if (din.dot(dout) > 0.9999) d = 0;
    Eigen::Vector3d p0 = w[i] - din * d, p1 = w[i], p2 = w[i] + dout * d;
    line_to(p0);
    if (d > 0) {
      double approx = (p1 - p0).norm() + (p2 - p1).norm();
      int n = std::max(4, static_cast<int>(std::ceil(approx / ds)));
      for (int k = 1; k <= n; ++k) {
        double t = double(k) / n;
        pts.push_back((1 - t) * (1 - t) * p0 + 2 * (1 - t) * t * p1 + t * t * p2);
      }
    }
  }
  line_to(w.back());

  samples_.resize(pts.size());
  double s = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i > 0) s += (pts[i] - pts[i - 1]).norm();
    samples_[i].s_m = s;
    samples_[i].pos = pts[i];
  }
  for (size_t i = 0; i < pts.size(); ++i) {
    size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, pts.size() - 1);
    Eigen::Vector3d t = pts[b] - pts[a];
    samples_[i].tangent = t.norm() > 1e-12 ? Eigen::Vector3d(t.normalized()) : Eigen::Vector3d::UnitX();
  }
  for (size_t i = 1; i + 1 < pts.size(); ++i) {
    double dsum = samples_[i + 1].s_m - samples_[i - 1].s_m;
    if (dsum > 1e-9) samples_[i].curvature = (samples_[i + 1].tangent - samples_[i - 1].tangent) / dsum;
  }
  // Speed profile: curvature limit, then a backward pass for deceleration, ending at rest.
  for (auto& p : samples_) {
    double k = p.curvature.norm();
    double v = lim.cruise_speed_mps;
    if (k > 1e-6) v = std::min(v, std::sqrt(lim.lateral_accel_mps2 / k));
    p.speed_mps = std::max(std::min(v, lim.cruise_speed_mps), std::min(lim.min_speed_mps, lim.cruise_speed_mps));
  }
  samples_.back().speed_mps = 0;
  for (size_t i = samples_.size() - 1; i-- > 0;) {
    double dsi = samples_[i + 1].s_m - samples_[i].s_m;
    double vmax = std::sqrt(samples_[i + 1].speed_mps * samples_[i + 1].speed_mps + 2 * lim.long_accel_mps2 * dsi);
    samples_[i].speed_mps = std::min(samples_[i].speed_mps, vmax);
  }
}

size_t SplinePath::closest(const Eigen::Vector3d& p, size_t hint) const {
  hint = std::min(hint, samples_.size() - 1);
  size_t lo = hint > 40 ? hint - 40 : 0;
  size_t hi = std::min(samples_.size(), hint + 400);
  size_t best = hint;
  double bd = std::numeric_limits<double>::infinity();
  for (size_t i = lo; i < hi; ++i) {
    double d = (samples_[i].pos - p).squaredNorm();
    if (d < bd) bd = d, best = i;
  }
  return best;
}

Eigen::Vector3d SplinePath::at(double s) const {
  s = std::clamp(s, 0.0, length_m());
  auto it = std::lower_bound(samples_.begin(), samples_.end(), s,
                             [](const PathSample& a, double v) { return a.s_m < v; });
  if (it == samples_.begin()) return it->pos;
  auto prev = it - 1;
  double span = it->s_m - prev->s_m;
  double f = span > 0 ? (s - prev->s_m) / span : 0;
  return prev->pos + (it->pos - prev->pos) * f;
}

double SplinePath::distance_to(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < samples_.size(); ++i) {
    Eigen::Vector3d a = samples_[i].pos, ab = samples_[i + 1].pos - a;
    double L = ab.squaredNorm();
    double t = L > 0 ? std::clamp((p - a).dot(ab) / L, 0.0, 1.0) : 0;
    best = std::min(best, (a + ab * t - p).norm());
  }
  return best;
}

}  // namespace kestrel::kernel
