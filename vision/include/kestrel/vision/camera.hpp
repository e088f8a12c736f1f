// Camera models for the vision services: a pinhole camera with OpenCV's distortion model (thesis
// eq. 2.3-2.8: radial k1..k3, tangential p1 p2, optionally rational k4..k6), its image size, time
// offset and its mounting on the pan-tilt unit (PTU) under the body (eq. 2.13). Coordinates: the
// camera frame is OpenCV's (x right, y down, z along the optical axis); the body frame is
// forward-right-down; the PTU frame equals the body frame at pan 0, tilt 0 (looking forward), pan
// turns about body down (positive to the right), tilt turns the view down below the horizon (90 =
// straight down, image top towards the nose). Cameras are read from and written to OpenCV
// FileStorage YAML (camera_matrix, distortion_coefficients, image_width/height, plus the mounting).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace kestrel::vision {

/// Where a camera sits: the PTU's pivot in the body frame, the camera's centre in the PTU frame and
/// the rotation taking camera-frame vectors into the PTU frame (nominally `nominal_camera_to_ptu()`:
/// optical axis = PTU forward, image right = PTU right, image down = PTU down).
struct Mounting {
  cv::Vec3d ptu_pivot_body_m{0, 0, 0};
  cv::Vec3d camera_offset_ptu_m{0, 0, 0};
  cv::Matx33d camera_to_ptu = cv::Matx33d(0, 0, 1, 1, 0, 0, 0, 1, 0);
};
cv::Matx33d nominal_camera_to_ptu();

/// Pan and tilt of the PTU in degrees (tilt below the horizon; 90 = nadir).
struct PtuAngles {
  double pan_deg = 0;
  double tilt_deg = 90;
};

/// Rotation taking PTU-frame vectors into the body frame for the given angles.
cv::Matx33d ptu_to_body(const PtuAngles& ptu);

class CameraModel {
 public:
  CameraModel() = default;
  /// A camera with the given intrinsics; `distortion` has 0, 4, 5 or 8 coefficients (k1 k2 p1 p2
  /// [k3 [k4 k5 k6]]). Throws std::invalid_argument on a non-positive size or focal length.
  CameraModel(std::string name, cv::Size image_size, const cv::Matx33d& camera_matrix,
              std::vector<double> distortion = {});
  /// An undistorted camera of `image_size` whose horizontal field of view is `hfov_deg`, square
  /// pixels, principal point in the centre.
  static CameraModel from_fov(std::string name, cv::Size image_size, double hfov_deg);

  const std::string& name() const { return name_; }
  cv::Size image_size() const { return size_; }
  const cv::Matx33d& camera_matrix() const { return k_; }
  const std::vector<double>& distortion() const { return dist_; }
  double hfov_deg() const;
  double vfov_deg() const;

  /// Seconds by which this camera's image stamps are late: a frame stamped t was exposed at
  /// t - time_offset_s().
  double time_offset_s() const { return time_offset_s_; }
  void set_time_offset_s(double s) { time_offset_s_ = s; }
  const Mounting& mounting() const { return mount_; }
  void set_mounting(const Mounting& m) { mount_ = m; }
  void set_intrinsics(const cv::Matx33d& camera_matrix, std::vector<double> distortion);

  /// Eq. 2.6-2.8: normalised undistorted coordinates (x', y') to a distorted pixel (u, v).
  cv::Point2d distort(cv::Point2d normalised) const;
  /// Eq. 2.5-2.8: a point in the camera frame to a pixel; false when z <= 0 (behind the camera).
  bool project(const cv::Vec3d& p_cam, cv::Point2d& pixel) const;
  /// The inverse of `distort`: a pixel to normalised undistorted coordinates, by iteration to
  /// 1e-12 (robust for the distortions real lenses have inside the image).
  cv::Point2d undistort(cv::Point2d pixel) const;
  /// The ray through a pixel, in the camera frame, with z = 1.
  cv::Vec3d ray(cv::Point2d pixel) const { auto n = undistort(pixel); return {n.x, n.y, 1.0}; }
  bool inside(cv::Point2d pixel) const {
    return pixel.x >= -0.5 && pixel.y >= -0.5 && pixel.x < size_.width - 0.5 && pixel.y < size_.height - 0.5;
  }

 private:
  std::string name_ = "camera";
  cv::Size size_{640, 480};
  cv::Matx33d k_ = cv::Matx33d::eye();
  std::vector<double> dist_;
  double time_offset_s_ = 0;
  Mounting mount_;
};

/// The per-pixel rays of a camera, computed once (eq. 2.7 as a lookup table, as the thesis does):
/// `x`/`y` hold the normalised undistorted coordinates of every pixel centre (row-major), and the
/// OpenCV undistortion maps rectify a frame to the same camera without distortion.
struct RayGrid {
  explicit RayGrid(const CameraModel& cam);
  cv::Size size;
  std::vector<float> x, y;
  cv::Mat map1, map2;  ///< cv::initUndistortRectifyMap (CV_16SC2 + CV_16UC1), for cv::remap
  /// A frame of this camera rectified (distortion removed, same camera matrix).
  cv::Mat undistort_image(const cv::Mat& frame) const;
};

/// Reads a camera from OpenCV FileStorage YAML: camera_matrix (3x3), distortion_coefficients
/// (4, 5 or 8 values, as a row or a column), image_width and image_height (or image_size [w, h]);
/// optional name, time_offset_s, ptu_pivot_body_m (3x1), camera_offset_ptu_m (3x1),
/// camera_to_ptu (3x3 rotation). Throws core::InputError naming the file and what was expected.
CameraModel read_camera_yaml(const std::string& path);
/// The same from YAML text (`source` names it in errors).
CameraModel parse_camera_yaml(const std::string& text, const std::string& source);
/// Writes every field `read_camera_yaml` reads, atomically.
void write_camera_yaml(const std::string& path, const CameraModel& cam);
/// The same as YAML text.
std::string camera_yaml(const CameraModel& cam);

}  // namespace kestrel::vision
