// Pinhole camera with OpenCV's distortion model, the PTU rotation, and the per-pixel ray grid.
#include "kestrel/vision/camera.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace kestrel::vision {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

cv::Matx33d nominal_camera_to_ptu() { return cv::Matx33d(0, 0, 1, 1, 0, 0, 0, 1, 0); }

cv::Matx33d ptu_to_body(const PtuAngles& ptu) {
  const double p = ptu.pan_deg * kDeg, t = -ptu.tilt_deg * kDeg;  // tilt down = negative pitch
  const cv::Matx33d rz(std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p), 0, 0, 0, 1);
  const cv::Matx33d ry(std::cos(t), 0, std::sin(t), 0, 1, 0, -std::sin(t), 0, std::cos(t));
  return rz * ry;
}

CameraModel::CameraModel(std::string name, cv::Size image_size, const cv::Matx33d& camera_matrix,
                         std::vector<double> distortion)
    : name_(std::move(name)), size_(image_size) {
  if (size_.width <= 0 || size_.height <= 0) throw std::invalid_argument("camera image size must be positive");
  set_intrinsics(camera_matrix, std::move(distortion));
}

void CameraModel::set_intrinsics(const cv::Matx33d& camera_matrix, std::vector<double> distortion) {
  if (!(camera_matrix(0, 0) > 0) || !(camera_matrix(1, 1) > 0))
    throw std::invalid_argument("camera focal lengths must be positive");
  const auto n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8)
    throw std::invalid_argument("distortion needs 0, 4, 5 or 8 coefficients");
  k_ = camera_matrix;
  dist_ = std::move(distortion);
}

CameraModel CameraModel::from_fov(std::string name, cv::Size image_size, double hfov_deg) {
  const double f = image_size.width / 2.0 / std::tan(hfov_deg * kDeg / 2);
  return CameraModel(std::move(name), image_size,
                     cv::Matx33d(f, 0, (image_size.width - 1) / 2.0, 0, f, (image_size.height - 1) / 2.0, 0, 0, 1));
}

double CameraModel::hfov_deg() const { return 2 * std::atan(size_.width / 2.0 / k_(0, 0)) / kDeg; }
double CameraModel::vfov_deg() const { return 2 * std::atan(size_.height / 2.0 / k_(1, 1)) / kDeg; }

cv::Point2d CameraModel::distort(cv::Point2d n) const {
  double x = n.x, y = n.y;
  if (!dist_.empty()) {
    const double k1 = dist_[0], k2 = dist_[1], p1 = dist_[2], p2 = dist_[3];
    const double k3 = dist_.size() > 4 ? dist_[4] : 0;
    const double r2 = x * x + y * y;
    double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    if (dist_.size() == 8) radial /= 1 + r2 * (dist_[5] + r2 * (dist_[6] + r2 * dist_[7]));
    const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = xd;
    y = yd;
  }
  return {k_(0, 0) * x + k_(0, 1) * y + k_(0, 2), k_(1, 1) * y + k_(1, 2)};
}

bool CameraModel::project(const cv::Vec3d& p, cv::Point2d& pixel) const {
  if (!(p[2] > 1e-9)) return false;
  pixel = distort({p[0] / p[2], p[1] / p[2]});
  return std::isfinite(pixel.x) && std::isfinite(pixel.y);
}

cv::Point2d CameraModel::undistort(cv::Point2d px) const {
  const double yd = (px.y - k_(1, 2)) / k_(1, 1);
  const double xd = (px.x - k_(0, 2) - k_(0, 1) * yd) / k_(0, 0);
  if (dist_.empty()) return {xd, yd};
  // Gauss-Newton on distort(n) = pixel with a numeric Jacobian: converges in a few steps where the
  // fixed-point iteration OpenCV uses stalls at strong distortion.
  cv::Point2d n{xd, yd};
  const cv::Point2d target{xd, yd};
  auto f = [&](cv::Point2d q) {
    auto d = distort(q);
    const double y2 = (d.y - k_(1, 2)) / k_(1, 1);
    return cv::Point2d((d.x - k_(0, 2) - k_(0, 1) * y2) / k_(0, 0), y2);
  };
  for (int i = 0; i < 30; ++i) {
    const cv::Point2d r = f(n) - target;
    if (std::abs(r.x) + std::abs(r.y) < 1e-13) break;
    constexpr double h = 1e-7;
    const cv::Point2d jx = (f({n.x + h, n.y}) - f({n.x - h, n.y})) / (2 * h);
    const cv::Point2d jy = (f({n.x, n.y + h}) - f({n.x, n.y - h})) / (2 * h);
    const double det = jx.x * jy.y - jy.x * jx.y;
    if (!(std::abs(det) > 1e-12)) break;
    n.x -= (jy.y * r.x - jy.x * r.y) / det;
    n.y -= (-jx.y * r.x + jx.x * r.y) / det;
  }
  return n;
}

RayGrid::RayGrid(const CameraModel& cam) : size(cam.image_size()) {
  const auto n = static_cast<size_t>(size.area());
  x.resize(n);
  y.resize(n);
  if (cam.distortion().empty()) {
    const auto& k = cam.camera_matrix();
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u) {
        const auto i = static_cast<size_t>(v) * size.width + u;
        y[i] = static_cast<float>((v - k(1, 2)) / k(1, 1));
        x[i] = static_cast<float>((u - k(0, 2) - k(0, 1) * y[i]) / k(0, 0));
      }
  } else {
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u) {
        const auto q = cam.undistort({double(u), double(v)});
        const auto i = static_cast<size_t>(v) * size.width + u;
        x[i] = static_cast<float>(q.x);
        y[i] = static_cast<float>(q.y);
      }
  }
  cv::Mat k(cam.camera_matrix()), d(cam.distortion(), true);
  cv::initUndistortRectifyMap(k, d, cv::Mat(), k, size, CV_16SC2, map1, map2);
}

cv::Mat RayGrid::undistort_image(const cv::Mat& frame) const {
  cv::Mat out;
  cv::remap(frame, out, map1, map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace kestrel::vision
