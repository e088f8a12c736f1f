// The ground robot and its camera link to the UAV (see ground_robot.hpp).
#include "kestrel/kernel/sim/ground_robot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace kestrel::kernel::sim {

GroundRobot::GroundRobot(std::vector<Eigen::Vector2d> route, const GroundRobotParams& p) : route_(std::move(route)), p_(p) {
  if (route_.size() < 2) throw std::invalid_argument("GroundRobot: a route needs at least two points");
  xy_ = route_[0];
  const Eigen::Vector2d d = route_[1] - route_[0];
  yaw_ = std::atan2(d.y(), d.x());
}

Eigen::Matrix3d GroundRobot::rot() const { return Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

void GroundRobot::step(double dt) {
  Eigen::Vector2d to = route_[next_] - xy_;
  if (to.norm() < p_.waypoint_radius_m) {
    next_ = (next_ + 1) % route_.size();
    to = route_[next_] - xy_;
  }
  double err = std::atan2(to.y(), to.x()) - yaw_;
  err = std::remainder(err, 2 * std::numbers::pi);
  const double turn = std::clamp(2.0 * err, -p_.max_turn_rate_radps, p_.max_turn_rate_radps);
  yaw_ += turn * dt;
  yaw_rate_ = turn;
  const double v = p_.speed_mps * std::max(0.0, std::cos(err));  // slow down in sharp turns
  vel_ = v * Eigen::Vector2d(std::cos(yaw_), std::sin(yaw_));
  xy_ += vel_ * dt;
}

CoopRobotLink::CoopRobotLink(const GroundRobot& robot, const RigidBody& uav, LedCube cube, vision::CameraModel cam,
                             const vision::PtuAngles& ptu, const CoopLinkParams& p)
    : robot_(robot), uav_(uav), cube_(std::move(cube)), cam_(std::move(cam)), mount_(camera_mount(cam_, ptu)), p_(p),
      rng_(p.seed ^ 0x434f4f50ULL) {}

CameraPoseWorld CoopRobotLink::camera_pose() const {
  const Eigen::Matrix3d r = robot_.rot();
  return {r * mount_.rot_body_cam, robot_.pos_m() + r * mount_.pos_body_m};
}

StationTarget CoopRobotLink::true_station() const {
  StationTarget s;
  const Eigen::Matrix3d r = robot_.rot();
  s.pos_m = robot_.pos_m() + r * p_.station_robot_m;
  // The station moves with the robot and swings with its turns.
  s.vel_mps = robot_.vel_mps() + Eigen::Vector3d(0, 0, robot_.yaw_rate_radps()).cross(r * p_.station_robot_m);
  s.yaw_rad = robot_.yaw_rad();
  return s;
}

void CoopRobotLink::poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) {
  if (t_s + 1e-9 < next_s_) return;
  while (next_s_ <= t_s + 1e-9) next_s_ += 1.0 / p_.rate_hz;
  ++frames_;
  const CameraPoseWorld cam_pose = camera_pose();
  const auto& s = uav_.state();
  std::vector<Eigen::Vector2d> px;
  if (!project_leds(cube_, s.pos_ned_m, s.att, cam_, cam_pose, px)) return;
  for (auto& q : px) q += Eigen::Vector2d(rng_.normal(p_.pixel_noise_px), rng_.normal(p_.pixel_noise_px));
  auto fix = locate_uav(cube_, px, cam_, cam_pose, t_s, predicted, p_.pixel_noise_px);
  if (!fix) return;
  range_m_ = (fix->pos_m - cam_pose.pos_m).norm();
  station_ = true_station();  // sent with the correction: the robot knows where it is
  out.push_back(*fix);
  ++sent_;
}

}  // namespace kestrel::kernel::sim
