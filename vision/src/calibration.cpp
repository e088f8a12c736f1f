// Calibration from images with OpenCV's calib3d: target finding (chessboard, circle grids in either
// polarity), intrinsics, stereo extrinsics, and the rotation from correspondences (Kabsch).
#include "kestrel/vision/calibration.hpp"

#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace kestrel::vision {

std::optional<PatternKind> parse_pattern_kind(const std::string& s) {
  if (s == "chessboard") return PatternKind::Chessboard;
  if (s == "circles") return PatternKind::Circles;
  if (s == "acircles") return PatternKind::AsymmetricCircles;
  return std::nullopt;
}

std::vector<cv::Point3f> pattern_points(const Pattern& p) {
  std::vector<cv::Point3f> out;
  const auto s = static_cast<float>(p.spacing_m);
  for (int i = 0; i < p.rows; ++i)
    for (int j = 0; j < p.cols; ++j) {
      if (p.kind == PatternKind::AsymmetricCircles) out.emplace_back(float(2 * j + i % 2) * s, float(i) * s, 0.f);
      else out.emplace_back(float(j) * s, float(i) * s, 0.f);
    }
  return out;
}

cv::Mat pattern_image(const Pattern& p, int px, bool inverted) {
  cv::Mat img;
  if (p.kind == PatternKind::Chessboard) {
    // (cols + 1) x (rows + 1) squares, the inner corners at one-spacing steps from the first.
    img = cv::Mat((p.rows + 3) * px, (p.cols + 3) * px, CV_8U, cv::Scalar(255));
    for (int r = 0; r < p.rows + 1; ++r)
      for (int c = 0; c < p.cols + 1; ++c)
        if ((r + c) % 2 == 0) img(cv::Rect((c + 1) * px, (r + 1) * px, px, px)).setTo(0);
  } else {
    const int width = p.kind == PatternKind::AsymmetricCircles ? 2 * p.cols : p.cols + 1;
    img = cv::Mat((p.rows + 1) * px, (width + 1) * px, CV_8U, cv::Scalar(255));
    const double radius = (p.kind == PatternKind::AsymmetricCircles ? 0.4 : 0.3) * px;
    for (const auto& q : pattern_points(p)) {
      const cv::Point2d c((q.x / p.spacing_m + 1) * px, (q.y / p.spacing_m + 1) * px);
      cv::circle(img, cv::Point(int(std::lround(c.x * 16)), int(std::lround(c.y * 16))), int(std::lround(radius * 16)),
                 cv::Scalar(0), cv::FILLED, cv::LINE_AA, 4);
    }
  }
  if (inverted) cv::bitwise_not(img, img);
  return img;
}

std::optional<std::vector<cv::Point2f>> find_pattern(const cv::Mat& image, const Pattern& p) {
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 1) grey = image;
  else return std::nullopt;
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
  std::vector<cv::Point2f> pts;
  const cv::Size size(p.cols, p.rows);
  if (p.kind == PatternKind::Chessboard) {
    if (!cv::findChessboardCorners(grey, size, pts, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
      return std::nullopt;
    cv::cornerSubPix(grey, pts, {5, 5}, {-1, -1}, cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
    return pts;
  }
  const int flags = p.kind == PatternKind::AsymmetricCircles ? cv::CALIB_CB_ASYMMETRIC_GRID : cv::CALIB_CB_SYMMETRIC_GRID;
  if (cv::findCirclesGrid(grey, size, pts, flags)) return pts;
  cv::Mat negative;
  cv::bitwise_not(grey, negative);  // warm circles on a cool plate
  if (cv::findCirclesGrid(negative, size, pts, flags)) return pts;
  return std::nullopt;
}

CalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const Pattern& p, const std::string& name) {
  CalibrationResult out;
  cv::Size size;
  std::vector<std::vector<cv::Point3f>> object;
  for (size_t i = 0; i < images.size(); ++i) {
    if (i == 0) size = images[i].size();
    else if (images[i].size() != size) throw std::invalid_argument("calibration images differ in size");
    auto pts = find_pattern(images[i], p);
    if (!pts) continue;
    out.used_views.push_back(i);
    out.image_points.push_back(*pts);
    object.push_back(pattern_points(p));
  }
  if (out.image_points.size() < 3)
    throw std::invalid_argument("the target was found in " + std::to_string(out.image_points.size()) +
                                " image(s); calibration needs at least 3");
  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  out.rms_px = cv::calibrateCamera(object, out.image_points, size, k, d, rvecs, tvecs);
  std::vector<double> dist(d.begin<double>(), d.end<double>());
  dist.resize(5, 0.0);
  out.camera = CameraModel(name, size, cv::Matx33d(k), dist);
  for (size_t v = 0; v < object.size(); ++v) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(object[v], rvecs[v], tvecs[v], k, d, proj);
    out.view_rms_px.push_back(cv::norm(proj, out.image_points[v], cv::NORM_L2) / std::sqrt(double(proj.size())));
  }
  return out;
}

