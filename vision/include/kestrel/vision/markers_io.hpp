// What `kestrel vision markers` reads and writes: frames from image files and videos (a video that
// ends before the frames its header announces is refused), one JSON line per frame with every
// marker's corners and pose, and overlays (corners, ids and the pose's axes drawn on the frame).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/markers.hpp"

namespace kestrel::vision {

/// The frames of a list of inputs, in order: a PNG or JPEG file is one frame (read through
/// image_io's bounded reader), anything else is opened as a video (OpenCV's FFmpeg backend) and
/// gives its frames named "FILE#N" (N from 0). Throws core::InputError naming the file and what was
/// expected: a file that is neither, a truncated image, a video that ends before the frame count
/// its header announces, a frame of another size than the video's first.
class MarkerFrames {
 public:
  explicit MarkerFrames(std::vector<std::filesystem::path> inputs);
  ~MarkerFrames();
  MarkerFrames(const MarkerFrames&) = delete;
  MarkerFrames& operator=(const MarkerFrames&) = delete;
  /// The next frame (grey, CV_8UC1) and its name; false after the last.
  bool next(cv::Mat& grey, std::string& name);
  /// The file the last frame came from.
  const std::filesystem::path& current_file() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// {"image": NAME, "markers": [{"id", "corners": [[x, y] x 4], "rvec": [3], "tvec": [3],
/// "reprojection_px", "ambiguous"}]} without the trailing newline (pixels to 1e-3, metres and
/// radians to 1e-6).
std::string markers_json_line(const std::string& name, const std::vector<MarkerObservation>& obs);

/// A BGR copy of `grey` with every marker's outline (corner 0 marked), id and pose axes (x red, y
/// green, z blue, half the marker's side long; ambiguous poses in grey).
cv::Mat draw_markers(const cv::Mat& grey, const std::vector<MarkerObservation>& obs, const CameraModel& camera,
                     double size_m);

}  // namespace kestrel::vision
