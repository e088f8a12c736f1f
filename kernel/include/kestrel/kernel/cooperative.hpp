// Cooperative navigation (thesis 3.4), the UAV's side: a station — a point that moves with a ground
// robot, with the robot's velocity as feed-forward and the heading to hold — and the control law that
// keeps the UAV on it. The station comes from the robot together with its relative-pose corrections
// (sim/ground_robot.hpp in the simulator), the corrections go to the vision-aided filter as pose fixes.
#pragma once

#include <memory>
#include <optional>

#include <Eigen/Core>

#include "kestrel/kernel/control_modes.hpp"

namespace kestrel::kernel {

struct StationTarget {
  Eigen::Vector3d pos_m = Eigen::Vector3d::Zero();   ///< world frame, z down
  Eigen::Vector3d vel_mps = Eigen::Vector3d::Zero(); ///< how the station moves (feed-forward)
  double yaw_rad = 0;
};

class StationSource {
 public:
  virtual ~StationSource() = default;
  /// The station as last sent; empty before the first message.
  virtual std::optional<StationTarget> station() const = 0;
};

struct StationKeepingParams {
  double pos_gain_per_s = 1.2;
  double max_correction_mps = 1.5;
};

/// Follow the station: velocity = station velocity + gain x position error (capped). Never done;
/// fails when there is no source. Holds its place while no station has arrived yet.
std::unique_ptr<ControlMode> make_follow_station(const StationSource* source, const StationKeepingParams& p = {});

}  // namespace kestrel::kernel
