// Search and rescue, planning: checking the scene against the mission, partitioning the area among
// the UAVs by sweep rate (eq. 2.1-2.2 for the usable swath), each part's transects from its pad.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "kestrel/core/input_error.hpp"
#include "kestrel/tasks/sar.hpp"
#include "sar_internal.hpp"

namespace kestrel::tasks {

namespace {

using core::InputError;

/// The polygon's part with lo <= p.v <= hi (Sutherland-Hodgman against two half-planes).
std::vector<Eigen::Vector2d> clip_band(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& v, double lo,
                                       double hi) {
  auto clip = [&](const std::vector<Eigen::Vector2d>& in, double sign, double c) {
    std::vector<Eigen::Vector2d> out;
    for (size_t i = 0; i < in.size(); ++i) {
      const Eigen::Vector2d& a = in[i];
      const Eigen::Vector2d& b = in[(i + 1) % in.size()];
      const double da = sign * (a.dot(v) - c), db = sign * (b.dot(v) - c);
      if (da >= 0) out.push_back(a);
      if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
    }
    return out;
  };
  auto r = clip(poly, 1, lo);
  return r.size() < 3 ? r : clip(r, -1, hi);
}

}  // namespace

std::vector<Eigen::Vector2d> zone_polygon_en(const SarFenceZone& z, const gis::LatLonAlt& at) {
  const gis::LocalFrame f(at);
  std::vector<Eigen::Vector2d> out;
  if (!z.polygon.empty()) {
    for (const auto& v : z.polygon) {
      const auto e = f.to_enu(gis::LatLonAlt{v.lat_deg, v.lon_deg, at.alt_m});
      out.emplace_back(e.e_m, e.n_m);
    }
    return out;
  }
  const auto c = f.to_enu(gis::LatLonAlt{z.centre.lat_deg, z.centre.lon_deg, at.alt_m});
  for (int k = 0; k < 64; ++k) {  // the circle as a 64-gon through its outline
    const double t = 2 * std::numbers::pi * k / 64;
    out.emplace_back(c.e_m + z.radius_m * std::sin(t), c.n_m + z.radius_m * std::cos(t));
  }
  return out;
}

bool inside_zone(const SarFenceZone& z, double lat, double lon) {
  const gis::LatLonAlt at{lat, lon, 0};
  if (z.polygon.empty()) {
    const gis::LocalFrame f(at);
    const auto c = f.to_enu(gis::LatLonAlt{z.centre.lat_deg, z.centre.lon_deg, 0});
    return std::hypot(c.e_m, c.n_m) <= z.radius_m;
  }
  return point_in_polygon(zone_polygon_en(z, at), Eigen::Vector2d::Zero());
}

double sar_usable_swath_m(const SarConfig& c, double alt_m) {
  // Eq. 2.1: the footprint 2 h tan(alpha / 2); eq. 2.2 turned round: an object of S_w metres covers
  // S_img = S_w w / FOV pixels, so FOV may be at most S_w w / S_min.
  const double footprint = c.mission.camera.swath_width_m(alt_m);
  const double resolvable = c.min_object_m * c.image_width_px / c.min_object_px;
  return std::min(footprint, resolvable);
}

double sar_max_height_m(const SarConfig& c) {
  // Eq. 2.2 for the height: FOV = S_w w / S_min, eq. 2.1: h = FOV / (2 tan(alpha / 2)).
  const double fov = c.min_object_m * c.image_width_px / c.min_object_px;
  return fov / (2 * std::tan(c.mission.camera.fov_across_deg * std::numbers::pi / 360));
}

double sar_layer_alt_m(const SarConfig& c, int uav) {
  double base = c.mission.alt_m;
  if (c.fit_layers) base = std::max(10.0, std::min(base, sar_max_height_m(c) - (c.uavs - 1) * c.layer_step_m));
  return base + uav * c.layer_step_m;
}

Area scene_area(const SarScene& s, double margin_m) {
  const gis::LocalFrame frame(s.origin);
  double e0 = INFINITY, e1 = -INFINITY, n0 = INFINITY, n1 = -INFINITY;
  auto grow = [&](double lat, double lon) {
    const auto e = frame.to_enu(gis::LatLonAlt{lat, lon, s.origin.alt_m});
    e0 = std::min(e0, e.e_m), e1 = std::max(e1, e.e_m), n0 = std::min(n0, e.n_m), n1 = std::max(n1, e.n_m);
  };
  for (const auto& b : s.bodies) grow(b.lat_deg, b.lon_deg);
  for (const auto& d : s.distractors) grow(d.lat_deg, d.lon_deg);
  if (!std::isfinite(e0)) e0 = n0 = -50, e1 = n1 = 50;  // nothing placed: 100 m around the origin
  Area a;
  for (auto [e, n] : {std::pair{e0 - margin_m, n0 - margin_m}, {e1 + margin_m, n0 - margin_m},
                      {e1 + margin_m, n1 + margin_m}, {e0 - margin_m, n1 + margin_m}})
    a.vertices.push_back(frame.to_geodetic(gis::Enu{e, n, 0}));
  a.source = s.source + " (its bodies and distractors, " + std::to_string(static_cast<int>(margin_m)) + " m around)";
  return a;
}

void validate_sar(const SarConfig& c) {
  const SarScene& s = c.scene;
  if (c.uavs < 1 || c.uavs > 8) throw InputError("--uavs", "expected 1 to 8 UAVs, got " + std::to_string(c.uavs));
  if (static_cast<int>(s.pads.size()) < c.uavs)
    throw InputError(s.source, "pads: " + std::to_string(c.uavs) + " UAVs need " + std::to_string(c.uavs) +
                                   " pads (UAV i takes off from and lands on pad i), the scene has " +
                                   std::to_string(s.pads.size()));
  validate_area(c.mission.area);
  const gis::LocalFrame frame(s.origin);
  std::vector<Eigen::Vector2d> area;
  for (const auto& v : c.mission.area.vertices) {
    const auto e = frame.to_enu(v);
    area.emplace_back(e.e_m, e.n_m);
  }
  for (int i = 0; i < c.uavs; ++i) {
    const SarPad& p = pad_of(s, i);
    const auto e = frame.to_enu(gis::LatLonAlt{p.lat_deg, p.lon_deg, s.origin.alt_m});
    const Eigen::Vector2d pe(e.e_m, e.n_m);
    const std::string item = "pads[uav " + std::to_string(i) + "]";
    if (!point_in_polygon(area, pe) && distance_to_polygon_m(area, pe) > 2000)
      throw InputError(s.source, item + ": expected a pad within 2 km of the area, it is " +
                                     std::to_string(static_cast<int>(distance_to_polygon_m(area, pe))) + " m away");
    bool included = false, any_inclusion = false;
    for (size_t z = 0; z < c.fence.size(); ++z) {
      const bool in = inside_zone(c.fence[z], p.lat_deg, p.lon_deg);
      if (c.fence[z].inclusion) any_inclusion = true, included = included || in;
      else if (in)
        throw InputError(s.source, item + ": expected the pad outside the plan's exclusion zone " + std::to_string(z));
    }
    if (any_inclusion && !included)
      throw InputError(s.source, item + ": expected the pad inside the plan's geofence (it is outside every inclusion zone)");
    for (int j = 0; j < i; ++j) {
      const SarPad& q = pad_of(s, j);
      const auto f = frame.to_enu(gis::LatLonAlt{q.lat_deg, q.lon_deg, s.origin.alt_m});
      const double d = std::hypot(f.e_m - e.e_m, f.n_m - e.n_m);
      if (d < c.min_separation_m)
        throw InputError(s.source, item + ": expected pads at least " + std::to_string(int(c.min_separation_m)) +
                                       " m apart (the UAVs' separation), it is " + std::to_string(d).substr(0, 4) +
                                       " m from the pad of UAV " + std::to_string(j));
    }
  }
}

std::vector<SarUav> plan_sar(const SarConfig& c) {
  const SarScene& s = c.scene;
  const gis::LocalFrame frame(s.origin);
  std::vector<Eigen::Vector2d> area;
  for (const auto& v : c.mission.area.vertices) {
    const auto e = frame.to_enu(v);
    area.emplace_back(e.e_m, e.n_m);
  }
  // Transects along the area's longest edge; the parts are bands across them (cut parallel to the
  // transects), each as large as its UAV's share of the total sweep rate.
  const double angle = lawnmower_angle_deg(area);
  const double a = angle * std::numbers::pi / 180;
  const Eigen::Vector2d v(std::cos(a), -std::sin(a));  // across the transects
  std::vector<SarUav> uavs(c.uavs);
  std::vector<Eigen::Vector2d> pads(c.uavs);
  double total_rate = 0;
  for (int i = 0; i < c.uavs; ++i) {
    SarUav& u = uavs[i];
    u.id = i;
    u.scan_alt_m = sar_layer_alt_m(c, i);
    u.speed_mps = c.mission.scan_speed_mps;
    u.swath_m = sar_usable_swath_m(c, u.scan_alt_m);
    u.line_spacing_m = u.swath_m * (1 - c.mission.camera.overlap);
    u.sweep_rate_m2ps = u.speed_mps * u.line_spacing_m;
    total_rate += u.sweep_rate_m2ps;
    const SarPad& p = pad_of(s, i);
    const auto e = frame.to_enu(gis::LatLonAlt{p.lat_deg, p.lon_deg, s.origin.alt_m});
    pads[i] = {e.e_m, e.n_m};
  }
  std::vector<int> order(c.uavs);
  for (int i = 0; i < c.uavs; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return pads[x].dot(v) < pads[y].dot(v); });
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : area) lo = std::min(lo, p.dot(v)), hi = std::max(hi, p.dot(v));
  const double total_area = polygon_area_m2(area);
  double cut = lo, share = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    SarUav& u = uavs[order[k]];
    share += u.sweep_rate_m2ps / total_rate;
    double next = hi;
    if (k + 1 < order.size()) {  // bisect the cut where the bands below hold `share` of the area
      double a0 = cut, a1 = hi;
      for (int it = 0; it < 60; ++it) {
        const double mid = (a0 + a1) / 2;
        const auto band = clip_band(area, v, lo - 1, mid);
        (band.size() >= 3 ? polygon_area_m2(band) : 0.0) < share * total_area ? a0 = mid : a1 = mid;
      }
      next = (a0 + a1) / 2;
    }
    u.part_en = clip_band(area, v, cut, next);
    cut = next;
    if (u.part_en.size() < 3) continue;
    // Enter at the transect end nearest the pad.
    std::vector<Eigen::Vector2d> best;
    for (int entry = 0; entry < 4; ++entry) {
      TransectOptions o;
      o.angle_deg = angle, o.entry_location = entry;
      auto path = plan_transects(u.part_en, u.line_spacing_m, o);
      if (best.empty() || (!path.empty() && (path.front() - pads[u.id]).norm() < (best.front() - pads[u.id]).norm()))
        best = std::move(path);
    }
    u.flight.scan_path_en = std::move(best);  // scene frame here; run_sar_mission moves it to the pad's
  }
  return uavs;
}

SarScene default_sar_scene() {
  SarScene s = random_sar_scene(1);
  s.source = "built-in search-and-rescue scene (random scene 1)";
  return s;
}

}  // namespace kestrel::tasks
