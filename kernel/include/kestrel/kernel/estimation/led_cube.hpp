// Cooperative navigation (thesis 3.4): a ground robot's camera sees the LED cube a UAV carries and
// works out the UAV's pose from it. `LedCube` is the LEDs' layout in the UAV's body frame (each LED
// told apart by its colour, so the correspondences are known); `locate_uav` solves the cube's pose in
// the robot's camera (PnP on the LED centroids), chains it with the camera's pose in the world (the
// robot's own pose and its camera mount) and the cube's mounting, and returns the UAV body's pose in
// the world with a covariance from the centroid noise (sigma^2 (J^T J)^-1, the filter's error
// coordinates) — the relative-pose correction the robot sends the UAV.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/estimation/eskf.hpp"
#include "kestrel/vision/camera.hpp"

namespace kestrel::kernel {

struct LedCube {
  std::vector<Eigen::Vector3d> leds_body_m;  ///< LED positions in the UAV body frame
  /// The eight corners of a cube of side `side_m` centred at `centre_body_m`.
  static LedCube cube(double side_m, const Eigen::Vector3d& centre_body_m);
};

/// A camera's pose in the world: camera-to-world rotation and optical centre.
struct CameraPoseWorld {
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pos_m = Eigen::Vector3d::Zero();
};

/// The LED pixels `leds_px` (in the cube's order) seen by `cam` at `camera`; `predicted` (may be
/// null) starts the solver (otherwise SQPnP). Empty with fewer than 4 LEDs or a bad reprojection.
std::optional<PoseFix> locate_uav(const LedCube& cube, const std::vector<Eigen::Vector2d>& leds_px,
                                  const vision::CameraModel& cam, const CameraPoseWorld& camera, double t_s,
                                  const NavEstimate* predicted, double pixel_sigma = 0.5,
                                  double max_reprojection_px = 3.0);

/// Where the LEDs of a UAV at (pos, att) appear in the camera; false when one is behind it or out of the image.
bool project_leds(const LedCube& cube, const Eigen::Vector3d& pos_m, const Eigen::Quaterniond& att,
                  const vision::CameraModel& cam, const CameraPoseWorld& camera, std::vector<Eigen::Vector2d>& px);

}  // namespace kestrel::kernel
