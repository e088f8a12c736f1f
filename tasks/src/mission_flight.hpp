// One UAV of a push-button mission (private to tasks/): plans its path (the given one or a lawnmower
// over the area), builds its simulated vehicle and flight node running the mission chart, and keeps
// the mission's bookkeeping tick by tick (lift-off, touchdown, telemetry samples). run_mission flies
// one on the executive; the search-and-rescue mission flies several in the same loop.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/mission_landing.hpp"

namespace kestrel::tasks::detail {

class RecordingSink;

class VehicleFlight {
 public:
  /// Plans and builds; throws AreaError / hcsm::LoadError / kernel::MonitorRuleError on bad input.
  VehicleFlight(const MissionConfig& cfg, hcsm::TraceSink* trace, const std::string& name = "uav");
  ~VehicleFlight();

  void start();
  /// One control period ending at `t` (node time from 0). Returns true once the chart finished.
  bool tick(kernel::Time t, double dt);
  /// Fills the flight's figures (call once, after the last tick).
  MissionResult& finish(kernel::Time t);

  kernel::FlightNode& node() { return *node_; }
  const kernel::FlightNode& node() const { return *node_; }
  const kernel::HomeFrame& frame() const { return frame_; }
  const MissionResult& result() const { return r_; }
  double estimate_s() const { return estimate_s_; }
  /// Called with every telemetry sample as it is taken (streaming to disk).
  std::function<void(const TelemetrySample&)> on_sample;

 private:
  void sample(kernel::Time t);

  MissionResult r_;
  kernel::HomeFrame frame_;
  std::unique_ptr<RecordingSink> sink_;
  std::unique_ptr<kernel::sim::SimulatedUav> uav_;
  std::unique_ptr<kernel::FlightNode> node_;
  std::unique_ptr<MarkerLandingRig> marker_landing_;  ///< --landing marker (mission_landing.hpp)
  long tick_ = 0, ticks_per_sample_ = 1;
  std::optional<double> lift_off_, touchdown_;
  bool was_on_ground_ = true;
  double estimate_s_ = 0;
  // Failsafe scenarios, resume and inspection (failsafe.hpp, resume.hpp, structure.hpp).
  kernel::sim::FaultSchedule faults_;
  std::optional<Structure> structure_;
  FacadeCamera facade_camera_;
  std::vector<std::vector<Eigen::Vector2d>> earlier_scans_;
};

double path_length(const std::vector<Eigen::Vector2d>& p);

}  // namespace kestrel::tasks::detail
