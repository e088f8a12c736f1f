// Vision-based landing on a marker pad (see marker_landing.hpp).
#include "kestrel/kernel/marker_landing.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::kernel {

const char* to_string(MarkerLandingPhase p) {
  switch (p) {
    case MarkerLandingPhase::kApproach: return "approach";
    case MarkerLandingPhase::kDescend: return "descend";
    case MarkerLandingPhase::kHold: return "hold";
    case MarkerLandingPhase::kBlind: return "blind";
    case MarkerLandingPhase::kDone: return "done";
    case MarkerLandingPhase::kFailed: return "failed";
  }
  return "?";
}

MarkerLanding::MarkerLanding(const LandingTargetSource* source, const Eigen::Vector2d& expected_pad_ne_m,
                             const MarkerLandingParams& p)
    : src_(source), p_(p), pad_(expected_pad_ne_m) {}

bool MarkerLanding::fresh_sighting(double dt) {
  if (!src_) return false;
  double stamp = 0;
  const auto pad = src_->pad_ned_m(stamp);
  if (!pad || stamp == last_seen_stamp_) return false;
  last_seen_stamp_ = stamp;
  last_sighting_t_ = t_;
  if (!handed_over_) {
    pad_ = pad->head<2>();  // hand-over: from here on the camera says where the pad is
    pad_z_ = pad->z();
    handed_over_ = true;
  } else {
    const double a = 1 - std::exp(-dt / std::max(p_.pad_smoothing_s, 1e-3));
    pad_ += a * (pad->head<2>() - pad_);
    pad_z_ += a * (pad->z() - pad_z_);
  }
  return true;
}

void MarkerLanding::hold_here(const VehicleState& s) {
  hold_ = s.pos_ned_m;
  phase_start_t_ = t_;
}

ModeStatus MarkerLanding::update(const VehicleState& s, double dt, Setpoint& sp) {
  t_ += dt;
  if (!src_) return ModeStatus::kFailed;  // no camera: the chart's failsafe lands otherwise
  if (!yaw_set_) yaw_ = s.yaw_rad, yaw_set_ = true;
  sp.yaw_rad = yaw_;
  const bool seen = fresh_sighting(dt);
  const bool in_view = t_ - last_sighting_t_ <= p_.lost_after_s;
  auto fly_to = [&](const Eigen::Vector2d& ne, double target_z, double speed, double vz_max) {
    Eigen::Vector2d vh = (ne - s.pos_ned_m.head<2>()) * p_.pos_gain_per_s;
    if (vh.norm() > speed) vh *= speed / vh.norm();
    const double vz = std::clamp(target_z - s.pos_ned_m.z(), -vz_max, vz_max);
    sp.vel_ned_mps = {vh.x(), vh.y(), vz};
  };
  const double off = (pad_ - s.pos_ned_m.head<2>()).norm();
  // Height above the pad: the camera's (relative, accurate near the ground) once it has seen the pad,
  // the navigation's before.
  const double height = handed_over_ ? pad_z_ - s.pos_ned_m.z() : s.alt_m();
  switch (phase_) {
    case MarkerLandingPhase::kApproach:
      // Descend only from the search height: higher up the pad is small and seen only now and then.
      if (handed_over_ && in_view && s.alt_m() <= p_.search_alt_m + 1.0) {
        phase_ = MarkerLandingPhase::kDescend;
      } else if (off > 1.0 || std::abs(s.pos_ned_m.z() + p_.search_alt_m) > 0.5) {
        phase_start_t_ = t_;  // the search clock runs once over the expected pad at the search height
      } else if (t_ - phase_start_t_ > p_.search_timeout_s) {
        phase_ = MarkerLandingPhase::kFailed;
        return ModeStatus::kFailed;
      }
      fly_to(pad_, -p_.search_alt_m, p_.approach_speed_mps, 1.5);
      return ModeStatus::kRunning;
    case MarkerLandingPhase::kDescend: {
      if (s.on_ground) break;
      if (!in_view && height > p_.blind_alt_m) {
        phase_ = MarkerLandingPhase::kHold;  // lost: abort the descent, hover, climb back to find it
        hold_here(s);
        if (++retries_ > p_.max_retries) {
          phase_ = MarkerLandingPhase::kFailed;
          return ModeStatus::kFailed;
        }
      } else if (height <= p_.blind_alt_m) {
        phase_ = MarkerLandingPhase::kBlind;
      }
      const double rate = height < p_.final_alt_m ? p_.final_descent_rate_mps : p_.descent_rate_mps;
      fly_to(pad_, s.pos_ned_m.z(), 1.0, 0);
      if (off < p_.align_radius_m) sp.vel_ned_mps.z() = rate * (1 - off / (2 * p_.align_radius_m));
      return ModeStatus::kRunning;
    }
    case MarkerLandingPhase::kHold:
      if (seen) {
        phase_ = MarkerLandingPhase::kDescend;
      } else if (t_ - phase_start_t_ > p_.search_timeout_s) {
        phase_ = MarkerLandingPhase::kFailed;
        return ModeStatus::kFailed;
      }
      // Hover where it was lost, climbing back towards the search height (a wider view).
      fly_to(hold_.head<2>(), std::min(hold_.z(), -p_.search_alt_m), 1.0, 0.5);
      return ModeStatus::kRunning;
    case MarkerLandingPhase::kBlind:
      if (s.on_ground) break;
      fly_to(pad_, s.pos_ned_m.z(), 0.5, 0);
      sp.vel_ned_mps.z() = p_.final_descent_rate_mps;
      return ModeStatus::kRunning;
    case MarkerLandingPhase::kDone: return ModeStatus::kDone;
    case MarkerLandingPhase::kFailed: return ModeStatus::kFailed;
  }
  phase_ = MarkerLandingPhase::kDone;
  sp.vel_ned_mps = Eigen::Vector3d::Zero();
  return ModeStatus::kDone;
}

std::unique_ptr<ControlMode> make_marker_land(const LandingTargetSource* source, const Eigen::Vector2d& expected_pad_ne_m,
                                              const MarkerLandingParams& p) {
  return std::make_unique<MarkerLanding>(source, expected_pad_ne_m, p);
}

}  // namespace kestrel::kernel
