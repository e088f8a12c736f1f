// From a camera's view of fiducial markers to the vehicle's pose (thesis 3.5): a map of markers with
// known poses in the world frame (z down, NED-aligned; markers on the floor face up), the camera-to-
// body calibration (where the camera sits and how it is turned on the body), and the solver that takes
// the corners of every mapped marker seen in one frame, solves the camera's pose from all of them at
// once (PnP, started from the best-conditioned single-marker solution — of its two IPPE candidates, the
// one whose attitude agrees with the prediction), applies the calibration and returns the body's
// pose with a covariance from the corner noise propagated through the projection (sigma^2 (J^T J)^-1
// over the filter's error coordinates). `MarkerNavigator` runs the marker detector
// (vision/markers.hpp) on a grey frame and feeds the solver: the path a real vehicle's camera takes.
//
// Corner order and marker frame are OpenCV's ArUco convention: corners top-left, top-right,
// bottom-right, bottom-left at (-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0); the
// marker's z axis leaves its face.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "kestrel/kernel/estimation/eskf.hpp"
#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/marker_map.hpp"

namespace kestrel::kernel {

struct MapMarker {
  int id = 0;
  double size_m = 0.2;                                   ///< side of the black square
  Eigen::Vector3d pos_m = Eigen::Vector3d::Zero();       ///< centre, world frame
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();     ///< marker-to-world rotation
  /// The four corners in the world frame, OpenCV's order.
  std::array<Eigen::Vector3d, 4> corners_world() const;
};

/// A marker lying on the floor (z = -height_m in the world frame), face up, its top edge towards
/// `heading_rad` (clockwise from world x, as a yaw).
MapMarker floor_marker(int id, double size_m, double x_m, double y_m, double heading_rad, double height_m = 0);

using MarkerMapById = std::map<int, MapMarker>;

/// The markers of a marker map (vision/marker_map.hpp: built online while flying and optimised, or
/// loaded from its JSON) placed in the world frame, the map frame's pose in the world being
/// (`rot_world_map`, `pos_world_map_m`).
MarkerMapById world_markers(const vision::MarkerMap& map, const Eigen::Matrix3d& rot_world_map,
                            const Eigen::Vector3d& pos_world_map_m);

/// Camera-to-body calibration: camera-frame vectors to body axes, and the camera's centre in the body.
struct CameraMount {
  Eigen::Matrix3d rot_body_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pos_body_m = Eigen::Vector3d::Zero();
};
/// The mount of `cam` on its pan-tilt unit held at `ptu` (vision/camera.hpp's mounting, eq. 2.13).
CameraMount camera_mount(const vision::CameraModel& cam, const vision::PtuAngles& ptu);

/// The corners of one mapped marker seen in a frame, and its single-marker pose candidates
/// (marker-to-camera rotation vector and translation, OpenCV's), best first.
struct SeenMarker {
  const MapMarker* marker = nullptr;
  std::array<Eigen::Vector2d, 4> corners_px;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> candidates;  ///< (rvec, tvec)
};

struct LocateParams {
  double pixel_sigma = 0.5;        ///< corner noise assumed for the covariance
  double max_reprojection_px = 3;  ///< the joint solution is refused above this RMS reprojection
};

/// The body's pose from the markers seen in one frame taken at `t_s`; `predicted` (may be null)
/// chooses between the IPPE candidates of the starting marker. Empty when nothing usable was seen or
/// the solution reprojects badly.
std::optional<PoseFix> locate_body(const std::vector<SeenMarker>& seen, const vision::CameraModel& cam,
                                   const CameraMount& mount, double t_s, const NavEstimate* predicted,
                                   const LocateParams& p = {});

/// The covariance of a pose solved from pixels, sigma^2 (J^T J)^-1, with J the numeric Jacobian of
/// `pixels_at(dp_world, dth_body)` (all the pixels stacked, at the solution perturbed by dp, dth);
/// empty when the pixels do not determine the pose (J^T J near singular).
std::optional<Eigen::Matrix<double, 6, 6>> pose_covariance(
    const std::function<Eigen::VectorXd(const Eigen::Vector3d&, const Eigen::Vector3d&)>& pixels_at, double pixel_sigma);

/// The RMS reprojection error (pixels) of `seen`'s corners from a body pose.
double reprojection_rms_px(const std::vector<SeenMarker>& seen, const vision::CameraModel& cam,
                           const CameraMount& mount, const Eigen::Vector3d& pos_m, const Eigen::Quaterniond& att);

}  // namespace kestrel::kernel
