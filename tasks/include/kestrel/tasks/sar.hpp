// The push-button search-and-rescue mission for several UAVs (thesis 2.6.1, issue 15): the area is
// partitioned among the UAVs by each one's sweep rate (speed x line spacing, the spacing from its
// camera footprint and the smallest object it must resolve, eq. 2.1-2.2); each takes off from its own
// pad, scans its part at its own altitude layer (the layers keep them apart; the separation is
// monitored every tick) and lands back on its pad. All fly in one lockstep simulation on one kernel
// Executive. While scanning, each UAV's synthetic thermal camera (vision/render) is rendered from its
// true pose at a few hertz; the detector's boxes are geolocated with the pose the UAV believes (its
// estimator's, plus thesis-like attitude and PTU noise) into its saliency map (Algorithm 1); the maps
// merge into one, and every confirmed body is raised into that UAV's mission chart as the event
// `sar.body_confirmed` as it happens (it is in the UAV's trace). Results are values; files are
// sar_report.hpp's job.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/sar_scene.hpp"
#include "kestrel/vision/body_filter.hpp"

namespace kestrel::tasks {

/// A geofence zone of the plan, in WGS84: a polygon, or a circle when `polygon` is empty.
struct SarFenceZone {
  std::vector<gis::LatLonAlt> polygon;
  gis::LatLonAlt centre;
  double radius_m = 0;
  bool inclusion = true;
};

/// The thesis-style detector's limits (vision::detect_bodies: temperature, then an ellipse sized by eq. 2.1-2.2).
using BodyFilter = vision::BodyFilter;

struct SarConfig {
  /// The shared mission settings: area, chart, speeds, camera field of view and overlap, vehicle,
  /// rates, monitors, geofence. `alt_m` is the lowest layer; `home` and `path_enu_m` are not used
  /// (each UAV flies from its pad, its path planned here).
  MissionConfig mission;
  SarScene scene;
  /// The plan's geofence: every pad must be inside an inclusion zone (when there is one) and
  /// outside every exclusion zone. A single inclusion zone is also each flight node's geofence.
  std::vector<SarFenceZone> fence;
  int uavs = 2;
  double layer_step_m = 12;      ///< UAV i scans at mission.alt_m + i * layer_step_m
  double min_object_m = 0.5;     ///< eq. 2.2: the smallest object to resolve (a person's width) ...
  double min_object_px = 5;      ///< ... on at least this many pixels: caps the usable swath and the height
  /// Move the layers down (keeping their step, the lowest at least 10 m) until the highest is at most
  /// sar_max_height_m: every UAV then sees the smallest object on min_object_px pixels.
  bool fit_layers = true;
  int image_width_px = 320, image_height_px = 256;  ///< thermal camera (across track = width)
  double frame_rate_hz = 3;      ///< camera frames while scanning
  std::string detector = "thesis";  ///< "thesis" (vision::detect_bodies: threshold + ellipse filter) or "learned"
  BodyFilter body_filter;
  std::filesystem::path model_dir;  ///< the learned detector's model folder
  double min_separation_m = 10;  ///< monitored: any two UAVs closer than this is a violation
  double utc_start_s = 1767225600;  ///< UTC of simulated time 0 (default 2026-01-01T00:00:00Z)
};

/// What one UAV planned, flew and saw.
struct SarUav {
  int id = 0;
  double scan_alt_m = 0, speed_mps = 0, swath_m = 0, line_spacing_m = 0;
  double sweep_rate_m2ps = 0;               ///< speed x spacing: what the partition is weighed by
  std::vector<Eigen::Vector2d> part_en;     ///< its part of the area (scene frame: east, north of the origin)
  MissionResult flight;                     ///< in its pad's frame (home = pad)
  int frames = 0, detections = 0;
  int bodies_raised = 0;                    ///< sar.body_confirmed events raised into its chart
};

/// A body of the merged saliency map, scored against the scene.
struct SarFinding {
  int id = 0;
  std::string class_name;
  double lat_deg = 0, lon_deg = 0, e_m = 0, n_m = 0;  ///< scene frame
  double certainty = 0;
  bool is_body = false;                     ///< confirmed (certainty >= threshold, seen long enough)
  double first_seen_t_s = 0;
  int uav = 0;                              ///< the UAV that saw it first
  int truth = -1;                           ///< index of the scene body it matches (-1: none)
  double error_m = 0;                       ///< distance to that body
};

struct SarEventRecord {
  double t_s = 0;
  int uav = 0;
  std::string json;                         ///< vision::SaliencyEvent::json()
};

struct SarResult {
  std::vector<Eigen::Vector2d> area_en;     ///< scene frame
  std::vector<SarUav> uavs;
  std::vector<SarFinding> findings;         ///< every body of the merged map
  std::vector<SarEventRecord> events;       ///< confirmations and withdrawals, in order
  std::string saliency_geojson;             ///< the merged map (SaliencyMap::geojson + the uav property)
  std::vector<int> missed;                  ///< scene bodies no confirmed finding matches
  int bodies_found = 0, false_positives = 0;
  double recall = 0, precision = 0, mean_error_m = 0;
  double coverage = 0;                      ///< union over the UAVs' scan swaths
  double min_separation_m = 0, min_separation_t_s = 0;
  std::uint64_t separation_violations = 0;  ///< ticks with two UAVs closer than min_separation_m
  double sim_time_s = 0;
  bool all_landed = false;
};

/// One UAV at one step of the flight (SarObserver::step): what a ground station shows live.
struct SarUavStep {
  int id = 0;
  TelemetrySample sample;                   ///< true position (alt_m: height above its pad), yaw, chart state
  std::optional<double> battery_pct;        ///< absent without a battery model
  std::vector<gis::LatLonAlt> footprint;    ///< the camera's ground footprint while scanning (else empty)
  std::vector<std::pair<double, std::string>> failsafes;  ///< failsafe events raised since the previous step
  std::vector<kernel::MonitorViolation> violations;       ///< monitoring violations since the previous step
  std::uint64_t violation_count = 0;        ///< all so far
};

/// Every UAV at one step (simulated time t_s), taken every SarObserver::step_period_s.
struct SarStep {
  double t_s = 0;
  std::vector<SarUavStep> uavs;
};

/// Everything a run streams while it flies: each UAV's chart trace and telemetry samples, the map's
/// events, the per-step state of every UAV. Any may be left empty. They are called on the flight's
/// own thread, in the lockstep loop: a slow callback slows the flight.
struct SarObserver {
  std::function<hcsm::TraceSink*(int uav)> trace;
  std::function<void(int uav, const TelemetrySample&)> telemetry;
  std::function<void(const SarEventRecord&)> event;
  std::function<void(const SarStep&)> step;
  double step_period_s = 0.1;               ///< simulated seconds between steps (at least one tick)
  MissionProgress progress;
};

/// Checks the configuration against the scene before anything flies: enough pads, pads inside the
/// fence (when there is one) and within 2 km of the area, an area to search. Throws core::InputError
/// naming the scene file and the item.
void validate_sar(const SarConfig& config);

/// Eq. 2.1-2.2: the highest a camera may fly and still see min_object_m on min_object_px pixels.
double sar_max_height_m(const SarConfig& config);
/// UAV `uav`'s scan height: mission.alt_m + uav * layer_step_m, moved down by fit_layers.
double sar_layer_alt_m(const SarConfig& config, int uav);

/// Plans each UAV's part, layer and path (no flight): the `uavs` of a SarResult without flights.
std::vector<SarUav> plan_sar(const SarConfig& config);

/// Plans and flies the mission in lockstep on `clock` (a VirtualClock; real time is refused for
/// several UAVs with cameras: it would need a thread per loop over shared vehicles).
SarResult run_sar_mission(const SarConfig& config, kernel::VirtualClock& clock, const SarObserver& observer = {});

/// The default search area of a scene: the rectangle around its bodies and distractors, grown by
/// `margin_m` (100 m around the origin when it has none).
Area scene_area(const SarScene& scene, double margin_m = 20);

/// The built-in search-and-rescue scene `kestrel mission run` flies without arguments: random scene 1
/// (11 bodies, 3-6 distractors, two pads) over tasks::default_area().
SarScene default_sar_scene();

}  // namespace kestrel::tasks
