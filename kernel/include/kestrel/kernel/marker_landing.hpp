// Vision-based landing on a marker pad (thesis 2.3.3, 3): a control mode that flies to where the pad
// should be on the vehicle's own navigation (GPS) at the search height (sightings on the way down
// refine where that is), hands over to the camera when the pad is seen from there,
// descends on the pad's position as the camera reports it (a `LandingTargetSource`, e.g. the pad
// tracker of estimation/marker_navigator.hpp), and when the pad is lost above the blind height stops
// the descent, hovers and climbs back towards the search height to find it again (a retry); after
// `max_retries` losses, or a search that finds nothing in `search_timeout_s`, it fails (the chart's
// failsafe takes over). Below `blind_alt_m` the camera can no longer frame the pad: the vehicle
// descends on the last pad estimate to touchdown. Phases, in order: approach, descend, (hold, descend)*,
// blind, done.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "kestrel/kernel/control_modes.hpp"

namespace kestrel::kernel {

struct MarkerLandingParams {
  double search_alt_m = 6.0;            ///< height of the approach and of a retry's climb
  double approach_speed_mps = 2.0;
  double descent_rate_mps = 0.7;        ///< while the pad is in view and the vehicle over it
  double final_descent_rate_mps = 0.4;  ///< below final_alt_m, and blind
  double final_alt_m = 2.0;
  double blind_alt_m = 0.8;             ///< height above the pad (as the camera measured it) below which it may leave the view (1 m pad, 90 degree camera)
  double align_radius_m = 0.2;          ///< the descent waits while farther than this from over the pad
  double lost_after_s = 0.8;            ///< no sighting for this long (above the blind height): hold
  double search_timeout_s = 30.0;       ///< approach or hold without a sighting for this long: fail
  int max_retries = 3;
  double pad_smoothing_s = 0.4;         ///< time constant of the low-pass over the reported pad position
  double pos_gain_per_s = 1.0;
};

enum class MarkerLandingPhase { kApproach, kDescend, kHold, kBlind, kDone, kFailed };
const char* to_string(MarkerLandingPhase p);

class MarkerLanding final : public ControlMode {
 public:
  /// `expected_pad_ne_m`: where the pad is on the vehicle's navigation (north, east from home).
  MarkerLanding(const LandingTargetSource* source, const Eigen::Vector2d& expected_pad_ne_m,
                const MarkerLandingParams& p = {});
  const char* name() const override { return "marker_land"; }
  ModeStatus update(const VehicleState& s, double dt_s, Setpoint& sp) override;
  MarkerLandingPhase phase() const { return phase_; }
  int retries() const { return retries_; }
  /// True once the camera took over from the navigation's pad position.
  bool handed_over() const { return handed_over_; }
  const Eigen::Vector2d& pad_ne_m() const { return pad_; }

 private:
  bool fresh_sighting(double dt_s);
  void hold_here(const VehicleState& s);
  const LandingTargetSource* src_;
  MarkerLandingParams p_;
  MarkerLandingPhase phase_ = MarkerLandingPhase::kApproach;
  Eigen::Vector2d pad_;
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();
  double pad_z_ = 0;
  double t_ = 0, last_sighting_t_ = -1e9, phase_start_t_ = 0, last_seen_stamp_ = -1e9, yaw_ = 0;
  bool handed_over_ = false, yaw_set_ = false;
  int retries_ = 0;
};

std::unique_ptr<ControlMode> make_marker_land(const LandingTargetSource* source, const Eigen::Vector2d& expected_pad_ne_m,
                                              const MarkerLandingParams& p = {});

}  // namespace kestrel::kernel
