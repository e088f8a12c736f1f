// Making and changing plans (see plan_build.hpp).
#include "kestrel/tasks/plan_build.hpp"

#include "kestrel/tasks/coverage.hpp"

namespace kestrel::tasks {

namespace {

SimpleItem nav_item(int command, const gis::LatLonAlt& p, double alt_m, bool qgc_fields) {
  SimpleItem s;
  s.command = command;
  s.frame = mav_frame::kGlobalRelativeAlt;
  s.params = {0.0, 0.0, 0.0, std::nullopt, p.lat_deg, p.lon_deg, alt_m};
  if (qgc_fields) {
    s.altitude_m = alt_m;
    s.altitude_mode = 1;
    s.has_amsl_alt_above_terrain = true;
  }
  return s;
}

}  // namespace

void expand_survey(SurveyItem& s, const gis::LatLonAlt& home) {
  const gis::LocalFrame frame({home.lat_deg, home.lon_deg, 0});
  std::vector<Eigen::Vector2d> poly;
  for (const auto& p : s.polygon) {
    const auto e = frame.to_enu({p[0], p[1], 0});
    poly.emplace_back(e.e_m, e.n_m);
  }
  TransectOptions o;
  o.angle_deg = s.angle_deg;
  o.turnaround_m = s.turnaround_m;
  o.entry_location = s.entry_location;
  o.alternate = s.fly_alternate_transects;
  const auto path = plan_transects(poly, s.camera.adjusted_footprint_side_m, o);
  s.items.clear();
  s.visual_transect_points.clear();
  for (const auto& en : path) {
    const auto g = frame.to_geodetic(gis::Enu{en.x(), en.y(), 0});
    s.items.push_back(nav_item(mav_cmd::kWaypoint, g, s.camera.distance_to_surface_m, false));
    s.visual_transect_points.push_back({g.lat_deg, g.lon_deg});
  }
  s.camera_shots = 0;  // not counted (QGC recomputes it when it opens the plan)
}

void renumber_items(Plan& plan) {
  int id = 1;
  for (auto& it : plan.items) {
    if (auto* s = std::get_if<SimpleItem>(&it)) s->do_jump_id = id++;
    else if (auto* v = std::get_if<SurveyItem>(&it))
      for (auto& n : v->items) n.do_jump_id = id++;
    else ++id;  // QGC gives a structure scan one jump id for its whole sequence
  }
}

Plan plan_from_area(const Area& area, const gis::LatLonAlt& home, const SurveySettings& st) {
  validate_area(area);
  Plan p;
  p.planned_home = home;
  p.hover_speed_mps = st.speed_mps;
  p.cruise_speed_mps = std::max(15.0, st.speed_mps);
  p.items.push_back(nav_item(mav_cmd::kTakeoff, home, st.alt_m, true));
  SurveyItem s;
  for (const auto& v : area.vertices) s.polygon.push_back({v.lat_deg, v.lon_deg});
  s.camera.distance_to_surface_m = st.alt_m;
  s.camera.adjusted_footprint_side_m = st.line_spacing_m;
  s.camera.adjusted_footprint_frontal_m = st.footprint_frontal_m;
  s.turnaround_m = st.turnaround_m;
  if (st.angle_deg) {
    s.angle_deg = *st.angle_deg;
  } else {
    const gis::LocalFrame frame({home.lat_deg, home.lon_deg, 0});
    std::vector<Eigen::Vector2d> poly;
    for (const auto& v : area.vertices) {
      const auto e = frame.to_enu({v.lat_deg, v.lon_deg, 0});
      poly.emplace_back(e.e_m, e.n_m);
    }
    s.angle_deg = lawnmower_angle_deg(poly);
  }
  expand_survey(s, home);
  p.items.emplace_back(std::move(s));
  SimpleItem rtl;
  rtl.command = mav_cmd::kReturnToLaunch;
  rtl.frame = mav_frame::kMission;
  rtl.params = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  p.items.push_back(rtl);
  renumber_items(p);
  return p;
}

void set_plan_altitude(Plan& plan, double alt_m) {
  for (auto& it : plan.items) {
    if (auto* s = std::get_if<SimpleItem>(&it)) {
      const bool positioned = s->command == mav_cmd::kWaypoint || s->command == mav_cmd::kLoiterTime ||
                              s->command == mav_cmd::kTakeoff;
      if (!positioned) continue;
      s->frame = mav_frame::kGlobalRelativeAlt;
      s->params[6] = alt_m;
      if (s->altitude_m) s->altitude_m = alt_m, s->altitude_mode = 1;
    } else if (auto* v = std::get_if<SurveyItem>(&it)) {
      v->camera.distance_to_surface_m = alt_m;
      if (const auto& sp = v->camera.specs) {  // a real camera's footprint grows with the distance
        v->camera.adjusted_footprint_side_m = CameraCalc::footprint_side_m(*sp, alt_m) * (1 - sp->side_overlap_pct / 100);
        v->camera.adjusted_footprint_frontal_m =
            CameraCalc::footprint_frontal_m(*sp, alt_m) * (1 - sp->frontal_overlap_pct / 100);
      }
      expand_survey(*v, plan.planned_home);
    }
  }
  renumber_items(plan);
}

void set_plan_speed(Plan& plan, double speed_mps) {
  if (plan.hovers()) plan.hover_speed_mps = speed_mps;
  else plan.cruise_speed_mps = speed_mps;
  for (auto& it : plan.items)
    if (auto* s = std::get_if<SimpleItem>(&it); s && s->command == mav_cmd::kChangeSpeed) s->params[1] = speed_mps;
}

}  // namespace kestrel::tasks
