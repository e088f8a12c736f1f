// Reading a QGroundControl .plan into a Plan (see plan.hpp): every key Kestrel uses is checked for its
// type and range, and an error names the file, the JSON path (mission.items[3].params[4]) and what was
// expected. JSON syntax errors carry line:column, computed from nlohmann-json's byte offset.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/tasks/plan.hpp"

namespace kestrel::tasks {

namespace {

using nlohmann::json;

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& expected) const {
    throw PlanError(source_, where + ": " + expected);
  }

  const json& member(const json& o, const std::string& key, const std::string& where) const {
    if (!o.is_object()) fail(where, "expected a JSON object");
    auto it = o.find(key);
    if (it == o.end()) fail(where, "expected the key \"" + key + "\"");
    return *it;
  }
  double number(const json& o, const std::string& key, const std::string& where) const {
    const json& v = member(o, key, where);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(where + "." + key, "expected a finite number");
    return v.get<double>();
  }
  double number_or(const json& o, const std::string& key, double fallback, const std::string& where) const {
    return o.is_object() && o.contains(key) ? number(o, key, where) : fallback;
  }
  int integer(const json& o, const std::string& key, const std::string& where) const {
    const json& v = member(o, key, where);
    if (!v.is_number_integer()) fail(where + "." + key, "expected an integer");
    return v.get<int>();
  }
  int integer_or(const json& o, const std::string& key, int fallback, const std::string& where) const {
    return o.is_object() && o.contains(key) ? integer(o, key, where) : fallback;
  }
  bool boolean_or(const json& o, const std::string& key, bool fallback, const std::string& where) const {
    if (!o.is_object() || !o.contains(key)) return fallback;
    const json& v = o[key];
    if (!v.is_boolean()) fail(where + "." + key, "expected true or false");
    return v.get<bool>();
  }
  const json& array(const json& o, const std::string& key, const std::string& where) const {
    const json& v = member(o, key, where);
    if (!v.is_array()) fail(where + "." + key, "expected an array");
    return v;
  }

  LatLon latlon(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() < 2 || !v[0].is_number() || !v[1].is_number())
      fail(where, "expected a coordinate [latitude, longitude]");
    const double lat = v[0].get<double>(), lon = v[1].get<double>();
    check_latlon(lat, lon, where);
    return {lat, lon};
  }
  void check_latlon(double lat, double lon, const std::string& where) const {
    if (!std::isfinite(lat) || !std::isfinite(lon) || lat < -90 || lat > 90 || lon < -180 || lon > 180)
      fail(where, "expected a latitude in [-90, 90] and a longitude in [-180, 180]");
  }
  std::vector<LatLon> polygon(const json& o, const std::string& key, const std::string& where) const {
    const json& ring = array(o, key, where);
    std::vector<LatLon> out;
    for (size_t i = 0; i < ring.size(); ++i)
      out.push_back(latlon(ring[i], where + "." + key + "[" + std::to_string(i) + "]"));
    if (out.size() < 3) fail(where + "." + key, "expected a polygon of at least 3 vertices");
    return out;
  }

  SimpleItem simple(const json& it, const std::string& where) const;
  CameraCalc camera(const json& o, const std::string& where) const;
  SurveyItem survey(const json& it, const std::string& where) const;
  StructureScanItem structure(const json& it, const std::string& where) const;

 private:
  std::string source_;
};

const std::set<int> kSupportedCommands = {
    mav_cmd::kWaypoint,         mav_cmd::kLoiterTime,        mav_cmd::kReturnToLaunch, mav_cmd::kLand,
    mav_cmd::kTakeoff,          mav_cmd::kChangeSpeed,       mav_cmd::kMountControl,   mav_cmd::kSetCamTriggDist,
    mav_cmd::kSetCameraMode,    mav_cmd::kImageStartCapture, mav_cmd::kImageStopCapture};
const std::set<int> kSupportedFrames = {mav_frame::kGlobal, mav_frame::kMission, mav_frame::kGlobalRelativeAlt,
                                        mav_frame::kGlobalTerrainAlt};

