// Synthetic views of markers for tests, benchmarks and the simulator: a camera (intrinsics and
// distortion) at a known pose looking at markers placed anywhere in 3-D (a marker map, a board, a
// pad), each drawn with its white quiet zone on a plain or textured background. Every pixel is
// ray-traced to the marker planes (so lens distortion is exact), supersampled and averaged, then
// the sensor's blur and noise are added. The true corner pixels come back for scoring.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/marker_map.hpp"
#include "kestrel/vision/markers.hpp"

namespace kestrel::vision {

struct MarkerRenderOptions {
  int supersample = 3;          ///< samples per pixel along each axis
  int quiet_cells = 2;          ///< white border around each marker, in cells (OpenCV 4.6 misses many
                                ///< markers with a 1-cell border on a grey background)
  double background = 110;      ///< grey level of the background
  double texture = 15;          ///< amplitude of the background's smooth random texture (0: plain)
  double blur_sigma_px = 0.6;   ///< optics
  double noise_sigma = 2.0;     ///< 8-bit levels, Gaussian
  std::uint64_t seed = 1;       ///< noise and texture
};

struct RenderedMarker {
  int id = -1;
  std::array<cv::Point2d, 4> corners{};  ///< true pixels of the black square's corners (OpenCV order)
  bool visible = false;                  ///< every corner inside the image, the face towards the camera
};

/// A grey frame (CV_8UC1, the camera's size) of `markers` (poses in a world frame) seen from a
/// camera whose pose maps world points into the camera frame (`rvec`, `tvec`). `truth`, when given,
/// receives every marker's true corners.
cv::Mat render_markers(const CameraModel& camera, const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                       const MarkerDictionary& dictionary, const std::vector<MapMarker>& markers,
                       const MarkerRenderOptions& options = {}, std::vector<RenderedMarker>* truth = nullptr);

}  // namespace kestrel::vision
