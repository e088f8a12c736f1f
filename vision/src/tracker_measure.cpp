// The tracker's image measurements and ground filter (tracker_internal.hpp).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "tracker_internal.hpp"

namespace kestrel::vision::detail {
namespace {

std::vector<WarmBlob> blobs_of(const cv::Mat& mask, const cv::Mat& grey, cv::Point offset) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<WarmBlob> out;
  for (int i = 1; i < n; ++i) {
    WarmBlob b;
    b.centroid = {centroids.at<double>(i, 0) + offset.x, centroids.at<double>(i, 1) + offset.y};
    b.area_px = stats.at<int>(i, cv::CC_STAT_AREA);
    const cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
                     stats.at<int>(i, cv::CC_STAT_HEIGHT));
    double peak = 0;
    cv::minMaxLoc(grey(r), nullptr, &peak, nullptr, nullptr, mask(r));
    b.peak = static_cast<int>(peak);
    out.push_back(b);
  }
  return out;
}

}  // namespace

std::vector<WarmBlob> window_blobs(const cv::Mat& thermal, cv::Rect window, int min_contrast, int delta, cv::Rect blob_window) {
  const cv::Rect image(0, 0, thermal.cols, thermal.rows);
  window &= image;
  if (window.area() <= 0) return {};
  const cv::Mat w = thermal(window);
  double peak = 0;
  cv::minMaxLoc(w, nullptr, &peak);
  if (peak < cv::mean(w)[0] + min_contrast) return {};
  const cv::Rect bw = blob_window.area() > 0 ? (blob_window & window) : window;
  if (bw.area() <= 0) return {};
  cv::Mat mask;
  cv::threshold(thermal(bw), mask, std::max(0.0, peak - delta - 1), 255, cv::THRESH_BINARY);
  return blobs_of(mask, thermal(bw), bw.tl());
}

std::vector<WarmBlob> frame_blobs(const cv::Mat& thermal, int level) {
  cv::Mat mask;
  cv::threshold(thermal, mask, level - 1, 255, cv::THRESH_BINARY);
  return blobs_of(mask, thermal, {0, 0});
}

cv::Vec3f cone_of_bgr(const cv::Vec3b& bgr) {
  cv::Mat in(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2])), hsv;
  cv::cvtColor(in, hsv, cv::COLOR_BGR2HSV_FULL);
  const cv::Vec3b h = hsv.at<cv::Vec3b>(0, 0);
  const double a = h[0] * (2 * CV_PI / 256.0);
  return {static_cast<float>(h[1] * std::cos(a)), static_cast<float>(h[1] * std::sin(a)), static_cast<float>(h[2])};
}

namespace {
// Cone colours of a BGR window (CV_32FC3).
cv::Mat cone_image(const cv::Mat& bgr) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV_FULL);
  cv::Mat out(hsv.size(), CV_32FC3);
  for (int y = 0; y < hsv.rows; ++y) {
    const cv::Vec3b* in = hsv.ptr<cv::Vec3b>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < hsv.cols; ++x) {
      const float a = in[x][0] * static_cast<float>(2 * CV_PI / 256.0);
      o[x] = {in[x][1] * std::cos(a), in[x][1] * std::sin(a), static_cast<float>(in[x][2])};
    }
  }
  return out;
}
}  // namespace

std::optional<cv::Vec3f> patch_colour(const cv::Mat& bgr, cv::Point2d px, int r) {
  const cv::Rect box = cv::Rect(static_cast<int>(std::lround(px.x)) - r, static_cast<int>(std::lround(px.y)) - r, 2 * r + 1, 2 * r + 1) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (box.area() <= 0) return std::nullopt;
  const cv::Mat cone = cone_image(bgr(box));
  cv::Vec3f med;
  std::vector<float> c(static_cast<size_t>(box.area()));
  for (int k = 0; k < 3; ++k) {
    size_t i = 0;
    for (int y = 0; y < cone.rows; ++y)
      for (int x = 0; x < cone.cols; ++x) c[i++] = cone.at<cv::Vec3f>(y, x)[k];
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
    med[k] = c[c.size() / 2];
  }
  return med;
}

