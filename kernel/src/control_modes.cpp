// Control laws for the flight node (see control_modes.hpp for their contracts).
#include "kestrel/kernel/control_modes.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "kestrel/kernel/control/path.hpp"

namespace kestrel::kernel {

namespace {

double heading_of(const Eigen::Vector2d& v, double fallback) {
  return v.norm() > 0.5 ? std::atan2(v.y(), v.x()) : fallback;
}

/// Velocity set-point that drives the position to `target` with speed capped at `speed`.
Eigen::Vector3d position_hold(const VehicleState& s, const Eigen::Vector3d& target, double speed,
                              const ControlGains& g) {
  Eigen::Vector3d err = target - s.pos_ned_m;
  Eigen::Vector2d vh = err.head<2>() * g.pos_gain_per_s;
  if (vh.norm() > speed) vh *= speed / vh.norm();
  double vd = std::clamp(err.z() * g.alt_gain_per_s, -g.climb_rate_mps, g.descent_rate_mps);
  return {vh.x(), vh.y(), vd};
}

class Takeoff final : public ControlMode {
 public:
  Takeoff(const VehicleState& s, double alt_m, const ControlGains& g)
      : target_(s.pos_ned_m.x(), s.pos_ned_m.y(), -alt_m), yaw_(s.yaw_rad), g_(g) {}
  const char* name() const override { return "takeoff"; }
  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    sp.vel_ned_mps = position_hold(s, target_, 1.0, g_);
    if (s.on_ground) sp.vel_ned_mps.z() = -g_.climb_rate_mps;  // break ground contact decisively
    sp.yaw_rad = yaw_;
    bool at_alt = std::abs(s.pos_ned_m.z() - target_.z()) < g_.alt_tolerance_m;
    return at_alt && std::abs(s.vel_ned_mps.z()) < 0.2 ? ModeStatus::kDone : ModeStatus::kRunning;
  }

 private:
  Eigen::Vector3d target_;
  double yaw_;
  ControlGains g_;
};

class Hover final : public ControlMode {
 public:
  Hover(const VehicleState& s, const ControlGains& g) : target_(s.pos_ned_m), yaw_(s.yaw_rad), g_(g) {}
  const char* name() const override { return "hover"; }
  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    sp.vel_ned_mps = position_hold(s, target_, 3.0, g_);
    sp.yaw_rad = yaw_;
    return ModeStatus::kRunning;  // hover never completes: a chart leaves it
  }

 private:
  Eigen::Vector3d target_;
  double yaw_;
  ControlGains g_;
};

class GoTo final : public ControlMode {
 public:
  GoTo(const Eigen::Vector3d& target, double speed, const ControlGains& g)
      : target_(target), speed_(speed), g_(g) {}
  const char* name() const override { return "goto"; }
  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    Eigen::Vector3d err = target_ - s.pos_ned_m;
    double dist_h = err.head<2>().norm();
    // Speed profile: decelerate so as to stop at the target.
    double v = std::min(speed_, std::sqrt(2 * g_.path_accel_mps2 * dist_h));
    sp.vel_ned_mps = position_hold(s, target_, v, g_);
    sp.yaw_rad = heading_of(err.head<2>(), s.yaw_rad);
    bool arrived = err.norm() < g_.arrive_radius_m && s.vel_ned_mps.norm() < g_.arrive_speed_mps;
    return arrived ? ModeStatus::kDone : ModeStatus::kRunning;
  }

 private:
  Eigen::Vector3d target_;
  double speed_;
  ControlGains g_;
};

class FollowPath final : public ControlMode {
 public:
  FollowPath(std::vector<Eigen::Vector3d> pts, double speed, const ControlGains& g)
      : pts_(std::move(pts)), speed_(speed), g_(g) {}
  const char* name() const override { return "follow_path"; }

  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    if (pts_.size() < 2) return pts_.empty() ? ModeStatus::kFailed : finish(s, sp);
    // Advance to the next segment once the vehicle passes the end of the current one.
    while (seg_ + 1 < pts_.size()) {
      Eigen::Vector3d a = pts_[seg_], b = pts_[seg_ + 1];
      Eigen::Vector3d ab = b - a;
      double len = ab.norm();
      double along = len > 1e-9 ? (s.pos_ned_m - a).dot(ab) / len : len;
      if (along < len - 0.25 || seg_ + 2 == pts_.size()) break;
      ++seg_;
    }
    Eigen::Vector3d a = pts_[seg_], b = pts_[seg_ + 1];
    Eigen::Vector3d ab = b - a;
    double len = ab.norm();
    Eigen::Vector3d dir = len > 1e-9 ? Eigen::Vector3d(ab / len) : Eigen::Vector3d::Zero();
    double along = std::clamp((s.pos_ned_m - a).dot(dir), 0.0, len);
    Eigen::Vector3d closest = a + dir * along;
    double remaining = len - along;

