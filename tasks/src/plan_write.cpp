// Writing a Plan as QGroundControl writes it (see plan.hpp), and the Plan model's small computations:
// camera footprints from specs, structure-scan layer heights.
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/tasks/plan.hpp"

namespace kestrel::tasks {

bool SimpleItem::has_position() const {
  return frame != mav_frame::kMission && params[4] && params[5] && (*params[4] != 0 || *params[5] != 0);
}

double CameraCalc::footprint_side_m(const Specs& s, double distance_m) {
  const double sensor_mm = s.landscape ? s.sensor_width_mm : s.sensor_height_mm;
  return sensor_mm * distance_m / s.focal_length_mm;
}

double CameraCalc::footprint_frontal_m(const Specs& s, double distance_m) {
  const double sensor_mm = s.landscape ? s.sensor_height_mm : s.sensor_width_mm;
  return sensor_mm * distance_m / s.focal_length_mm;
}

std::vector<double> StructureScanItem::layer_alts_m() const {
  std::vector<double> alts;
  const double step = camera.adjusted_footprint_frontal_m;
  for (int i = 0; i < layers; ++i) alts.push_back(scan_bottom_alt_m + step / 2 + i * step);
  return alts;
}

bool Plan::hovers() const {
  // MAV_TYPE: 1 fixed wing, 19-25 VTOL (fly at cruise speed); everything else hovers.
  return !(vehicle_type == 1 || (vehicle_type >= 19 && vehicle_type <= 25));
}

int Plan::first_survey() const {
  for (size_t i = 0; i < items.size(); ++i)
    if (std::holds_alternative<SurveyItem>(items[i])) return static_cast<int>(i);
  return -1;
}

namespace {

using nlohmann::json;

json ring(const std::vector<LatLon>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({p[0], p[1]});
  return a;
}

json to_json(const SimpleItem& s) {
  json j;
  j["autoContinue"] = s.auto_continue;
  j["command"] = s.command;
  j["doJumpId"] = s.do_jump_id;
  j["frame"] = s.frame;
  json p = json::array();
  for (const auto& v : s.params) p.push_back(v ? json(*v) : json(nullptr));
  j["params"] = p;
  j["type"] = "SimpleItem";
  if (s.altitude_m) j["Altitude"] = *s.altitude_m;
  if (s.altitude_mode) j["AltitudeMode"] = *s.altitude_mode;
  if (s.has_amsl_alt_above_terrain) j["AMSLAltAboveTerrain"] = nullptr;
  return j;
}

json to_json(const CameraCalc& c) {
  json j;
  j["CameraName"] = c.camera_name;
  j["DistanceToSurface"] = c.distance_to_surface_m;
  j["DistanceToSurfaceRelative"] = c.distance_to_surface_relative;
  j["AdjustedFootprintSide"] = c.adjusted_footprint_side_m;
  j["AdjustedFootprintFrontal"] = c.adjusted_footprint_frontal_m;
  j["version"] = c.version;
  if (c.specs) {
    const auto& s = *c.specs;
    j["SensorWidth"] = s.sensor_width_mm;
    j["SensorHeight"] = s.sensor_height_mm;
    j["ImageWidth"] = s.image_width_px;
    j["ImageHeight"] = s.image_height_px;
    j["FocalLength"] = s.focal_length_mm;
    j["Landscape"] = s.landscape;
    j["FixedOrientation"] = s.fixed_orientation;
    j["MinTriggerInterval"] = s.min_trigger_interval_s;
    j["SideOverlap"] = s.side_overlap_pct;
    j["FrontalOverlap"] = s.frontal_overlap_pct;
    j["ValueSetIsDistance"] = s.value_set_is_distance;
    j["ImageDensity"] = s.image_density_cm_per_px;
  }
  return j;
}

json to_json(const SurveyItem& s) {
  json t;
  t["CameraCalc"] = to_json(s.camera);
  t["CameraShots"] = s.camera_shots;
  t["CameraTriggerInTurnAround"] = s.camera_trigger_in_turnaround;
  t["FollowTerrain"] = s.follow_terrain;
  t["HoverAndCapture"] = s.hover_and_capture;
  json items = json::array();
  for (const auto& it : s.items) items.push_back(to_json(it));
  t["Items"] = items;
  t["Refly90Degrees"] = s.refly_90_degrees;
  t["TurnAroundDistance"] = s.turnaround_m;
  t["VisualTransectPoints"] = ring(s.visual_transect_points);
  t["version"] = s.transect_version;
  json j;
  j["TransectStyleComplexItem"] = t;
  j["angle"] = s.angle_deg;
  j["complexItemType"] = "survey";
  j["entryLocation"] = s.entry_location;
  j["flyAlternateTransects"] = s.fly_alternate_transects;
  j["polygon"] = ring(s.polygon);
  j["splitConcavePolygons"] = s.split_concave_polygons;
  j["type"] = "ComplexItem";
  j["version"] = s.version;
  return j;
}

json to_json(const StructureScanItem& s) {
  json j;
  j["CameraCalc"] = to_json(s.camera);
  j["EntranceAltitude"] = s.entrance_alt_m;
  j["GimbalPitch"] = s.gimbal_pitch_deg;
  j["Layers"] = s.layers;
  j["ScanBottomAlt"] = s.scan_bottom_alt_m;
  j["StartFromTop"] = s.start_from_top;
  j["StructureHeight"] = s.structure_height_m;
  j["complexItemType"] = "StructureScan";
  j["polygon"] = ring(s.polygon);
  j["type"] = "ComplexItem";
  j["version"] = s.version;
  return j;
}

}  // namespace

std::string plan_to_string(const Plan& p) {
  json m;
  m["cruiseSpeed"] = p.cruise_speed_mps;
  m["firmwareType"] = p.firmware_type;
  m["globalPlanAltitudeMode"] = p.global_plan_altitude_mode;
  m["hoverSpeed"] = p.hover_speed_mps;
  json items = json::array();
  for (const auto& it : p.items) std::visit([&](const auto& x) { items.push_back(to_json(x)); }, it);
  m["items"] = items;
  m["plannedHomePosition"] = {p.planned_home.lat_deg, p.planned_home.lon_deg, p.planned_home.alt_m};
  m["vehicleType"] = p.vehicle_type;
  m["version"] = p.mission_version;

  json polygons = json::array(), circles = json::array();
  for (const auto& f : p.fence_polygons)
    polygons.push_back({{"inclusion", f.inclusion}, {"polygon", ring(f.polygon)}, {"version", f.version}});
  for (const auto& c : p.fence_circles)
    circles.push_back({{"circle", {{"center", {c.center[0], c.center[1]}}, {"radius", c.radius_m}}},
                       {"inclusion", c.inclusion},
                       {"version", c.version}});
  json rally = json::array();
  for (const auto& r : p.rally_points) rally.push_back({r.lat_deg, r.lon_deg, r.alt_m});

  json d;
  d["fileType"] = "Plan";
  d["geoFence"] = {{"circles", circles}, {"polygons", polygons}, {"version", p.fence_version}};
  d["groundStation"] = p.ground_station;
  d["mission"] = m;
  d["rallyPoints"] = {{"points", rally}, {"version", p.rally_version}};
  d["version"] = p.version;
  return d.dump(4) + "\n";
}

void write_plan(const Plan& plan, const std::filesystem::path& file) {
  core::write_file_atomic(file, plan_to_string(plan));
}

}  // namespace kestrel::tasks
