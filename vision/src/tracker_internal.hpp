// Internals of the vehicle tracker (tracker.cpp, tracker_measure.cpp): the image measurements — warm
// blobs in a thermal window, the colour blob in HSV space with its adaptive threshold — and the
// constant-velocity ground filter.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace kestrel::vision::detail {

/// A connected group of warm pixels: its centroid (pixel), area and peak level.
struct WarmBlob {
  cv::Point2d centroid;
  int area_px = 0;
  int peak = 0;
};

/// The warm blobs of `thermal` inside `window` (clipped to the image): the window's extreme value must
/// exceed its mean by `min_contrast`; blobs are the connected pixels within `delta` of it, looked for in
/// `blob_window` (clipped to the window; empty: the whole window).
std::vector<WarmBlob> window_blobs(const cv::Mat& thermal, cv::Rect window, int min_contrast, int delta,
                                   cv::Rect blob_window = {});
/// The warm blobs of a whole frame: connected pixels at least `level`.
std::vector<WarmBlob> frame_blobs(const cv::Mat& thermal, int level);

/// Colours in the HSV cone (x = S cos H, y = S sin H, z = V), where Euclidean distance compares hue
/// only as far as the colour is saturated.
cv::Vec3f cone_of_bgr(const cv::Vec3b& bgr);
/// The median cone colour of the (2r+1)^2 patch around `px` (clipped).
std::optional<cv::Vec3f> patch_colour(const cv::Mat& bgr, cv::Point2d px, int r);

struct ColourBlob {
  cv::Point2d centroid;
  int area_px = 0;
  double rect_area_px = 0;  ///< its minimum-area rectangle
  cv::Vec3f mean;  ///< cone colour of its pixels
  double threshold = 0;
};
/// The colour blob around `seed` in `window`: pixels closer to `model` than a threshold set between the
/// model and the window's mean colour (half their distance, clamped to [min_thr, max_thr]); the
/// connected component nearest `seed` (within `max_seed_px`) joined by the next nearest ones while their
/// minimum-area rectangle fits `max_car_px` (length, width); its centre is the rectangle's.
std::optional<ColourBlob> colour_blob(const cv::Mat& bgr, cv::Rect window, cv::Point2d seed, const cv::Vec3f& model,
                                      double min_thr, double max_thr, double max_seed_px, cv::Size2d max_car_px);

/// A constant-velocity Kalman filter per axis (east, north).
struct GroundFilter {
  double x[2] = {0, 0}, v[2] = {0, 0};
  double p[2][3] = {{0, 0, 0}, {0, 0, 0}};  ///< per axis: var(x), cov(x, v), var(v)
  double t_s = 0;
  void init(double t, double e, double n, double sigma_m, double sigma_v);
  /// Position predicted at t (without changing the state).
  cv::Point2d predict_at(double t) const;
  void update(double t, double e, double n, double sigma_m, double accel_sigma);
};

}  // namespace kestrel::vision::detail
