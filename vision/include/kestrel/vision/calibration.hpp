// Camera calibration from images (thesis 2.5.4): a chessboard for colour cameras, a (symmetric or
// asymmetric) circle grid for thermal ones — the heated plate behind a cut-out pattern shows warm
// circles on a cool background, found by trying the image and its negative — and the colour <->
// thermal extrinsics, by stereo calibration on views of one target or, for a distant scene, the
// rotation that best maps known pixel correspondences (eq. 2.14's "transformation calculated once").
// Results are CameraModels, written as OpenCV FileStorage YAML by camera.hpp.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

enum class PatternKind { Chessboard, Circles, AsymmetricCircles };

/// `cols` x `rows` inner corners (chessboard) or circles (per row, rows); `spacing_m` between
/// neighbouring corners/circles (for the asymmetric grid: between a row's circles' half-step).
struct Pattern {
  PatternKind kind = PatternKind::Chessboard;
  int cols = 9, rows = 6;
  double spacing_m = 0.025;
};

/// "chessboard", "circles", "acircles" (asymmetric circles); nullopt otherwise.
std::optional<PatternKind> parse_pattern_kind(const std::string& name);

/// The target's points in its own plane (z = 0), metres, in the order the finder returns them.
std::vector<cv::Point3f> pattern_points(const Pattern& p);

/// An image of the target: black squares / circles on white, `px_per_spacing` pixels per spacing,
/// with a white margin of one spacing; CV_8UC1. `inverted` gives white on black (a thermal target).
cv::Mat pattern_image(const Pattern& p, int px_per_spacing, bool inverted = false);

/// The target's image points, refined to sub-pixel (chessboard), or nullopt when it is not found.
std::optional<std::vector<cv::Point2f>> find_pattern(const cv::Mat& image, const Pattern& p);

struct CalibrationResult {
  CameraModel camera;
  double rms_px = 0;                      ///< reprojection error over all views
  std::vector<double> view_rms_px;        ///< per used view
  std::vector<size_t> used_views;         ///< indices of the images where the target was found
  std::vector<std::vector<cv::Point2f>> image_points;  ///< per used view
};

/// Calibrates intrinsics and distortion (k1 k2 p1 p2 k3) from images of the target. Throws
/// std::invalid_argument when fewer than 3 images show the target or the images differ in size.
CalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const Pattern& p, const std::string& name);

/// A rigid transform between two cameras: X_b = rotation * X_a + translation_m.
struct Extrinsics {
  cv::Matx33d rotation = cv::Matx33d::eye();
  cv::Vec3d translation_m{0, 0, 0};
  double rms_px = 0;
};

/// Stereo calibration with both cameras' intrinsics fixed, from simultaneous views of one target
/// (pairs where either camera misses the target are skipped). Throws std::invalid_argument when
/// fewer than 3 pairs remain.
Extrinsics stereo_extrinsics(const CameraModel& a, const std::vector<cv::Mat>& images_a, const CameraModel& b,
                             const std::vector<cv::Mat>& images_b, const Pattern& p);

/// The rotation b <- a from pixel correspondences of a distant scene (translation negligible):
/// Kabsch on the undistorted rays; rms_px is the reprojection error in b. At least 3 pairs.
Extrinsics rotation_from_correspondences(const CameraModel& a, const std::vector<cv::Point2d>& pixels_a,
                                         const CameraModel& b, const std::vector<cv::Point2d>& pixels_b);

/// Camera b's mounting on the PTU given camera a's and the transform between them.
Mounting mounting_from_extrinsics(const Mounting& a, const Extrinsics& a_to_b);

}  // namespace kestrel::vision
