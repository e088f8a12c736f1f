// The flight node: one HCSM chart (loaded at run time) that switches control modes, the control law
// of the active mode, and the vehicle it is handed (vehicle.hpp): a simulated UAV flown through
// Kestrel's flight stack (sim/simulated_uav.hpp), the point mass, or later an autopilot behind MAVLink.
// Each tick the active law's set-point goes to the vehicle, which then advances one period. The chart
// drives everything through host bindings of the native ("kestrel") datamodel:
//
//   functions  takeoff(alt_m)  hover()  goto_path_start(path, speed_mps)  follow_path(path, speed_mps)
//              follow_spline(path, speed_mps)  return_home(speed_mps)  land_home()  land_here()
//              land_at(north_m, east_m)  vision_land()  marker_land()  idle()
//              return_rally(speed_mps) (to the nearest of home and the rally points, at the height
//              it is at; the target is kept)  land_rally() (lands at that target, home before one)
//              return_inside(speed_mps) (back to where the vehicle was last inside the geofence)
//              commands (see submit): begin_command()  command_done()  command_failed(reason)
//              reject_command(reason)  takeoff_cmd()  goto_cmd()  follow_cmd()  land_cmd()
//              return_home_cmd()
//   signals    state.alt_m  state.speed_mps  state.on_ground  state.dist_home_m  battery.pct (100 without a battery)
//              gps.ok  link.ground_up  link.node_up  fence.inside
//              mission.<name> for every parameter in FlightNodeConfig::parameters
//   events     mode.done (data: the mode's name) when a mode completes, mode.failed when it fails;
//              cmd.<name> for a validated command (submit); failsafe events from the monitor
//              (failsafe.hpp): battery.low battery.critical gps.lost gps.restored geofence.breach
//              link.ground_lost link.ground_restored link.node_lost link.node_restored;
//              the vehicle's own events (Vehicle::take_events: a MAVLink autopilot's autopilot.failsafe,
//              autopilot.link_lost; mavlink/mavlink_vehicle.hpp);
//              monitor.<rule> (data: the time) when an execution-monitoring rule is violated
//
// Execution monitoring (FlightNodeConfig::monitors): metric temporal logic rules (reasoning/mtl.hpp,
// evaluated by progression every tick, before the chart's step) over the signals above (not
// mission.*'s bindings but their values), state.climb_mps (vertical speed, up positive) and in.<state>
// (1 while that chart state is active), e.g. `always (in.scan -> state.alt_m > 10)`. A
// violation is the chart event monitor.<rule> in the same tick and a MonitorViolation; the rule then
// starts again, so each violation episode is reported once.
//
// Named paths (e.g. "scan") are set by the task that plans them before start().
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/control_modes.hpp"
#include "kestrel/kernel/failsafe/failsafe.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::hcsm {
class HostBindings;
class TraceSink;
}

namespace kestrel::kernel {

/// How the node flies; the vehicle (and with it home, the origin of the frame commands are resolved
/// in) is handed to the constructor.
struct FlightNodeConfig {
  std::filesystem::path chart;
  ControlGains gains;
  std::map<std::string, double> parameters;  ///< exposed to the chart as signals mission.<name>
  Geofence geofence;                        ///< disabled by default
  std::vector<Eigen::Vector2d> rally_ne_m;  ///< return targets besides home (north, east metres)
  FailsafeConfig failsafe;
  double default_speed_mps = 5.0;           ///< goto/follow_path/return_home without speed_mps
  std::vector<MonitorRule> monitors;        ///< execution monitoring (see above); none by default
};

/// Sends one reply line (JSON, no newline) to whoever submitted a command.
using ReplyFn = std::function<void(const std::string& line)>;

class FlightNode {
 public:
  /// Loads and validates the chart (throws hcsm::LoadError naming file:line:col) and the monitoring
  /// rules (MonitorRuleError). `vehicle` must outlive the node; the node is its only commander.
  FlightNode(FlightNodeConfig config, Vehicle& vehicle, hcsm::TraceSink* trace);
  ~FlightNode();
  FlightNode(const FlightNode&) = delete;
  FlightNode& operator=(const FlightNode&) = delete;

  void set_path(const std::string& name, std::vector<Eigen::Vector3d> points_ned_m);

  void start(Time now);
  /// One control period ending at `now`: deliver pending events to the chart, run the failsafe
  /// monitor and the active control law, send its set-point to the vehicle and advance it by dt_s.
  void tick(Time now, double dt_s);

  /// A command from the flight command protocol. Checked at once against the vehicle's envelope, its
  /// state and the geofence (whole path); a valid one becomes the chart event cmd.<name> at the next
  /// tick. Replies (accepted/done/rejected/failed) go to `reply`, from tick().
  void submit(const server::Command& command, ReplyFn reply);
  /// Delivers submitted commands to the chart at `now` without advancing the vehicle (tick() does
  /// this too); replies "accepted" or "rejected" come out of it.
  void process_commands(Time now);
  /// Link states seen by the node's host: the ground (command server clients) and node links.
  void set_ground_link(bool up);
  void set_node_link(bool up);
  /// Queues any event for the chart (e.g. from a node link).
  void inject(const std::string& event);

  /// The chart reached a top-level final state, or halted (hcsm::Interpreter::halted).
  bool finished() const;
  /// Where the vehicle really is (the simulator's truth; the estimate for a real vehicle).
  const VehicleState& state() const;
  /// What the control laws see (Vehicle::state(): the EKF estimate for a simulated UAV).
  const VehicleState& estimate() const;
  Vehicle& vehicle();
  const Vehicle& vehicle() const;
  /// The chart's active atomic state(s), joined with '+' when several are active.
  std::string mode() const;
  /// Name of the running control law ("idle" before the first).
  std::string control_law() const;
  server::Telemetry telemetry(Time now) const;
  /// Set the pan-tilt unit (no-op without one); false when clamped to its limits.
  bool set_ptu(double pan_deg, double tilt_deg);
  void set_landing_target_source(const LandingTargetSource* source);
  const FailsafeMonitor& failsafes() const;
  /// The violations of monitoring rules so far, in order (the first 10,000; violation_count() counts all).
  const std::vector<MonitorViolation>& violations() const;
  std::uint64_t violation_count() const;
  /// The rules monitored: FlightNodeConfig::monitors less the optional ones left out.
  const std::vector<MonitorRule>& monitored_rules() const;
  /// The host functions and signals the node offers its chart (checked against the declared
  /// bindings files of the shipped charts by tests/hcsm/flight_node_bindings_test.cpp).
  const hcsm::HostBindings& host_bindings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel
