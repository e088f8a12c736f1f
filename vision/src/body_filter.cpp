// The thesis-style body detector on radiometric frames and the footprint it can vouch for (body_filter.hpp).
#include "kestrel/vision/body_filter.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180;

/// Region `k` of `labels` (bounding box `box`, centroid (cu, cvv), mean temperature `region_c`) is
/// warmer than the ring around it in every direction. The ring starts 2 px out (the optics' blur)
/// and is surround_m wide; it is split into sectors by the angle from the centroid, and in each
/// sector with pixels the upper quartile must be cooler than the region by surround_contrast_c.
/// The edge of a band warmer than the ground (a road in the sun) thresholds into long body-sized
/// fragments whose road side is as warm as they are; the ground along a cool road's edge likewise
/// has ground on its far side; a body is warmer than whatever it lies on, all round.
bool warmer_all_round(const cv::Mat& celsius, const cv::Mat& labels, int k, const cv::Rect& box, double cu,
                      double cvv, double region_c, double gsd, const BodyFilter& f) {
  const int r_in = 2, r_out = r_in + std::max(3, static_cast<int>(std::lround(f.surround_m / gsd)));
  const int sectors = std::clamp(f.surround_sectors, 1, 64);
  const cv::Rect outer = cv::Rect(box.x - r_out, box.y - r_out, box.width + 2 * r_out, box.height + 2 * r_out) &
                         cv::Rect(0, 0, celsius.cols, celsius.rows);
  const cv::Mat outside = labels(outer) != k;
  cv::Mat dist;
  cv::distanceTransform(outside, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<std::vector<float>> ring(static_cast<size_t>(sectors));
  constexpr double kTwoPi = 6.28318530717958647692;
  for (int y = 0; y < outer.height; ++y) {
    const float* d = dist.ptr<float>(y);
    const float* t = celsius.ptr<float>(outer.y + y) + outer.x;
    for (int x = 0; x < outer.width; ++x) {
      if (d[x] <= r_in || d[x] > r_out) continue;
      const double a = std::atan2(outer.y + y - cvv, outer.x + x - cu) + kTwoPi / 2;  // [0, 2 pi]
      ring[static_cast<size_t>(std::min(sectors - 1, static_cast<int>(a / kTwoPi * sectors)))].push_back(t[x]);
    }
  }
  // A sector's warm quarter: a road's continuation covering part of a sector (a sliver of road cut
  // off between the ground and a car's cool halo still runs on along the road) counts, noise does not.
  for (auto& r : ring) {
    if (r.size() < 4) continue;
    const auto q = r.begin() + static_cast<std::ptrdiff_t>(r.size() * 3 / 4);
    std::nth_element(r.begin(), q, r.end());
    if (region_c - *q < f.surround_contrast_c) return false;
  }
  return true;
}

}  // namespace

std::vector<PixelDetection> detect_bodies(const cv::Mat& celsius, double range_m, double hfov_deg,
                                          const BodyFilter& f) {
  // Thesis 2.5.5 on a radiometric frame: pixels warmer than their surroundings by min_contrast_c,
  // not saturated (a body is never as hot as an engine), grouped into regions; each region's
  // moment ellipse measured in metres by eq. 2.1-2.2 (ground sample distance at the slant range)
  // and kept when it has a body's size and shape seen from above.
  const double gsd = 2 * range_m * std::tan(hfov_deg * kDegToRad / 2) / celsius.cols;  // metres per pixel
  int window = static_cast<int>(f.background_m / gsd) | 1;
  window = std::clamp(window, 9, 201);
  cv::Mat bg, contrast, mask;
  cv::blur(celsius, bg, cv::Size(window, window), cv::Point(-1, -1), cv::BORDER_REFLECT);
  contrast = celsius - bg;
  mask = (contrast >= f.min_contrast_c) & (celsius < f.saturated_c);
  cv::Mat hot = celsius >= f.saturated_c;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<PixelDetection> out;
  for (int k = 1; k < n; ++k) {
    const cv::Rect box(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                       stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
    if (stats.at<int>(k, cv::CC_STAT_AREA) < 3) continue;
    // Cut by the image's edge: its shape is not the object's (the footprint given to the saliency
    // map leaves the same margin out, so such a place is not counted as looked at either).
    if (box.x < f.edge_px || box.y < f.edge_px || box.x + box.width > celsius.cols - f.edge_px ||
        box.y + box.height > celsius.rows - f.edge_px)
      continue;
    const cv::Mat region = labels(box) == k;
    const cv::Moments m = cv::moments(region, true);
    const double cxx = m.mu20 / m.m00 + 1.0 / 12, cyy = m.mu02 / m.m00 + 1.0 / 12, cxy = m.mu11 / m.m00;
    const double tr = cxx + cyy, disc = std::sqrt(std::max(0.0, tr * tr / 4 - (cxx * cyy - cxy * cxy)));
    const double major = 4 * std::sqrt(tr / 2 + disc) * gsd, minor = 4 * std::sqrt(std::max(1e-9, tr / 2 - disc)) * gsd;
    // Long and narrow (lying, or standing and seen obliquely: leaning away from the image centre),
    // or small (standing, seen from above); a warm patch is round and larger.
    const double ratio = major / minor;
    const bool long_narrow = major > f.upright_max_m && major <= f.long_max_m && ratio >= f.long_min_ratio;
    const bool small = major >= f.upright_min_m && major <= f.upright_max_m;
    if (!(long_narrow || small) || ratio > f.max_ratio) continue;
    // Next to an engine: the warm rim of a car's hood, not a body.
    cv::Rect near(box.x - 2, box.y - 2, box.width + 4, box.height + 4);
    near &= cv::Rect(0, 0, celsius.cols, celsius.rows);
    if (cv::countNonZero(hot(near)) > 0) continue;
    const double cu = box.x + m.m10 / m.m00, cvv = box.y + m.m01 / m.m00;
    if (!warmer_all_round(celsius, labels, k, box, cu, cvv, cv::mean(celsius(box), region)[0], gsd, f)) continue;
    const double mean = cv::mean(contrast(box), region)[0];
    out.push_back({"person", cu, cvv, std::clamp(mean / 15.0, 0.0, 1.0)});
  }
  return out;
}

void shrink_footprint(SaliencyFrame& frame, const CameraModel& cam, double height_m, double ground_alt_m,
                      const BodyFilter& f) {
  if (frame.footprint.empty()) return;
  const gis::LocalFrame mid(frame.footprint.front());
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> en;
  for (const auto& g : frame.footprint) {
    const auto e = mid.to_enu(g);
    en.emplace_back(e.e_m, e.n_m);
    centre += en.back();
  }
  centre /= static_cast<double>(en.size());
  const int w = cam.image_size().width, h = cam.image_size().height;
  const double gsd = 2 * height_m * std::tan(cam.hfov_deg() * kDegToRad / 2) / w;
  const double margin_px = f.edge_px + f.footprint_margin_m / gsd;
  const double k = std::max(0.1, 1 - 2.0 * margin_px / std::min(w, h));
  for (size_t i = 0; i < en.size(); ++i) {
    const Eigen::Vector2d q = centre + (en[i] - centre) * k;
    frame.footprint[i] = mid.to_geodetic(gis::Enu{q.x(), q.y(), 0});
    frame.footprint[i].alt_m = ground_alt_m;
  }
}

}  // namespace kestrel::vision
