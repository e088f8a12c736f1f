// The push-button mission task procedure: plan a lawnmower scan of the operator's area, then fly it
// with the flight node (kernel) running the mission chart, in simulated time, from take-off to
// landing at home. The caller injects the clock: a VirtualClock runs as fast as the machine allows,
// a SteadyClock in real time. Results are values; writing files is mission_report.hpp's job.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/kernel/sim/faults.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/structure.hpp"

namespace kestrel::hcsm {
class TraceSink;
}
namespace kestrel::kernel {
class Vehicle;
}

namespace kestrel::tasks {

/// The mission's standard execution-monitoring rules (flight_node.hpp for the signals; the mission
/// sets the parameters mission.scan_alt_min_m / scan_alt_max_m = scan height -/+ 5 m, ceiling_m = scan
/// height + 20 m and max_speed_mps = transit speed + 3 m/s):
///   scan_height     always (in.scan -> state.alt_m > mission.scan_alt_min_m && state.alt_m < mission.scan_alt_max_m)
///   ceiling         always state.alt_m < mission.ceiling_m
///   speed_envelope  always state.speed_mps < mission.max_speed_mps
///   landing_done    always (in.land -> eventually[0,120] state.on_ground)   (a landing ends within 2 min)
/// They are `optional`: with a chart that has no state `scan` or `land`, the rule is left out.
std::vector<kernel::MonitorRule> default_mission_monitors();

/// The default take-off and landing point: 40 m south of the middle of the area's south edge.
gis::LatLonAlt default_home(const Area& area);

struct MissionConfig {
  Area area = default_area();
  std::optional<gis::LatLonAlt> home;  ///< default: 40 m south of the middle of the area's south edge
  double alt_m = 30.0;                 ///< scan height above home
  double scan_speed_mps = 8.0;
  double transit_speed_mps = 10.0;
  CameraFootprint camera;
  /// A path given whole (a plan's waypoints, survey transects or structure orbits: east, north, up
  /// metres from home), flown instead of the lawnmower when not empty; `alt_m` is then the take-off
  /// height. With an empty `area` (a waypoint plan) no coverage is computed.
  std::vector<Eigen::Vector3d> path_enu_m;
  std::string path_kind = "survey";    ///< "survey", "waypoints" or "structure", for reports
  double swath_m = 0;                  ///< camera swath for coverage with a given path (0: from `camera`)
  kernel::Geofence geofence;           ///< given to the flight node (disabled by default)
  std::vector<Eigen::Vector2d> rally_en_m;  ///< failsafe return targets besides home (east, north metres)
  std::vector<kernel::sim::Fault> faults;   ///< injected into the simulated UAV and its ground link
  /// Tracks (east, north) scanned by the runs this one resumes (resume.hpp): coverage_all_runs counts them.
  std::vector<std::vector<Eigen::Vector2d>> earlier_scans_en;
  /// A building to inspect (inspection.hpp): the pan-tilt unit is held on its nearest facade all
  /// flight, and MissionResult::facade measures what the camera saw of its facades while scanning.
  std::optional<Structure> structure;
  FacadeCamera facade_camera;
  std::filesystem::path chart;         ///< the mission chart (SCXML, native datamodel)
  kernel::sim::VehicleParams vehicle = kernel::sim::rmax_params();  ///< the simulated UAV that flies it
  /// A vehicle to fly instead of the simulated one (not owned; e.g. a MAVLink autopilot,
  /// kernel/mavlink/mavlink_vehicle.hpp): `home` must then be its home, and there are no `faults`
  /// and no marker landing (both need the simulator). The clock must then be a real-time one.
  kernel::Vehicle* flown_vehicle = nullptr;
  double control_rate_hz = 100.0;
  double telemetry_rate_hz = 10.0;
  double max_time_s = 3600.0;          ///< simulated time after which the run is abandoned
  /// How to land (mission_landing.hpp): at home on the navigation, or on the marker of the pad at home
  /// by vision (the chart's land state then calls marker_land()); `kestrel mission run --landing`.
  std::string landing = "home";
  /// Execution monitoring while flying: violations go to the chart (event monitor.<rule>) and into
  /// MissionResult::violations.
  std::vector<kernel::MonitorRule> monitors = default_mission_monitors();
};

struct TelemetrySample {
  double t_s = 0;
  gis::LatLonAlt position;             ///< alt_m is the height above home
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel_ned_mps = Eigen::Vector3d::Zero();
  double yaw_deg = 0;
  std::string mode;                    ///< the chart's active state
  bool on_ground = true;
  double pan_deg = 0, tilt_deg = 0;    ///< the pan-tilt unit (relative to the body)
};

struct MissionResult {
  gis::LatLonAlt home;
  std::vector<Eigen::Vector2d> area_en;       ///< area polygon, metres east/north of home
  std::vector<Eigen::Vector2d> scan_path_en;  ///< planned lawnmower waypoints
  double line_spacing_m = 0;
  double swath_width_m = 0;
  std::vector<TelemetrySample> telemetry;
  std::vector<std::string> modes_visited;     ///< chart states entered, in order, consecutive repeats merged
  bool finished = false;                      ///< the chart reached its final state
  bool landed = false;                        ///< on the ground at the end
  double sim_time_s = 0;
  double flight_time_s = 0;                   ///< first lift-off to last touchdown
  double flown_length_m = 0;                  ///< horizontal distance flown
  double planned_scan_length_m = 0;
  double landing_error_m = 0;                 ///< horizontal distance from home at the end
  double coverage = 0;                        ///< fraction of the area seen by the camera while scanning
  double coverage_all_runs = 0;               ///< the same with MissionConfig::earlier_scans_en
  std::optional<FacadeCoverage> facade;       ///< with MissionConfig::structure
  std::vector<kernel::MonitorRule> monitored;        ///< the rules monitored (optional ones may be left out)
  std::vector<kernel::MonitorViolation> violations;  ///< execution-monitoring rules violated, in order (first 10,000)
  std::uint64_t violation_count = 0;                 ///< all of them
  std::vector<std::pair<double, std::string>> failsafe_events;  ///< (t_s, event) from the flight node's monitor
  std::string outcome;  ///< why the mission ended early (the chart's last "outcome" log); empty when it flew as planned
};

/// Called about once per simulated second: time, current mode, estimated fraction done.
using MissionProgress = std::function<void(double t_s, const std::string& mode, double fraction)>;

/// Called with every telemetry sample as it is taken (MissionConfig::telemetry_rate_hz), on the flight
/// loop's thread, before it goes into MissionResult::telemetry: what a live observer (the fleet bus, a
/// ground station) streams. It must return quickly; the flight waits for it.
using TelemetryObserver = std::function<void(const TelemetrySample&)>;

/// Plans and flies the mission: one simulated UAV (config.vehicle) at home under a flight node running
/// the chart, on a kernel Executive — lockstep when `clock` is a VirtualClock (as fast as the machine
/// allows, deterministic), real time otherwise. Throws AreaError / hcsm::LoadError on bad input.
MissionResult run_mission(const MissionConfig& config, kernel::Clock& clock, hcsm::TraceSink* trace,
                          const MissionProgress& progress = {}, const TelemetryObserver& telemetry = {});

}  // namespace kestrel::tasks
