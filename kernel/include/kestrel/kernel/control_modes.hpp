// Control laws of the flight node: take-off, hover, go-to, path following and landing. Each mode
// turns the current vehicle state into a set-point once per control period and says whether it is
// still running, done or failed. Modes see only a value snapshot of the state (no shared mutable
// vehicle), so switching modes is a matter of constructing the next one from the current state.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/kernel/io/commands.hpp"
#include "kestrel/kernel/io/vehicle_state.hpp"

namespace kestrel::kernel {

enum class ModeStatus { kRunning, kDone, kFailed };

class ControlMode {
 public:
  virtual ~ControlMode() = default;
  virtual const char* name() const = 0;
  /// One control period: fills `sp` from `s`; `dt_s` is the period in seconds.
  virtual ModeStatus update(const VehicleState& s, double dt_s, Setpoint& sp) = 0;
};

/// Tuning shared by the position-holding laws.
struct ControlGains {
  double pos_gain_per_s = 0.8;        ///< velocity per metre of position error
  double alt_gain_per_s = 1.0;
  double climb_rate_mps = 2.0;
  double descent_rate_mps = 1.5;
  double final_descent_rate_mps = 0.5;
  double final_descent_alt_m = 3.0;
  double arrive_radius_m = 0.5;
  double arrive_speed_mps = 0.5;
  double alt_tolerance_m = 0.3;
  double cross_track_gain_per_s = 0.8;
  double path_accel_mps2 = 1.5;       ///< deceleration budget of the speed profile
  double corner_speed_mps = 1.0;      ///< speed at a sharp (90 deg or more) corner
  double lag_lookahead_s = 0.6;       ///< polyline following brakes this much earlier (vehicle lag)
  double lateral_accel_mps2 = 2.0;    ///< spline following: curvature limit of the speed profile
  double corner_blend_m = 6.0;        ///< spline following: how far from a waypoint corners are rounded
  double max_cross_correction_mps = 3.0;
};

/// Climb vertically from the current position to `alt_m` above home; done within alt tolerance.
std::unique_ptr<ControlMode> make_takeoff(const VehicleState& s, double alt_m, const ControlGains& g = {});
/// Hold the position where the mode started.
std::unique_ptr<ControlMode> make_hover(const VehicleState& s, const ControlGains& g = {});
/// Fly straight to `target_ned_m` (z = -altitude) at up to `speed_mps`; done when stopped there.
std::unique_ptr<ControlMode> make_goto(const Eigen::Vector3d& target_ned_m, double speed_mps,
                                       const ControlGains& g = {});
/// Follow the polyline `points_ned_m` at up to `speed_mps` with a speed profile that slows for
/// corners and the end; done at the last point.
std::unique_ptr<ControlMode> make_follow_path(std::vector<Eigen::Vector3d> points_ned_m, double speed_mps,
                                              const ControlGains& g = {});
/// Follow the spline through `points_ned_m` (corners blended, see control/path.hpp) at up to
/// `speed_mps` with a curvature- and deceleration-limited speed profile and curvature feed-forward;
/// done when stopped at the last point; fails for fewer than two distinct points.
std::unique_ptr<ControlMode> make_follow_spline(std::vector<Eigen::Vector3d> points_ned_m, double speed_mps,
                                                const ControlGains& g = {});
/// Descend onto the ground point (north, east) in metres from home; done on touchdown.
std::unique_ptr<ControlMode> make_land(const Eigen::Vector2d& point_ne_m, const ControlGains& g = {});

/// The slot for vision-based landing (the vision node fills it): where the landing pad is, in the
/// local NED frame, as last seen by the camera, and when (seconds). Empty while the pad is not seen.
class LandingTargetSource {
 public:
  virtual ~LandingTargetSource() = default;
  virtual std::optional<Eigen::Vector3d> pad_ned_m(double& seen_at_s) const = 0;
};
/// Land on the pad reported by `source`. Fails (so the chart falls back to hover) when there is no
/// source or the pad has not been seen for `lost_after_s` seconds of mode time.
std::unique_ptr<ControlMode> make_vision_land(const LandingTargetSource* source, const ControlGains& g = {},
                                              double lost_after_s = 2.0);

}  // namespace kestrel::kernel
