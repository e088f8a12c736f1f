// Private to the traffic pipeline: the small filters and state holders its cars and tracks are made
// of (along-road Kalman filter, confirmed and majority values, the least-squares line through a window of
// positions) and the plane geometry of crossings (traffic/src/geometry.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <utility>
#include <vector>

#include "kestrel/traffic/road_position.hpp"

namespace kestrel::traffic::detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Constant-velocity Kalman filter along the road, in the direction of travel.
struct AlongFilter {
  double x = 0, v = 0;
  double p00 = 0, p01 = 0, p11 = 0;
  double t = 0;
  bool init = false;

  void reset(double t_s, double z, double v0, double r) {
    x = z;
    v = v0;
    p00 = r;
    p01 = 0;
    p11 = v0 == 0 ? 100 : 4;
    t = t_s;
    init = true;
  }
  void predict(double t_s, double q) {
    double dt = t_s - t;
    if (dt <= 0) return;
    x += v * dt;
    double dt2 = dt * dt;
    p00 += 2 * dt * p01 + dt2 * p11 + q * dt2 * dt2 / 4;
    p01 += dt * p11 + q * dt2 * dt / 2;
    p11 += q * dt2;
    t = t_s;
  }
  double innovation(double z) const { return z - x; }
  void update(double z, double r) {
    double y = z - x, s = p00 + r;
    double k0 = p00 / s, k1 = p01 / s;
    x += k0 * y;
    v += k1 * y;
    double n00 = (1 - k0) * p00, n01 = (1 - k0) * p01, n11 = p11 - k1 * p01;
    p00 = n00;
    p01 = n01;
    p11 = n11;
  }
};

// A value that changes only after `n` consecutive samples agree on the new value.
template <class T>
struct Confirmed {
  T value{};
  T candidate{};
  int count = 0;
  double since = 0;
  bool set = false;
  /// Returns true when the confirmed value changed: the new value was seen in `n` consecutive samples
  /// spanning at least `min_s` seconds.
  bool observe(const T& raw, int n, double t_s = 0, double min_s = 0) {
    if (!set) {
      value = raw;
      set = true;
      return true;
    }
    if (raw == value) {
      count = 0;
      return false;
    }
    if (raw == candidate && count > 0) ++count;
    else {
      candidate = raw;
      count = 1;
      since = t_s;
    }
    if (count >= n && t_s - since >= min_s) {
      value = raw;
      count = 0;
      return true;
    }
    return false;
  }
};

// A value decided by majority over the samples of the last `window_s` seconds, and at least the last
// `min_votes` (at least that many votes: a track with fewer samples per window still decides).
template <class T>
struct Majority {
  T value{};
  std::deque<std::pair<double, T>> votes;
  /// Returns true when the decided value changed.
  bool observe(const T& raw, double t_s, double window_s, bool allow_change = true, std::size_t min_votes = 2) {
    votes.push_back({t_s, raw});
    while (votes.size() > min_votes && votes.front().first < t_s - window_s) votes.pop_front();
    std::size_t best = 0;
    T best_v{};
    for (const auto& [t, v] : votes) {
      std::size_t n = 0;
      for (const auto& [t2, v2] : votes) n += v2 == v;
      if (n > best) {
        best = n;
        best_v = v;
      }
    }
    if (!allow_change || best_v == value || best < min_votes || 2 * best <= votes.size()) return false;
    value = best_v;
    return true;
  }
};

struct RoadDir {
  Symbol road = kNoSymbol;
  TravelDirection dir = TravelDirection::kNone;
  bool operator==(const RoadDir&) const = default;
  std::uint64_t key() const { return (static_cast<std::uint64_t>(road) << 2) | static_cast<std::uint64_t>(dir); }
};

inline double along(const RoadPosition& p) { return p.direction == TravelDirection::kBackward ? -p.s_m : p.s_m; }

inline TravelDirection reversed(TravelDirection d) {
  return d == TravelDirection::kForward ? TravelDirection::kBackward : TravelDirection::kForward;
}

// Distance of (e, n) from a polyline and the along-line position of its closest point.
std::pair<double, double> to_line(const std::vector<Point2>& line, double e, double n);
// Whether (e, n) lies inside a polygon (even-odd rule), and its distance from the polygon's border.
bool in_polygon(const std::vector<Point2>& poly, double e, double n);
double to_border(const std::vector<Point2>& poly, double e, double n);
// Unit vector of an arm pointing away from its crossing (over its first ~20 m).
std::pair<double, double> arm_heading(const CrossingArm& a);

// The least-squares line through a window of observed positions (time, east, north), kept as running
// sums: its slope is the mean velocity over the window. Times and coordinates are taken relative to the
// first position (re-based every 30 s, the sums then recomputed) so the sums stay small.
struct LineFit {
  struct P {
    double t, e, n;
  };
  std::deque<P> pts;
  double t0 = 0, e0 = 0, n0 = 0;
  double k = 0, st = 0, stt = 0, se = 0, ste = 0, sn = 0, stn = 0;

  void clear() {
    pts.clear();
    k = st = stt = se = ste = sn = stn = 0;
  }
  void add(double t, double e, double n) {
    if (pts.empty()) {
      clear();
      t0 = t, e0 = e, n0 = n;
    }
    pts.push_back({t, e, n});
    if (t - t0 > 30) rebase();
    else acc(pts.back(), 1);
  }
  void drop_before(double t) {
    while (!pts.empty() && pts.front().t < t) {
      acc(pts.front(), -1);
      pts.pop_front();
    }
    if (pts.empty()) clear();
  }
  /// The speed of the line and the window's span; span 0 with fewer than 3 positions or a span below
  /// `min_span_s`.
  std::pair<double, double> speed(double min_span_s) const {
    if (pts.size() < 3) return {0, 0};
    const double span = pts.back().t - pts.front().t;
    const double den = k * stt - st * st;
    if (span < min_span_s || den <= 0) return {0, 0};
    return {std::hypot(k * ste - st * se, k * stn - st * sn) / den, span};
  }

 private:
  void acc(const P& p, double w) {
    const double t = p.t - t0, e = p.e - e0, n = p.n - n0;
    k += w;
    st += w * t;
    stt += w * t * t;
    se += w * e;
    ste += w * t * e;
    sn += w * n;
    stn += w * t * n;
  }
  void rebase() {
    k = st = stt = se = ste = sn = stn = 0;
    t0 = pts.front().t, e0 = pts.front().e, n0 = pts.front().n;
    for (const auto& p : pts) acc(p, 1);
  }
};

}  // namespace kestrel::traffic::detail
