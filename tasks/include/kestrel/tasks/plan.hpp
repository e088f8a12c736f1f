// A QGroundControl mission plan (`.plan`, fileType "Plan", mission version 2, geoFence version 2,
// rallyPoints version 2) as a value: the planned home, the mission items in order — simple MAVLink
// items (take-off, waypoints, land, return to launch, speed and camera commands), survey complex
// items (polygon, transect angle, CameraCalc, turnaround, entry location, alternate transects and the
// transects QGC expanded) and structure scans (structure polygon, layers, camera) —, the geofence
// (inclusion and exclusion polygons and circles) and the rally points. `read_plan` accepts only what
// Kestrel can fly or knowingly ignore and throws PlanError (a core::InputError) naming the file, the
// line:column for JSON syntax, the item index and what was expected. `write_plan` gives back a file
// QGroundControl opens; reading it again gives the same Plan, and the same Plan gives the same bytes.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/geodesy.hpp"

namespace kestrel::tasks {

struct PlanError : core::InputError {
  using core::InputError::InputError;
};

/// MAVLink commands Kestrel reads (MAV_CMD_*). Navigation ones move the vehicle; the others are kept
/// in the plan and written back, and the camera ones are honoured as "the camera is on".
namespace mav_cmd {
inline constexpr int kWaypoint = 16, kLoiterTime = 19, kReturnToLaunch = 20, kLand = 21, kTakeoff = 22,
                     kChangeSpeed = 178, kMountControl = 205, kSetCamTriggDist = 206, kSetCameraMode = 530,
                     kImageStartCapture = 2000, kImageStopCapture = 2001;
}
/// MAVLink frames (MAV_FRAME_*): altitude above mean sea level, above home, above terrain, none.
namespace mav_frame {
inline constexpr int kGlobal = 0, kMission = 2, kGlobalRelativeAlt = 3, kGlobalTerrainAlt = 10;
}

/// One MAVLink mission item. `params[i]` nullopt is QGC's `null` (param unused).
struct SimpleItem {
  int command = mav_cmd::kWaypoint;
  int frame = mav_frame::kGlobalRelativeAlt;
  bool auto_continue = true;
  int do_jump_id = 0;
  std::array<std::optional<double>, 7> params{};
  // QGC's own fields on items it created itself (absent in items nested in complex items).
  std::optional<double> altitude_m;    ///< "Altitude"
  std::optional<int> altitude_mode;    ///< "AltitudeMode": 0 mixed, 1 relative, 2 AMSL, 3 above terrain (calc), 4 terrain frame
  bool has_amsl_alt_above_terrain = false;  ///< "AMSLAltAboveTerrain" key present (always null when QGC writes it)
  bool operator==(const SimpleItem&) const = default;

  bool has_position() const;  ///< a navigation item at a latitude/longitude (params 5, 6)
};

/// QGC's CameraCalc: either a camera (sensor, image, focal length) with overlaps, or a footprint given
/// directly ("Manual (no camera specs)"). The adjusted footprints are the spacing between lines (side)
/// and between shots (frontal), overlaps already applied.
struct CameraCalc {
  std::string camera_name = "Manual (no camera specs)";
  double distance_to_surface_m = 50;
  bool distance_to_surface_relative = true;
  double adjusted_footprint_side_m = 25;
  double adjusted_footprint_frontal_m = 25;
  struct Specs {
    double sensor_width_mm = 0, sensor_height_mm = 0;
    double image_width_px = 0, image_height_px = 0;
    double focal_length_mm = 0;
    bool landscape = true, fixed_orientation = false;
    double min_trigger_interval_s = 0;
    double side_overlap_pct = 70, frontal_overlap_pct = 70;
    bool value_set_is_distance = true;
    double image_density_cm_per_px = 0;
    bool operator==(const Specs&) const = default;
  };
  std::optional<Specs> specs;  ///< absent for a manual camera
  int version = 1;
  bool operator==(const CameraCalc&) const = default;

