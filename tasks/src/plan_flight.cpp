// From a Plan to the path the push-button mission flies (see plan_flight.hpp).
#include "kestrel/tasks/plan_flight.hpp"

#include <algorithm>
#include <cmath>

#include "kestrel/tasks/coverage.hpp"

namespace kestrel::tasks {

namespace {

constexpr double kHomeToleranceM = 5.0;  ///< a take-off or landing this close to home is "at home"

struct Builder {
  const Plan& plan;
  std::string source;
  gis::LocalFrame frame;
  PlanFlight f;
  std::optional<double> alt_override;
  bool ended = false;
  int survey_count = 0, structure_count = 0, waypoint_count = 0;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const { throw PlanError(source, where + ": " + what); }

  Eigen::Vector2d en(double lat, double lon) const {
    const auto e = frame.to_enu({lat, lon, 0});
    return {e.e_m, e.n_m};
  }
  Eigen::Vector2d en(const LatLon& p) const { return en(p[0], p[1]); }
  std::vector<Eigen::Vector2d> ring(const std::vector<LatLon>& pts) const {
    std::vector<Eigen::Vector2d> out;
    for (const auto& p : pts) out.push_back(en(p));
    return out;
  }

  /// Height above home of a positioned item (flat ground at home's elevation for terrain frames).
  double height_of(const SimpleItem& s, const std::string& where) const {
    double h = s.params[6].value_or(0);
    if (s.frame == mav_frame::kGlobal) h -= plan.planned_home.alt_m;
    if (!(h >= 1.0) || h > 500) fail(where, "expected a height of 1..500 m above home, got " + std::to_string(h) + " m");
    return h;
  }

  void add(const Eigen::Vector2d& p, double up) { f.path_enu_m.emplace_back(p.x(), p.y(), up); }

  void simple(const SimpleItem& s, const std::string& where) {
    if (ended && s.has_position()) fail(where, "expected no navigation after the landing or return to launch");
    switch (s.command) {
      case mav_cmd::kTakeoff: {
        if (!f.path_enu_m.empty()) fail(where, "expected the take-off before any waypoint");
        if (s.has_position() && en(*s.params[4], *s.params[5]).norm() > kHomeToleranceM)
          fail(where, "expected the take-off at the planned home (Kestrel takes off vertically from home)");
        f.takeoff_alt_m = height_of(s, where);
        break;
      }
      case mav_cmd::kWaypoint:
      case mav_cmd::kLoiterTime:
        add(en(*s.params[4], *s.params[5]), alt_override.value_or(height_of(s, where)));
        ++waypoint_count;
        break;
      case mav_cmd::kLand:
        if (s.has_position() && en(*s.params[4], *s.params[5]).norm() > kHomeToleranceM)
          fail(where, "expected the landing at the planned home (the mission lands at home)");
        ended = true;
        break;
      case mav_cmd::kReturnToLaunch:
        ended = true;
        break;
      case mav_cmd::kChangeSpeed:
        if (!speed_set) f.speed_mps = *s.params[1], speed_set = true;
        break;
      default:
        break;  // camera and mount commands: the camera is always on in the simulation
    }
  }
  bool speed_set = false;

  void survey(const SurveyItem& s, const std::string& where) {
    if (ended) fail(where, "expected no survey after the landing or return to launch");
    const double alt = alt_override.value_or(s.camera.distance_to_surface_m);
    const auto poly = ring(s.polygon);
    if (survey_count++ == 0) {
      f.survey_polygon_en = poly;
      f.survey_alt_m = alt;
      f.line_spacing_m = s.camera.adjusted_footprint_side_m;
      f.swath_m = s.camera.specs ? CameraCalc::footprint_side_m(*s.camera.specs, alt) : s.camera.adjusted_footprint_side_m;
    }
    if (!s.items.empty() && !alt_override) {
      for (size_t i = 0; i < s.items.size(); ++i) {
        const auto& it = s.items[i];
        if (it.command == mav_cmd::kWaypoint) add(en(*it.params[4], *it.params[5]), height_of(it, where + ".TransectStyleComplexItem.Items[" + std::to_string(i) + "]"));
      }
      return;
    }
    TransectOptions o;
    o.angle_deg = s.angle_deg;
    o.turnaround_m = s.turnaround_m;
    o.entry_location = s.entry_location;
    o.alternate = s.fly_alternate_transects;
    for (const auto& p : plan_transects(poly, s.camera.adjusted_footprint_side_m, o)) add(p, alt);
  }