SimpleItem Reader::simple(const json& it, const std::string& where) const {
  SimpleItem s;
  s.command = integer(it, "command", where);
  if (!kSupportedCommands.count(s.command))
    fail(where, "unsupported command " + std::to_string(s.command) +
                    " (expected one of 16 WAYPOINT, 19 LOITER_TIME, 20 RETURN_TO_LAUNCH, 21 LAND, 22 TAKEOFF, "
                    "178 DO_CHANGE_SPEED, 205 DO_MOUNT_CONTROL, 206 DO_SET_CAM_TRIGG_DIST, 530 SET_CAMERA_MODE, "
                    "2000 IMAGE_START_CAPTURE, 2001 IMAGE_STOP_CAPTURE)");
  s.frame = integer(it, "frame", where);
  if (!kSupportedFrames.count(s.frame))
    fail(where + ".frame", "unsupported frame " + std::to_string(s.frame) +
                               " (expected 0 GLOBAL, 2 MISSION, 3 GLOBAL_RELATIVE_ALT or 10 GLOBAL_TERRAIN_ALT)");
  s.auto_continue = boolean_or(it, "autoContinue", true, where);
  s.do_jump_id = integer_or(it, "doJumpId", 0, where);
  const json& p = array(it, "params", where);
  if (p.size() != 7) fail(where + ".params", "expected 7 parameters");
  for (size_t i = 0; i < 7; ++i) {
    if (p[i].is_null()) continue;
    if (!p[i].is_number() || !std::isfinite(p[i].get<double>()))
      fail(where + ".params[" + std::to_string(i) + "]", "expected a finite number or null");
    s.params[i] = p[i].get<double>();
  }
  if (it.contains("Altitude")) {
    if (!it["Altitude"].is_null()) s.altitude_m = number(it, "Altitude", where);
  }
  if (it.contains("AltitudeMode")) s.altitude_mode = integer(it, "AltitudeMode", where);
  s.has_amsl_alt_above_terrain = it.contains("AMSLAltAboveTerrain");
  const bool navigates = s.command == mav_cmd::kWaypoint || s.command == mav_cmd::kLoiterTime ||
                         s.command == mav_cmd::kLand || s.command == mav_cmd::kTakeoff;
  if (navigates && s.frame == mav_frame::kMission)
    fail(where + ".frame", "a navigation command needs a global frame (0, 3 or 10), got 2 MISSION");
  if (s.command == mav_cmd::kWaypoint || s.command == mav_cmd::kLoiterTime) {
    if (!s.params[4] || !s.params[5] || !s.params[6])
      fail(where + ".params", "a waypoint needs latitude, longitude and altitude (params 5, 6, 7)");
  }
  if (s.params[4] && s.params[5] && s.frame != mav_frame::kMission)
    check_latlon(*s.params[4], *s.params[5], where + ".params[4..5]");
  if (s.command == mav_cmd::kChangeSpeed && !(s.params[1] && *s.params[1] > 0))
    fail(where + ".params[1]", "DO_CHANGE_SPEED needs a positive speed in m/s (param 2)");
  return s;
}

