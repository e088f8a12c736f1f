// The thesis-style body detector on a radiometric frame seen straight down (thesis 2.5.5: warm
// regions, their moment ellipses measured in metres by eq. 2.1-2.2, kept when body-sized and
// body-shaped), as the search-and-rescue mission (tasks/src/sar_vision.cpp) and the kernel's vision
// node (kernel/src/vision_node.cpp) run it on the synthetic thermal sensor's frames; and the
// footprint a frame counts as looked at (T_frame of the saliency map) once the margin where it takes
// no detection is left out.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "kestrel/vision/saliency.hpp"

namespace kestrel::vision {

class CameraModel;

/// The detector's limits (temperature, then an ellipse sized by eq. 2.1-2.2).
struct BodyFilter {
  double min_contrast_c = 5;      ///< warmer than the surroundings (mean over background_m) by this
  double background_m = 4;
  double saturated_c = 39.5;      ///< pixels this hot are engines, and what touches them is not a body
  double upright_min_m = 0.3, upright_max_m = 0.95;  ///< standing, seen from above: small
  double long_max_m = 2.4, long_min_ratio = 1.6;     ///< lying (or standing seen obliquely): long and narrow
  double max_ratio = 6;
  /// Warmer than its surroundings all round: in each of `surround_sectors` directions from its
  /// centroid, the ring from 2 px to 2 px + surround_m outside the region is cooler than the region's
  /// mean by this. A warm thing's edge (a road warmer or cooler than the ground, a car's body) has
  /// its own temperature on one side; a body, lying or standing, on a road or beside it, has not.
  double surround_contrast_c = 3;
  double surround_m = 0.6;
  int surround_sectors = 8;
  int edge_px = 12;               ///< regions this close to the image's edge are cut off: not taken
  double footprint_margin_m = 1;  ///< the pose's uncertainty: the footprint counted (T_frame) is shrunk by it
};

/// People in a radiometric frame (CV_32F, degrees C) seen straight down from `range_m` with a
/// horizontal field of view `hfov_deg`: each kept region's centroid, class "person", score its mean
/// contrast / 15 C clamped to [0, 1]. A region is kept when body-sized and body-shaped, not next to
/// saturated pixels and warmer than its surroundings all round (BodyFilter::surround_*).
std::vector<PixelDetection> detect_bodies(const cv::Mat& celsius, double range_m, double hfov_deg,
                                          const BodyFilter& filter);

/// Shrinks `frame.footprint` (make_saliency_frame's, seen straight down from `height_m` above the
/// ground at `ground_alt_m`) towards its middle by the edge margin where detect_bodies takes no
/// detection plus `filter.footprint_margin_m`: only where a body would surely be seen whole is it
/// counted as looked at.
void shrink_footprint(SaliencyFrame& frame, const CameraModel& cam, double height_m, double ground_alt_m,
                      const BodyFilter& filter);

}  // namespace kestrel::vision
