// The flight node: one HCSM chart (loaded at run time) that switches control modes, the control law
// of the active mode, and the vehicle it flies. The chart drives everything through host bindings
// of the native ("kestrel") datamodel:
//
//   functions  takeoff(alt_m)  hover()  goto_path_start(path, speed_mps)  follow_path(path, speed_mps)
//              return_home(speed_mps)  land_home()  land_here()
//              land_at(north_m, east_m)
//   signals    state.alt_m  state.speed_mps  state.on_ground  state.dist_home_m
//              mission.<name> for every parameter in FlightNodeConfig::parameters
//   events     mode.done (data: the mode's name) when a mode completes, mode.failed when it fails
//
// Named paths (e.g. "scan") are set by the task that plans them before start().
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/control_modes.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::hcsm {
class TraceSink;
}

namespace kestrel::kernel {

struct FlightNodeConfig {
  std::filesystem::path chart;
  PointMassParams vehicle;
  ControlGains gains;
  std::map<std::string, double> parameters;  ///< exposed to the chart as signals mission.<name>
};

class FlightNode {
 public:
  /// Loads and validates the chart (throws hcsm::LoadError naming file:line:col).
  FlightNode(FlightNodeConfig config, hcsm::TraceSink* trace);
  ~FlightNode();
  FlightNode(const FlightNode&) = delete;
  FlightNode& operator=(const FlightNode&) = delete;

  void set_path(const std::string& name, std::vector<Eigen::Vector3d> points_ned_m);

  void start(Time now);
  /// One control period ending at `now`: deliver pending events to the chart, run the active control
  /// law, advance the vehicle by dt_s.
  void tick(Time now, double dt_s);

  bool finished() const;
  const VehicleState& state() const;
  /// The chart's active atomic state(s), joined with '+' when several are active.
  std::string mode() const;
  /// Name of the running control law ("idle" before the first).
  std::string control_law() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel
