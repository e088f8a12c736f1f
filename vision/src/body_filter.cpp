// The thesis-style body detector on radiometric frames and the footprint it can vouch for (body_filter.hpp).
#include "kestrel/vision/body_filter.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180;
}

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
    const double mean = cv::mean(contrast(box), region)[0];
    out.push_back({"person", box.x + m.m10 / m.m00, box.y + m.m01 / m.m00, std::clamp(mean / 15.0, 0.0, 1.0)});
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