CameraCalc Reader::camera(const json& o, const std::string& where) const {
  CameraCalc c;
  if (!o.is_object()) fail(where, "expected a CameraCalc object");
  const json& name = member(o, "CameraName", where);
  if (!name.is_string()) fail(where + ".CameraName", "expected a string");
  c.camera_name = name.get<std::string>();
  c.version = integer_or(o, "version", 1, where);
  c.distance_to_surface_m = number(o, "DistanceToSurface", where);
  if (!(c.distance_to_surface_m > 0) || c.distance_to_surface_m > 1000)
    fail(where + ".DistanceToSurface", "expected a distance in (0, 1000] m");
  c.distance_to_surface_relative = boolean_or(o, "DistanceToSurfaceRelative", true, where);
  if (!c.distance_to_surface_relative)
    fail(where + ".DistanceToSurfaceRelative", "expected true (heights above home; AMSL surveys are not supported)");
  const bool manual = c.camera_name == "Manual (no camera specs)";
  if (!manual) {
    CameraCalc::Specs s;
    s.sensor_width_mm = number(o, "SensorWidth", where);
    s.sensor_height_mm = number(o, "SensorHeight", where);
    s.image_width_px = number(o, "ImageWidth", where);
    s.image_height_px = number(o, "ImageHeight", where);
    s.focal_length_mm = number(o, "FocalLength", where);
    if (!(s.sensor_width_mm > 0 && s.sensor_height_mm > 0 && s.image_width_px > 0 && s.image_height_px > 0 &&
          s.focal_length_mm > 0))
      fail(where, "expected a positive sensor size, image size and focal length");
    s.landscape = boolean_or(o, "Landscape", true, where);
    s.fixed_orientation = boolean_or(o, "FixedOrientation", false, where);
    s.min_trigger_interval_s = number_or(o, "MinTriggerInterval", 0, where);
    s.side_overlap_pct = number(o, "SideOverlap", where);
    s.frontal_overlap_pct = number(o, "FrontalOverlap", where);
    if (s.side_overlap_pct < 0 || s.side_overlap_pct >= 100 || s.frontal_overlap_pct < 0 || s.frontal_overlap_pct >= 100)
      fail(where, "expected SideOverlap and FrontalOverlap in [0, 100) %");
    s.value_set_is_distance = boolean_or(o, "ValueSetIsDistance", true, where);
    s.image_density_cm_per_px = number_or(o, "ImageDensity", 0, where);
    c.specs = s;
  }
  // QGC always writes the adjusted footprints; a hand-written file with specs may leave them out.
  if (o.contains("AdjustedFootprintSide") || manual) {
    c.adjusted_footprint_side_m = number(o, "AdjustedFootprintSide", where);
    c.adjusted_footprint_frontal_m = number(o, "AdjustedFootprintFrontal", where);
  } else {
    c.adjusted_footprint_side_m = CameraCalc::footprint_side_m(*c.specs, c.distance_to_surface_m) *
                                  (1 - c.specs->side_overlap_pct / 100);
    c.adjusted_footprint_frontal_m = CameraCalc::footprint_frontal_m(*c.specs, c.distance_to_surface_m) *
                                     (1 - c.specs->frontal_overlap_pct / 100);
  }
  if (!(c.adjusted_footprint_side_m >= 0.5) || !(c.adjusted_footprint_frontal_m >= 0.5))
    fail(where, "expected AdjustedFootprintSide and AdjustedFootprintFrontal of at least 0.5 m");
  return c;
}

SurveyItem Reader::survey(const json& it, const std::string& where) const {
  SurveyItem s;
  s.version = integer(it, "version", where);
  if (s.version != 5) fail(where + ".version", "expected survey version 5 (QGroundControl 4.x), got " + std::to_string(s.version));
  s.polygon = polygon(it, "polygon", where);
  s.angle_deg = number(it, "angle", where);
  s.entry_location = integer_or(it, "entryLocation", 0, where);
  if (s.entry_location < 0 || s.entry_location > 3) fail(where + ".entryLocation", "expected 0, 1, 2 or 3");
  s.fly_alternate_transects = boolean_or(it, "flyAlternateTransects", false, where);
  s.split_concave_polygons = boolean_or(it, "splitConcavePolygons", false, where);
  const std::string tw = where + ".TransectStyleComplexItem";
  const json& t = member(it, "TransectStyleComplexItem", where);
  s.transect_version = integer_or(t, "version", 1, tw);
  s.camera = camera(member(t, "CameraCalc", tw), tw + ".CameraCalc");
  s.turnaround_m = number(t, "TurnAroundDistance", tw);
  if (s.turnaround_m < 0 || s.turnaround_m > 500) fail(tw + ".TurnAroundDistance", "expected 0..500 m");
  s.camera_shots = integer_or(t, "CameraShots", 0, tw);
  s.camera_trigger_in_turnaround = boolean_or(t, "CameraTriggerInTurnAround", true, tw);
  s.follow_terrain = boolean_or(t, "FollowTerrain", false, tw);
  if (s.follow_terrain) fail(tw + ".FollowTerrain", "expected false (terrain following is not supported)");
  s.hover_and_capture = boolean_or(t, "HoverAndCapture", false, tw);
  s.refly_90_degrees = boolean_or(t, "Refly90Degrees", false, tw);
  if (t.contains("Items")) {
    const json& items = array(t, "Items", tw);
    for (size_t i = 0; i < items.size(); ++i) {
      const std::string w = tw + ".Items[" + std::to_string(i) + "]";
      if (items[i].value("type", "") != "SimpleItem") fail(w, "expected a SimpleItem");
      s.items.push_back(simple(items[i], w));
    }
  }
  if (t.contains("VisualTransectPoints")) {
    const json& v = array(t, "VisualTransectPoints", tw);
    for (size_t i = 0; i < v.size(); ++i)
      s.visual_transect_points.push_back(latlon(v[i], tw + ".VisualTransectPoints[" + std::to_string(i) + "]"));
  }
  return s;
}

