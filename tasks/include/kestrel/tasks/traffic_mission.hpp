// The traffic-watch mission (thesis 2.8, issue 16): UAVs hover over a road area so their nadir cameras
// cover it; every frame their colour and thermal cameras are rendered (vision/render, vehicles from a
// SUMO FCD file); the vehicle tracker (vision/tracker) follows the cars with the pose each UAV believes
// (its true pose plus a constant bias and white noise); each tracked position is pushed, as it is
// produced, through the GIS map matcher into the traffic pipeline (the reasoning online, driven by the
// positions' own times); each recognised chronicle is reported as it happens with its latency (the
// frame time at which it came out minus the time of the newest position the pipeline had processed:
// the last position it can have needed) and raised into the mission chart as `traffic.<name>`. The chart
// (tasks/charts/traffic_watch.scxml) may point a UAV's PTU at a car: while its state `follow` is active
// the follower — one UAV more than the grid, hovering over the area's centre — turns its PTU onto the
// tracked position of the car held in the datamodel variable `target` (a track id), and its cameras join
// the tracker's views; the grid's cameras stay nadir, so following costs no coverage. Everything is
// deterministic; results are values, files are the caller's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/traffic/pipeline.hpp"
#include "kestrel/vision/fcd.hpp"
#include "kestrel/vision/tracker.hpp"

namespace kestrel::gis {
class RoadNetwork;
}
namespace kestrel::hcsm {
class TraceSink;
}

namespace kestrel::tasks {

struct TrafficMissionConfig {
  Area area;
  std::filesystem::path chart;        ///< the mission chart (traffic_watch.scxml)
  double alt_m = 80;                  ///< hover height above the ground
  double ground_alt_m = 0;            ///< flat ground (metres above the ellipsoid)
  double rate_hz = 10;                ///< frames per second of every camera
  int image_width_px = 640, image_height_px = 480;
  double hfov_deg = 90;
  double overlap = 0.1;               ///< footprints overlap by this fraction
  int max_uavs = 16;                  ///< the grid and the follower together
  /// One UAV more, over the area's centre, for the chart's follow (false: the grid UAV nearest the target
  /// follows it, and its part of the area goes unwatched meanwhile).
  bool follower = true;
  double start_s = -1, end_s = -1;    ///< simulated span (default: the FCD's)
  // What each UAV believes of its pose: true + bias (drawn once per UAV from `seed`) + white noise.
  double position_bias_m = 0.3, attitude_bias_deg = 0.15, yaw_bias_deg = 0.3, attitude_noise_deg = 0.05;
  std::uint64_t seed = 1;
  double engine_c = 60;               ///< thermal signature of a running engine
  vision::TrackerConfig tracker;      ///< its sigmas default from the pose errors above
  traffic::TrafficConfig traffic;
  double matcher_lag_s = 0.2;         ///< the GIS matcher's look-ahead (gis::MatcherConfig::lag_s) ...
  int matcher_lag_fixes = 2;          ///< ... and at least this many fixes (gis::MatcherConfig::lag)
  double reorder_s = 0.3;             ///< the pipeline's reorder bound (TrafficConfig::reorder.max_delay_s)
  double truth_gate_m = 4;            ///< a tracked position is a vehicle's when within this of its centre
};

/// Where a UAV hovers and what its camera covers (scene frame: east, north of the area's centre).
struct TrafficUav {
  int id = 0;
  gis::LatLonAlt position;
  double centre_e_m = 0, centre_n_m = 0, footprint_w_m = 0, footprint_h_m = 0;
  bool follower = false;  ///< the follower (not part of the covering grid; last in the list)
};

/// One reported event.
struct TrafficEventRecord {
  std::string json;         ///< the `kestrel traffic` event contract (one line)
  std::string name;
  double emitted_s = 0;     ///< the frame time it came out
  /// emitted_s - the time of the newest position the pipeline had processed (the newest it could have
  /// needed): the newest position out of the matcher minus the reorder bound.
  double latency_s = 0;
  double after_event_s = 0; ///< emitted_s - the newest time among the events it was recognised from
  double lat_deg = 0, lon_deg = 0;  ///< where it happened, as in `json` (traffic::event_place); else where its first car was tracked when it came out (NaN: unknown)
};

struct TrafficMissionSinks {
  std::function<void(const vision::TrackPoint&)> position;
  std::function<void(const TrafficEventRecord&)> event;
  /// One JSON line per second of simulated time: UAVs (position, PTU), live tracks, chart state.
  std::function<void(const std::string&)> telemetry;
  hcsm::TraceSink* trace = nullptr;
  /// Every frame, once per UAV (index into TrafficMissionResult::uavs), after its frame was tracked: its
  /// true pose and PTU (observers: the fleet bus).
  std::function<void(double t_s, int uav, const vision::VehiclePose& pose, const vision::PtuAngles& ptu)> uav_frame;
};

/// Simulation truth against what was tracked (the FCD is the truth of the simulated scene).
struct TrackerTruth {
  std::uint64_t positions = 0, matched = 0;   ///< tracked positions, those within truth_gate_m of a vehicle
  double rms_m = 0, max_m = 0;                ///< geolocation error of the matched ones
  std::uint64_t identity_switches = 0;        ///< a vehicle's track id changing (a new id after a loss included)
  double vehicle_minutes = 0;                 ///< vehicles inside the area, summed over frames
  double seen_fraction = 0;                   ///< of the vehicle-frames inside the area, those tracked
  std::map<std::string, std::string> track_vehicle;  ///< each track's vehicle (majority of its positions)
};

struct TrafficMissionResult {
  std::vector<TrafficUav> uavs;
  std::uint64_t frames = 0;
  vision::TrackerStats tracker;
  traffic::TrafficStats traffic;
  std::vector<TrafficEventRecord> events;
  TrackerTruth truth;
  std::map<std::uint32_t, std::vector<gis::LatLonAlt>> tracks;  ///< for the picture
  std::vector<std::pair<double, double>> follows;  ///< [start, end] of the chart's follow state
  double mission_s = 0;
};

/// Places the UAVs over the area (a grid of footprints at alt_m, then the follower when
/// config.follower). Throws AreaError if more than max_uavs are needed.
std::vector<TrafficUav> place_traffic_uavs(const TrafficMissionConfig& config);

/// Runs the mission over `fcd` on `roads`. Throws core::InputError for a chart that does not load.
TrafficMissionResult run_traffic_mission(const TrafficMissionConfig& config, const gis::RoadNetwork& roads,
                                         const vision::FcdScene& fcd, const TrafficMissionSinks& sinks);

/// The picture: roads, UAV footprints, every track's path, events where they happened (PNG, atomic).
void write_traffic_picture(const std::filesystem::path& file, const gis::RoadNetwork& roads,
                           const TrafficMissionConfig& config, const TrafficMissionResult& result);
/// summary.json: UAVs, frames, tracker and pipeline counts, events per name, latency (mean, max), truth.
std::string traffic_summary_json(const TrafficMissionConfig& config, const TrafficMissionResult& result);

}  // namespace kestrel::tasks