Extrinsics stereo_extrinsics(const CameraModel& a, const std::vector<cv::Mat>& images_a, const CameraModel& b,
                             const std::vector<cv::Mat>& images_b, const Pattern& p) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> pa, pb;
  for (size_t i = 0; i < std::min(images_a.size(), images_b.size()); ++i) {
    auto qa = find_pattern(images_a[i], p), qb = find_pattern(images_b[i], p);
    if (!qa || !qb) continue;
    pa.push_back(*qa);
    pb.push_back(*qb);
    object.push_back(pattern_points(p));
  }
  if (object.size() < 3)
    throw std::invalid_argument("the target was found in both cameras in " + std::to_string(object.size()) +
                                " pair(s); stereo calibration needs at least 3");
  cv::Mat ka(a.camera_matrix()), kb(b.camera_matrix()), da(a.distortion(), true), db(b.distortion(), true), r, t, e, f;
  Extrinsics x;
  x.rms_px = cv::stereoCalibrate(object, pa, pb, ka, da, kb, db, a.image_size(), r, t, e, f, cv::CALIB_FIX_INTRINSIC);
  x.rotation = cv::Matx33d(r);
  x.translation_m = cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return x;
}

Extrinsics rotation_from_correspondences(const CameraModel& a, const std::vector<cv::Point2d>& pixels_a,
                                         const CameraModel& b, const std::vector<cv::Point2d>& pixels_b) {
  if (pixels_a.size() != pixels_b.size() || pixels_a.size() < 3)
    throw std::invalid_argument("rotation_from_correspondences needs at least 3 pairs of pixels");
  cv::Matx33d h = cv::Matx33d::zeros();
  for (size_t i = 0; i < pixels_a.size(); ++i) {
    const cv::Vec3d ra = cv::normalize(a.ray(pixels_a[i])), rb = cv::normalize(b.ray(pixels_b[i]));
    h += ra * rb.t();
  }
  cv::Mat w, u, vt;
  cv::SVD::compute(cv::Mat(h), w, u, vt);
  cv::Matx33d uu(u), vv(vt);
  cv::Matx33d r = vv.t() * uu.t();
  if (cv::determinant(r) < 0) {
    cv::Matx33d fix = cv::Matx33d::eye();
    fix(2, 2) = -1;
    r = vv.t() * fix * uu.t();
  }
  Extrinsics x;
  x.rotation = r;
  double sum = 0;
  for (size_t i = 0; i < pixels_a.size(); ++i) {
    cv::Point2d px;
    if (b.project(r * a.ray(pixels_a[i]), px)) sum += std::pow(cv::norm(px - pixels_b[i]), 2);
  }
  x.rms_px = std::sqrt(sum / double(pixels_a.size()));
  return x;
}

Mounting mounting_from_extrinsics(const Mounting& a, const Extrinsics& x) {
  Mounting b = a;
  const cv::Matx33d r_ptu_b = a.camera_to_ptu * x.rotation.t();
  b.camera_to_ptu = r_ptu_b;
  b.camera_offset_ptu_m = a.camera_offset_ptu_m - r_ptu_b * x.translation_m;
  return b;
}

}  // namespace kestrel::vision
