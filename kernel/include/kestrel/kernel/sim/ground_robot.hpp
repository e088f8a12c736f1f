// The ground robot of cooperative navigation (thesis 3.4) in the simulator (target kestrel::simcamera):
// a wheeled robot (unicycle kinematics, speed and turn-rate limited) driving a closed route on the
// floor, with a camera on a pan-tilt unit looking up at the UAV's LED cube. `CoopRobotLink` is the
// robot's side of the loop at its camera rate: the LEDs of the UAV's *true* pose projected into the
// robot's camera with Gaussian centroid noise (projected points, not a rendered image: the LED blobs'
// centroids are what the robot's image processing would give), PnP on them (estimation/led_cube.hpp)
// from the robot's own pose, and the result sent to the UAV as a pose fix together with the station it
// is to hold (a fixed offset in the robot's frame). The robot's pose is taken as known (its odometry
// error is not modelled); LEDs hidden by the cube itself are not modelled either (all eight are seen).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "kestrel/kernel/cooperative.hpp"
#include "kestrel/kernel/estimation/led_cube.hpp"
#include "kestrel/kernel/estimation/marker_nav.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/rng.hpp"
#include "kestrel/kernel/vision_flight_stack.hpp"

namespace kestrel::kernel::sim {

struct GroundRobotParams {
  double speed_mps = 0.4;
  double max_turn_rate_radps = 0.2;  ///< gentle: the station 3 m ahead swings by rate x 3 m/s in a turn
  double waypoint_radius_m = 0.3;
};

class GroundRobot {
 public:
  /// Starts on the first point of `route` (north, east), heading to the second; loops.
  GroundRobot(std::vector<Eigen::Vector2d> route, const GroundRobotParams& p = {});
  void step(double dt_s);
  Eigen::Vector3d pos_m() const { return {xy_.x(), xy_.y(), 0}; }
  Eigen::Vector3d vel_mps() const { return {vel_.x(), vel_.y(), 0}; }
  double yaw_rad() const { return yaw_; }
  double yaw_rate_radps() const { return yaw_rate_; }
  /// Body (forward-right-down) to world.
  Eigen::Matrix3d rot() const;

 private:
  std::vector<Eigen::Vector2d> route_;
  GroundRobotParams p_;
  Eigen::Vector2d xy_, vel_ = Eigen::Vector2d::Zero();
  double yaw_ = 0, yaw_rate_ = 0;
  size_t next_ = 1;
};

struct CoopLinkParams {
  double rate_hz = 25;
  double pixel_noise_px = 0.5;
  Eigen::Vector3d station_robot_m{3.0, 0, -2.0};  ///< the UAV's station in the robot's frame
  std::uint64_t seed = 1;
};

class CoopRobotLink final : public PoseFixSource, public StationSource {
 public:
  /// `robot` and `uav` must outlive the link; `cam` sits on the robot's pan-tilt unit held at `ptu`.
  CoopRobotLink(const GroundRobot& robot, const RigidBody& uav, LedCube cube, vision::CameraModel cam,
                const vision::PtuAngles& ptu, const CoopLinkParams& p);
  void poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) override;
  std::optional<StationTarget> station() const override { return station_; }
  /// The station where it truly is now (for scoring).
  StationTarget true_station() const;
  CameraPoseWorld camera_pose() const;
  int frames() const { return frames_; }
  int sent() const { return sent_; }
  double last_range_m() const { return range_m_; }

 private:
  const GroundRobot& robot_;
  const RigidBody& uav_;
  LedCube cube_;
  vision::CameraModel cam_;
  CameraMount mount_;
  CoopLinkParams p_;
  Rng rng_;
  double next_s_ = 0, range_m_ = 0;
  std::optional<StationTarget> station_;
  int frames_ = 0, sent_ = 0;
};

}  // namespace kestrel::kernel::sim
