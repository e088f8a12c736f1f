// Detection overlays: the frame with each detection's box, class and score drawn on it, written as
// a PNG complete-or-absent (core::AtomicFile). Where a person would look to judge a detector.
#pragma once

#include <filesystem>
#include <vector>

#include "kestrel/vision/detection.hpp"

namespace kestrel::vision {

/// BGR copy of `grey8` with the detections drawn (person red, car blue, bicycle green, vehicle cyan).
cv::Mat draw_detections(const cv::Mat& grey8, const std::vector<Detection>& detections);

/// Writes `image` as a PNG at `path` atomically; throws std::runtime_error if it cannot.
void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace kestrel::vision