  void structure(const StructureScanItem& s, const std::string& where) {
    if (ended) fail(where, "expected no structure scan after the landing or return to launch");
    const auto footprint = ring(s.polygon);
    if (polygon_area_m2(footprint) < 1.0) fail(where + ".polygon", "expected a structure footprint with an area");
    const auto orbit = offset_polygon(footprint, s.camera.distance_to_surface_m);
    auto alts = s.layer_alts_m();
    if (s.start_from_top) std::reverse(alts.begin(), alts.end());
    for (double a : alts)
      if (a < 1.0 || a > 500) fail(where, "expected layer heights of 1..500 m above home, got " + std::to_string(a) + " m");
    if (structure_count++ == 0) {
      f.structure_en = footprint;
      f.layer_alts_m = alts;
      f.facade_distance_m = s.camera.distance_to_surface_m;
      f.structure_bottom_m = s.scan_bottom_alt_m;
      f.structure_top_m = std::max(s.structure_height_m, s.scan_bottom_alt_m + s.layers * s.camera.adjusted_footprint_frontal_m);
      f.structure_side_m = s.camera.adjusted_footprint_side_m;
      f.structure_frontal_m = s.camera.adjusted_footprint_frontal_m;
    }
    // Enter at the entrance altitude above the first orbit vertex, orbit each layer (closed ring),
    // step to the next layer at the same vertex, leave at the entrance altitude.
    add(orbit.front(), s.entrance_alt_m);
    for (double a : alts) {
      for (const auto& p : orbit) add(p, a);
      add(orbit.front(), a);
    }
    add(orbit.front(), s.entrance_alt_m);
  }
};

bool inside(const std::vector<FenceZone>& fence, const Eigen::Vector2d& p, std::string& why) {
  bool any_inclusion = false, in_inclusion = false;
  for (size_t i = 0; i < fence.size(); ++i) {
    const auto& z = fence[i];
    if (z.inclusion) {
      any_inclusion = true;
      in_inclusion = in_inclusion || z.contains(p);
    } else if (z.contains(p)) {
      why = "enters exclusion zone " + std::to_string(i);
      return false;
    }
  }
  if (any_inclusion && !in_inclusion) {
    why = "leaves every inclusion zone";
    return false;
  }
  return true;
}

}  // namespace

bool FenceZone::contains(const Eigen::Vector2d& en) const {
  if (polygon_en.empty()) return (en - center_en).norm() <= radius_m;
  return point_in_polygon(polygon_en, en);
}

std::vector<Eigen::Vector2d> offset_polygon(const std::vector<Eigen::Vector2d>& poly, double d) {
  const size_t n = poly.size();
  double signed_area = 0;
  for (size_t i = 0; i < n; ++i) signed_area += poly[i].x() * poly[(i + 1) % n].y() - poly[(i + 1) % n].x() * poly[i].y();
  const double side = signed_area > 0 ? 1.0 : -1.0;  // outward normal is to the right of a CCW edge
  auto normal = [&](size_t i) -> Eigen::Vector2d {
    const Eigen::Vector2d e = (poly[(i + 1) % n] - poly[i]).normalized();
    return Eigen::Vector2d(e.y(), -e.x()) * side;
  };
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < n; ++i) {
    const size_t prev = (i + n - 1) % n;
    const Eigen::Vector2d n1 = normal(prev), n2 = normal(i);
    const Eigen::Vector2d bis = n1 + n2;
    const double c = bis.squaredNorm() > 1e-12 ? 2.0 / bis.squaredNorm() : 0.0;  // mitre: bis * d / (1 + cos)
    out.push_back(c > 0 ? Eigen::Vector2d(poly[i] + bis * d * c) : Eigen::Vector2d(poly[i] + n1 * d));
  }
  return out;
}

PlanFlight plan_flight(const Plan& plan, const std::string& source, std::optional<double> alt_m,
                       std::optional<double> speed_mps) {
  Builder b{plan, source, gis::LocalFrame({plan.planned_home.lat_deg, plan.planned_home.lon_deg, 0}), {}, alt_m};
  b.f.home = plan.planned_home;
  b.f.speed_mps = plan.hovers() ? plan.hover_speed_mps : plan.cruise_speed_mps;
  for (size_t i = 0; i < plan.items.size(); ++i) {
    const std::string where = "mission.items[" + std::to_string(i) + "]";
    std::visit(
        [&](const auto& it) {
          using T = std::decay_t<decltype(it)>;
          if constexpr (std::is_same_v<T, SimpleItem>) b.simple(it, where);
          else if constexpr (std::is_same_v<T, SurveyItem>) b.survey(it, where);
          else b.structure(it, where);
        },
        plan.items[i]);
  }
  PlanFlight& f = b.f;
  if (f.path_enu_m.empty()) b.fail("mission.items", "expected at least one waypoint, survey or structure scan to fly");
  if (speed_mps) f.speed_mps = *speed_mps;
  if (!(f.speed_mps >= 0.5) || f.speed_mps > 15)
    b.fail("mission", "expected a speed of 0.5..15 m/s (hoverSpeed/cruiseSpeed or DO_CHANGE_SPEED), got " + std::to_string(f.speed_mps));
  if (f.takeoff_alt_m == 0) f.takeoff_alt_m = f.path_enu_m.front().z();
  f.kind = b.structure_count ? "structure" : b.survey_count ? "survey" : "waypoints";

  for (const auto& p : plan.fence_polygons) f.fence.push_back({b.ring(p.polygon), {}, 0, p.inclusion});
  for (const auto& c : plan.fence_circles) f.fence.push_back({{}, b.en(c.center), c.radius_m, c.inclusion});
  for (const auto& r : plan.rally_points) f.rally_en.push_back(b.en(r.lat_deg, r.lon_deg));
  // The whole flight stays in the fence: home, then every leg sampled every metre, then home again.
  std::string why;
  if (!inside(f.fence, Eigen::Vector2d::Zero(), why)) b.fail("mission.plannedHomePosition", "the planned home " + why + " of the geofence");
  Eigen::Vector2d prev = Eigen::Vector2d::Zero();
  auto legs = f.path_enu_m;
  legs.emplace_back(0, 0, 0);
  for (size_t i = 0; i < legs.size(); ++i) {
    const Eigen::Vector2d p = legs[i].head<2>();
    const int steps = std::max(1, static_cast<int>(std::ceil((p - prev).norm())));
    for (int k = 1; k <= steps; ++k) {
      const Eigen::Vector2d q = prev + (p - prev) * (static_cast<double>(k) / steps);
      if (!inside(f.fence, q, why))
        b.fail("geoFence", "the planned path " + why + " (leg to path point " + std::to_string(i) + ", " +
                               std::to_string(q.x()) + " m east, " + std::to_string(q.y()) + " m north of home)");
    }
    prev = p;
  }
  return f;
}

}  // namespace kestrel::tasks