  bool manual() const { return !specs; }
  /// Footprint across (side) and along (frontal) track at `distance_m`, before overlap, from the specs.
  static double footprint_side_m(const Specs& s, double distance_m);
  static double footprint_frontal_m(const Specs& s, double distance_m);
};

/// A point as a plan holds it (comparable, unlike gis::LatLonAlt).
struct GeoPoint {
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  GeoPoint() = default;
  GeoPoint(double lat, double lon, double alt) : lat_deg(lat), lon_deg(lon), alt_m(alt) {}
  GeoPoint(const gis::LatLonAlt& p) : lat_deg(p.lat_deg), lon_deg(p.lon_deg), alt_m(p.alt_m) {}  // NOLINT: implicit
  operator gis::LatLonAlt() const { return {lat_deg, lon_deg, alt_m}; }                          // NOLINT: implicit
  bool operator==(const GeoPoint&) const = default;
};

using LatLon = std::array<double, 2>;  ///< [lat_deg, lon_deg] as QGC writes coordinates

struct SurveyItem {
  std::vector<LatLon> polygon;
  double angle_deg = 0;              ///< transect direction, degrees clockwise from north
  int entry_location = 0;            ///< which corner the first transect starts at (0..3)
  bool fly_alternate_transects = false;
  bool split_concave_polygons = false;
  CameraCalc camera;
  double turnaround_m = 10;          ///< straight extension beyond the polygon at each transect end
  int camera_shots = 0;
  bool camera_trigger_in_turnaround = true, follow_terrain = false, hover_and_capture = false;
  bool refly_90_degrees = false;
  std::vector<SimpleItem> items;     ///< TransectStyleComplexItem.Items: what QGC expanded (may be empty)
  std::vector<LatLon> visual_transect_points;
  int version = 5, transect_version = 1;
  bool operator==(const SurveyItem&) const = default;
};

struct StructureScanItem {
  std::vector<LatLon> polygon;       ///< the structure's footprint
  CameraCalc camera;                 ///< distance to surface = distance from the facade
  double entrance_alt_m = 50;
  double gimbal_pitch_deg = 0;
  int layers = 1;
  double scan_bottom_alt_m = 0;
  double structure_height_m = 10;
  bool start_from_top = true;
  int version = 3;
  bool operator==(const StructureScanItem&) const = default;

  /// Height above home of each layer, bottom first: the first half a frontal footprint above the
  /// scan bottom, then one frontal footprint apart (QGC's layout).
  std::vector<double> layer_alts_m() const;
};

using PlanItem = std::variant<SimpleItem, SurveyItem, StructureScanItem>;

struct FencePolygon {
  std::vector<LatLon> polygon;
  bool inclusion = true;
  int version = 1;
  bool operator==(const FencePolygon&) const = default;
};
struct FenceCircle {
  LatLon center{};
  double radius_m = 0;
  bool inclusion = true;
  int version = 1;
  bool operator==(const FenceCircle&) const = default;
};

struct Plan {
  std::string ground_station = "QGroundControl";
  int version = 1;
  GeoPoint planned_home;             ///< alt_m is above mean sea level (QGC's plannedHomePosition)
  double cruise_speed_mps = 15, hover_speed_mps = 5;
  int firmware_type = 12;            ///< MAV_AUTOPILOT (12 = PX4)
  int vehicle_type = 2;              ///< MAV_TYPE (2 = quadrotor)
  int global_plan_altitude_mode = 1;
  int mission_version = 2;
  std::vector<PlanItem> items;
  std::vector<FencePolygon> fence_polygons;
  std::vector<FenceCircle> fence_circles;
  int fence_version = 2;
  std::vector<GeoPoint> rally_points;        ///< alt_m above home
  int rally_version = 2;
  bool operator==(const Plan&) const = default;

  /// Whether the vehicle flies at hover speed (multirotors, helicopters) rather than cruise speed.
  bool hovers() const;
  /// Index in `items` of the first survey, or -1.
  int first_survey() const;
};

/// Reads and checks a plan. `text` is the file's content; `source` names it in errors.
Plan parse_plan(const std::string& text, const std::string& source);
Plan read_plan(const std::filesystem::path& file);

/// The plan as QGroundControl writes it (4-space indented JSON, keys sorted, "\n" at the end).
std::string plan_to_string(const Plan& plan);
/// Writes it complete or not at all (core::write_file_atomic).
void write_plan(const Plan& plan, const std::filesystem::path& file);

}  // namespace kestrel::tasks