std::optional<ColourBlob> colour_blob(const cv::Mat& bgr, cv::Rect window, cv::Point2d seed, const cv::Vec3f& model,
                                      double min_thr, double max_thr, double max_seed_px,
                                      cv::Size2d max_car_px) {
  window &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (window.area() <= 4) return std::nullopt;
  const cv::Mat cone = cone_image(bgr(window));
  const cv::Scalar mean = cv::mean(cone);
  const cv::Vec3f bg(static_cast<float>(mean[0]), static_cast<float>(mean[1]), static_cast<float>(mean[2]));
  const double thr = std::clamp(0.5 * cv::norm(model - bg), min_thr, max_thr);
  const float thr2 = static_cast<float>(thr * thr);
  cv::Mat mask(cone.size(), CV_8U);
  for (int y = 0; y < cone.rows; ++y) {
    const cv::Vec3f* c = cone.ptr<cv::Vec3f>(y);
    uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < cone.cols; ++x) {
      const cv::Vec3f d = c[x] - model;
      m[x] = d.dot(d) < thr2 ? 255 : 0;
    }
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  // Components by their centroid's distance from the seed; the nearest starts the blob and the others
  // join while the union still fits a car (dark windows split a car's paint in two).
  const cv::Point2d s = seed - cv::Point2d(window.tl());
  std::vector<std::pair<double, int>> order;
  for (int i = 1; i < n; ++i) {
    const double d = cv::norm(cv::Point2d(centroids.at<double>(i, 0), centroids.at<double>(i, 1)) - s);
    if (d < 2 * max_seed_px && stats.at<int>(i, cv::CC_STAT_AREA) >= 2) order.emplace_back(d, i);
  }
  std::sort(order.begin(), order.end());
  if (order.empty() || order.front().first > max_seed_px) return std::nullopt;
  std::vector<std::vector<cv::Point>> pts(static_cast<size_t>(n));
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] > 0) pts[static_cast<size_t>(l[x])].emplace_back(x, y);
  }
  std::vector<cv::Point> blob = pts[static_cast<size_t>(order.front().second)];
  std::vector<int> members{order.front().second};
  cv::RotatedRect rect = cv::minAreaRect(blob);
  for (size_t k = 1; k < order.size(); ++k) {
    std::vector<cv::Point> joined = blob;
    const auto& more = pts[static_cast<size_t>(order[k].second)];
    joined.insert(joined.end(), more.begin(), more.end());
    const cv::RotatedRect r = cv::minAreaRect(joined);
    const double lo = std::min(r.size.width, r.size.height), hi = std::max(r.size.width, r.size.height);
    if (hi > max_car_px.width || lo > max_car_px.height) continue;
    blob.swap(joined);
    rect = r;
    members.push_back(order[k].second);
  }
  ColourBlob b;
  b.centroid = cv::Point2d(rect.center) + cv::Point2d(window.tl());
  b.area_px = static_cast<int>(blob.size());
  b.rect_area_px = static_cast<double>(rect.size.area());
  cv::Vec3d sum(0, 0, 0);
  for (const auto& q : blob) sum += cv::Vec3d(cone.at<cv::Vec3f>(q));
  sum *= 1.0 / static_cast<double>(blob.size());
  b.mean = {static_cast<float>(sum[0]), static_cast<float>(sum[1]), static_cast<float>(sum[2])};
  b.threshold = thr;
  return b;
}

void GroundFilter::init(double t, double e, double n, double sigma_m, double sigma_v) {
  t_s = t;
  x[0] = e, x[1] = n, v[0] = v[1] = 0;
  for (auto& q : p) q[0] = sigma_m * sigma_m, q[1] = 0, q[2] = sigma_v * sigma_v;
}

cv::Point2d GroundFilter::predict_at(double t) const {
  const double dt = t - t_s;
  return {x[0] + v[0] * dt, x[1] + v[1] * dt};
}

void GroundFilter::update(double t, double e, double n, double sigma_m, double accel_sigma) {
  const double dt = std::max(0.0, t - t_s);
  const double q = accel_sigma * accel_sigma;
  const double z[2] = {e, n};
  for (int k = 0; k < 2; ++k) {
    // Predict.
    double px = x[k] + v[k] * dt;
    double pxx = p[k][0] + 2 * dt * p[k][1] + dt * dt * p[k][2] + q * dt * dt * dt * dt / 4;
    double pxv = p[k][1] + dt * p[k][2] + q * dt * dt * dt / 2;
    double pvv = p[k][2] + q * dt * dt;
    // Update with the position.
    const double s = pxx + sigma_m * sigma_m;
    const double kx = pxx / s, kv = pxv / s;
    const double r = z[k] - px;
    x[k] = px + kx * r;
    v[k] = v[k] + kv * r;
    p[k][0] = (1 - kx) * pxx;
    p[k][1] = (1 - kx) * pxv;
    p[k][2] = pvv - kv * pxv;
  }
  t_s = t;
}

}  // namespace kestrel::vision::detail