    // Speed profile: the speed allowed at the end of this segment depends on the corner there.
    double v_end = 0;
    if (seg_ + 2 < pts_.size()) {
      Eigen::Vector3d next = pts_[seg_ + 2] - b;
      double c = next.norm() > 1e-9 ? dir.dot(next / next.norm()) : 1.0;  // cos of turn angle
      v_end = c >= 0.999 ? speed_ : std::max(g_.corner_speed_mps, speed_ * std::max(0.0, c));
    }
    // Brake early by the distance covered during the velocity response lag.
    double braking = std::max(0.0, remaining - s.ground_speed_mps() * g_.lag_lookahead_s);
    double v = std::min(speed_, std::sqrt(v_end * v_end + 2 * g_.path_accel_mps2 * braking));
    if (seg_ + 2 == pts_.size() && remaining < g_.arrive_radius_m) return finish(s, sp);

    Eigen::Vector3d cross = closest - s.pos_ned_m;  // cross-track correction towards the path
    sp.vel_ned_mps = dir * v + cross * g_.cross_track_gain_per_s;
    sp.yaw_rad = heading_of(dir.head<2>(), s.yaw_rad);
    return ModeStatus::kRunning;
  }

 private:
  ModeStatus finish(const VehicleState& s, Setpoint& sp) {
    sp.vel_ned_mps = position_hold(s, pts_.back(), 1.0, g_);
    sp.yaw_rad = s.yaw_rad;
    bool stopped = (pts_.back() - s.pos_ned_m).norm() < g_.arrive_radius_m &&
                   s.vel_ned_mps.norm() < g_.arrive_speed_mps;
    return stopped ? ModeStatus::kDone : ModeStatus::kRunning;
  }

  std::vector<Eigen::Vector3d> pts_;
  double speed_;
  ControlGains g_;
  size_t seg_ = 0;
};

class Land final : public ControlMode {
 public:
  Land(const Eigen::Vector2d& point, const ControlGains& g) : point_(point), g_(g) {}
  const char* name() const override { return "land"; }
  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    if (s.on_ground) {
      sp.vel_ned_mps.setZero();
      return ModeStatus::kDone;
    }
    Eigen::Vector2d err = point_ - s.pos_ned_m.head<2>();
    Eigen::Vector2d vh = err * g_.pos_gain_per_s;
    if (vh.norm() > 2.0) vh *= 2.0 / vh.norm();
    // Descend only when over the point; slow down close to the ground.
    double rate = s.alt_m() > g_.final_descent_alt_m ? g_.descent_rate_mps : g_.final_descent_rate_mps;
    double vd = err.norm() < 1.0 ? rate : 0.0;
    sp.vel_ned_mps = {vh.x(), vh.y(), vd};
    sp.yaw_rad = s.yaw_rad;
    return ModeStatus::kRunning;
  }

 private:
  Eigen::Vector2d point_;
  ControlGains g_;
};

