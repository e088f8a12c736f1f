// The thesis's detection pipeline (Rudol 2011, section 2.5.5 and Algorithm 1): threshold the thermal
// image at body temperature (degrees C for a radiometric frame; for a relative 8-bit frame, a local
// contrast above the surrounding background), fit an ellipse to each region (second moments) and
// keep those whose axis ratio and size fit a human body seen from the frame's altitude by
// eq. 2.1-2.2 (FOV = 2 h tan(alpha/2), S_img = S_w w / FOV), then confirm each candidate with
// OpenCV's Haar cascades (Debian's opencv-data: full body, upper body) on the colour frame when one
// is given. Vehicles are found the same way with a car's size. Without a colour frame (HIT-UAV) the
// confirmation step cannot run and every size-filtered blob is reported. Scores are the blob's
// contrast mapped to [0, 1]; they are not calibrated probabilities.
#pragma once

#include <memory>
#include <string>

#include "kestrel/vision/detection.hpp"

namespace kestrel::vision {

struct ThesisConfig {
  double body_min_c = 28.0;           // radiometric threshold: clothed people read 30-34 C
  double body_max_c = 40.0;
  int contrast_window_px = 41;        // local background: mean over this square window
  double person_contrast = 72.0;      // 8-bit: grey levels above the local background (chosen on
  double car_contrast = 56.0;         // HIT-UAV val: best person + car F1 of 7 settings, docs/VISION.md)
  double hfov_deg = 45.0;             // horizontal field of view (HIT-UAV: DJI Zenmuse XT2, 13 mm)
  double person_min_m = 0.5, person_max_m = 2.2;  // S_w range of a person's longer axis
  double person_max_ratio = 4.0;      // major/minor axis
  double car_min_m = 2.8, car_max_m = 6.5;
  double car_max_ratio = 3.5;
  double default_altitude_m = 100.0;  // when the frame has no META row
  double default_range_factor = 1.5;  // ... and then accept sizes for altitude / f .. altitude * f
  std::string haar_dir;               // empty: the build's KESTREL_HAAR_DIR
};

/// S_img of eq. 2.2: pixels spanned by an object of `size_m` at slant range `range_m` (eq. 2.1 with
/// the frame's horizontal FOV and width).
double projected_size_px(double size_m, double range_m, double hfov_deg, int width_px);

std::unique_ptr<Detector> make_thesis_detector(const ThesisConfig& config = {});

}  // namespace kestrel::vision