StructureScanItem Reader::structure(const json& it, const std::string& where) const {
  StructureScanItem s;
  s.version = integer(it, "version", where);
  if (s.version != 3) fail(where + ".version", "expected StructureScan version 3, got " + std::to_string(s.version));
  s.polygon = polygon(it, "polygon", where);
  s.camera = camera(member(it, "CameraCalc", where), where + ".CameraCalc");
  s.entrance_alt_m = number(it, "EntranceAltitude", where);
  s.gimbal_pitch_deg = number_or(it, "GimbalPitch", 0, where);
  s.layers = integer(it, "Layers", where);
  if (s.layers < 1 || s.layers > 100) fail(where + ".Layers", "expected 1..100 layers");
  s.scan_bottom_alt_m = number(it, "ScanBottomAlt", where);
  s.structure_height_m = number(it, "StructureHeight", where);
  if (!(s.structure_height_m > 0) || s.scan_bottom_alt_m < 0)
    fail(where, "expected StructureHeight > 0 m and ScanBottomAlt >= 0 m");
  s.start_from_top = boolean_or(it, "StartFromTop", true, where);
  return s;
}

void line_col_of(const std::string& text, std::size_t byte, int& line, int& col) {
  line = 1, col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
}

}  // namespace

Plan parse_plan(const std::string& text, const std::string& source) {
  json d;
  try {
    d = json::parse(text);
  } catch (const json::parse_error& e) {
    int line = 0, col = 0;
    line_col_of(text, e.byte == 0 ? 0 : e.byte - 1, line, col);
    std::string what = e.what();
    if (auto p = what.find("syntax error"); p != std::string::npos) what = what.substr(p);
    throw PlanError(source, line, col, "invalid JSON: " + what);
  } catch (const json::exception& e) {  // a number beyond double's range (406), say
    throw PlanError(source, 0, 0, std::string("invalid JSON: ") + e.what());
  }
  Reader r(source);
  if (!d.is_object()) r.fail("(top level)", "expected a JSON object");
  if (!d.contains("fileType") || d["fileType"] != "Plan") r.fail("fileType", "expected \"Plan\"");
  Plan p;
  p.version = r.integer(d, "version", "(top level)");
  if (p.version != 1) r.fail("version", "expected plan version 1");
  if (d.contains("groundStation") && d["groundStation"].is_string()) p.ground_station = d["groundStation"];

  const json& m = r.member(d, "mission", "(top level)");
  p.mission_version = r.integer(m, "version", "mission");
  if (p.mission_version != 2) r.fail("mission.version", "expected mission version 2");
  p.cruise_speed_mps = r.number(m, "cruiseSpeed", "mission");
  p.hover_speed_mps = r.number(m, "hoverSpeed", "mission");
  if (!(p.cruise_speed_mps > 0) || !(p.hover_speed_mps > 0)) r.fail("mission", "expected positive cruiseSpeed and hoverSpeed");
  p.firmware_type = r.integer(m, "firmwareType", "mission");
  p.vehicle_type = r.integer(m, "vehicleType", "mission");
  p.global_plan_altitude_mode = r.integer_or(m, "globalPlanAltitudeMode", 1, "mission");
  const json& home = r.array(m, "plannedHomePosition", "mission");
  if (home.size() != 3 || !home[0].is_number() || !home[1].is_number() || !home[2].is_number())
    r.fail("mission.plannedHomePosition", "expected [latitude, longitude, altitude AMSL]");
  r.check_latlon(home[0].get<double>(), home[1].get<double>(), "mission.plannedHomePosition");
  p.planned_home = {home[0].get<double>(), home[1].get<double>(), home[2].get<double>()};
  if (!std::isfinite(p.planned_home.alt_m)) r.fail("mission.plannedHomePosition[2]", "expected a finite altitude");

  const json& items = r.array(m, "items", "mission");
  for (size_t i = 0; i < items.size(); ++i) {
    const std::string w = "mission.items[" + std::to_string(i) + "]";
    const json& it = items[i];
    const json& type = r.member(it, "type", w);
    if (type == "SimpleItem") {
      p.items.emplace_back(r.simple(it, w));
    } else if (type == "ComplexItem") {
      const json& kind = r.member(it, "complexItemType", w);
      if (kind == "survey") p.items.emplace_back(r.survey(it, w));
      else if (kind == "StructureScan") p.items.emplace_back(r.structure(it, w));
      else r.fail(w + ".complexItemType", "unsupported complex item " + kind.dump() + " (expected \"survey\" or \"StructureScan\")");
    } else {
      r.fail(w + ".type", "unknown item type " + type.dump() + " (expected \"SimpleItem\" or \"ComplexItem\")");
    }
  }

  if (d.contains("geoFence")) {
    const json& g = d["geoFence"];
    p.fence_version = r.integer_or(g, "version", 2, "geoFence");
    if (g.contains("polygons")) {
      const json& ps = r.array(g, "polygons", "geoFence");
      for (size_t i = 0; i < ps.size(); ++i) {
        const std::string w = "geoFence.polygons[" + std::to_string(i) + "]";
        FencePolygon f;
        f.polygon = r.polygon(ps[i], "polygon", w);
        f.inclusion = r.boolean_or(ps[i], "inclusion", true, w);
        f.version = r.integer_or(ps[i], "version", 1, w);
        p.fence_polygons.push_back(std::move(f));
      }
    }
    if (g.contains("circles")) {
      const json& cs = r.array(g, "circles", "geoFence");
      for (size_t i = 0; i < cs.size(); ++i) {
        const std::string w = "geoFence.circles[" + std::to_string(i) + "]";
        FenceCircle f;
        const json& c = r.member(cs[i], "circle", w);
        f.center = r.latlon(r.member(c, "center", w + ".circle"), w + ".circle.center");
        f.radius_m = r.number(c, "radius", w + ".circle");
        if (!(f.radius_m > 0)) r.fail(w + ".circle.radius", "expected a positive radius in metres");
        f.inclusion = r.boolean_or(cs[i], "inclusion", true, w);
        f.version = r.integer_or(cs[i], "version", 1, w);
        p.fence_circles.push_back(f);
      }
    }
  }
  if (d.contains("rallyPoints")) {
    const json& rp = d["rallyPoints"];
    p.rally_version = r.integer_or(rp, "version", 2, "rallyPoints");
    if (rp.contains("points")) {
      const json& pts = r.array(rp, "points", "rallyPoints");
      for (size_t i = 0; i < pts.size(); ++i) {
        const std::string w = "rallyPoints.points[" + std::to_string(i) + "]";
        if (!pts[i].is_array() || pts[i].size() != 3 || !pts[i][2].is_number())
          r.fail(w, "expected [latitude, longitude, altitude]");
        const LatLon ll = r.latlon(pts[i], w);
        p.rally_points.push_back({ll[0], ll[1], pts[i][2].get<double>()});
      }
    }
  }
  return p;
}

Plan read_plan(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw PlanError(file.string(), "cannot open the plan file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_plan(ss.str(), file.string());
}

}  // namespace kestrel::tasks