class FollowSpline final : public ControlMode {
 public:
  FollowSpline(std::vector<Eigen::Vector3d> pts, double speed, const ControlGains& g) : g_(g) {
    PathLimits lim;
    lim.cruise_speed_mps = speed;
    lim.lateral_accel_mps2 = g.lateral_accel_mps2;
    lim.long_accel_mps2 = g.path_accel_mps2;
    lim.corner_blend_m = g.corner_blend_m;
    try {
      path_.emplace(pts, lim);
    } catch (const std::invalid_argument&) {
    }
  }
  const char* name() const override { return "follow_path"; }

  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    if (!path_) return ModeStatus::kFailed;
    const auto& smp = path_->samples();
    idx_ = path_->closest(s.pos_ned_m, idx_);
    const PathSample& c = smp[idx_];
    double remaining = path_->length_m() - c.s_m;
    if (remaining < g_.arrive_radius_m || idx_ + 1 == smp.size()) {
      sp.vel_ned_mps = position_hold(s, smp.back().pos, 1.0, g_);
      sp.yaw_rad = s.yaw_rad;
      bool stopped = (smp.back().pos - s.pos_ned_m).norm() < g_.arrive_radius_m &&
                     s.vel_ned_mps.norm() < g_.arrive_speed_mps;
      return stopped ? ModeStatus::kDone : ModeStatus::kRunning;
    }
    // Look ahead along the speed profile by the distance covered in the velocity loop's lag.
    double v = c.speed_mps;
    for (size_t i = idx_; i < smp.size() && smp[i].s_m < c.s_m + 0.6 * c.speed_mps + 1.0; ++i)
      v = std::min(v, smp[i].speed_mps + 0.5);
    v = std::max(v, std::min(0.5, c.speed_mps));
    Eigen::Vector3d off = c.pos - s.pos_ned_m;
    Eigen::Vector3d cross = off - c.tangent * c.tangent.dot(off);
    Eigen::Vector3d corr = cross * g_.cross_track_gain_per_s;
    if (corr.norm() > g_.max_cross_correction_mps) corr *= g_.max_cross_correction_mps / corr.norm();
    sp.vel_ned_mps = c.tangent * v + corr;
    sp.accel_ned_mps2 = c.curvature * v * v;
    sp.yaw_rad = heading_of(c.tangent.head<2>(), s.yaw_rad);
    return ModeStatus::kRunning;
  }

 private:
  std::optional<SplinePath> path_;
  ControlGains g_;
  size_t idx_ = 0;
};

class VisionLand final : public ControlMode {
 public:
  VisionLand(const LandingTargetSource* src, const ControlGains& g, double lost_after_s)
      : src_(src), g_(g), lost_after_s_(lost_after_s) {}
  const char* name() const override { return "vision_land"; }
  ModeStatus update(const VehicleState& s, double dt, Setpoint& sp) override {
    t_ += dt;
    if (s.on_ground) return ModeStatus::kDone;
    double seen = 0;
    auto pad = src_ ? src_->pad_ned_m(seen) : std::nullopt;
    if (pad) last_pad_ = pad, last_seen_mode_t_ = t_;
    if (!last_pad_ || t_ - last_seen_mode_t_ > lost_after_s_) return ModeStatus::kFailed;
    Land inner(last_pad_->head<2>(), g_);
    return inner.update(s, dt, sp);
  }

 private:
  const LandingTargetSource* src_;
  ControlGains g_;
  double lost_after_s_;
  double t_ = 0, last_seen_mode_t_ = 0;
  std::optional<Eigen::Vector3d> last_pad_;
};

}  // namespace

std::unique_ptr<ControlMode> make_follow_spline(std::vector<Eigen::Vector3d> points_ned_m, double speed_mps,
                                                const ControlGains& g) {
  return std::make_unique<FollowSpline>(std::move(points_ned_m), speed_mps, g);
}
std::unique_ptr<ControlMode> make_vision_land(const LandingTargetSource* source, const ControlGains& g,
                                              double lost_after_s) {
  return std::make_unique<VisionLand>(source, g, lost_after_s);
}

std::unique_ptr<ControlMode> make_takeoff(const VehicleState& s, double alt_m, const ControlGains& g) {
  return std::make_unique<Takeoff>(s, alt_m, g);
}
std::unique_ptr<ControlMode> make_hover(const VehicleState& s, const ControlGains& g) {
  return std::make_unique<Hover>(s, g);
}
std::unique_ptr<ControlMode> make_goto(const Eigen::Vector3d& target_ned_m, double speed_mps,
                                       const ControlGains& g) {
  return std::make_unique<GoTo>(target_ned_m, speed_mps, g);
}
std::unique_ptr<ControlMode> make_follow_path(std::vector<Eigen::Vector3d> points_ned_m, double speed_mps,
                                              const ControlGains& g) {
  return std::make_unique<FollowPath>(std::move(points_ned_m), speed_mps, g);
}
std::unique_ptr<ControlMode> make_land(const Eigen::Vector2d& point_ne_m, const ControlGains& g) {
  return std::make_unique<Land>(point_ne_m, g);
}

}  // namespace kestrel::kernel
