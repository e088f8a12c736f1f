// Marker detection (ArUco through OpenCV contrib's aruco module, AprilTag through libapriltag),
// sub-pixel corners at full resolution, IPPE square poses with the ambiguity test, the choice of
// marker and board poses. The dictionaries live in markers_dict.cpp.
#include "kestrel/vision/markers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
}

#include "markers_internal.hpp"

namespace kestrel::vision {

struct MarkerDetector::Impl {
  cv::Ptr<cv::aruco::DetectorParameters> params;
  cv::Ptr<cv::aruco::DetectorParameters> retry;  // OpenCV's default thresholds (low_contrast_retry)
  apriltag_detector_t* april = nullptr;
  ~Impl() {
    if (april) apriltag_detector_destroy(april);
  }
};

MarkerDetector::MarkerDetector(MarkerDictionary dictionary, double size_m, Options options)
    : dict_(std::move(dictionary)), size_m_(size_m), opt_(std::move(options)), impl_(std::make_unique<Impl>()) {
  if (!(size_m_ > 0)) throw std::invalid_argument("MarkerDetector: the marker size must be positive");
  if (!dict_.impl) throw std::invalid_argument("MarkerDetector: an empty dictionary");
  if (!(opt_.downscale >= 1)) throw std::invalid_argument("MarkerDetector: downscale must be >= 1");
  if (dict_.apriltag) {
    impl_->april = apriltag_detector_create();
    apriltag_detector_add_family_bits(impl_->april, dict_.impl->family, 1);
    impl_->april->quad_decimate = opt_.april_decimate;
    impl_->april->quad_sigma = opt_.april_sigma;
    impl_->april->refine_edges = opt_.april_refine_edges ? 1 : 0;
    impl_->april->nthreads = 1;
  } else {
    auto& p = impl_->params;
    p = cv::aruco::DetectorParameters::create();
    p->adaptiveThreshWinSizeMin = opt_.adaptive_win_min;
    p->adaptiveThreshWinSizeMax = opt_.adaptive_win_max;
    p->adaptiveThreshWinSizeStep = opt_.adaptive_win_step;
    p->adaptiveThreshConstant = opt_.adaptive_constant;
    p->minMarkerPerimeterRate = opt_.min_perimeter_rate;
    p->maxMarkerPerimeterRate = opt_.max_perimeter_rate;
    p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // refined below, at full resolution
    p->useAruco3Detection = opt_.aruco3;
    auto& r = impl_->retry;
    r = cv::aruco::DetectorParameters::create();  // OpenCV's threshold defaults, the rest as above
    r->minMarkerPerimeterRate = p->minMarkerPerimeterRate;
    r->maxMarkerPerimeterRate = p->maxMarkerPerimeterRate;
    r->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
    r->useAruco3Detection = p->useAruco3Detection;
  }
}

MarkerDetector::~MarkerDetector() = default;
MarkerDetector::MarkerDetector(MarkerDetector&&) noexcept = default;
MarkerDetector& MarkerDetector::operator=(MarkerDetector&&) noexcept = default;

std::array<cv::Point3f, 4> MarkerDetector::object_corners() const {
  const float h = static_cast<float>(size_m_ / 2);
  return {cv::Point3f(-h, h, 0), cv::Point3f(h, h, 0), cv::Point3f(h, -h, 0), cv::Point3f(-h, -h, 0)};
}

namespace {

cv::Mat to_gray(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("MarkerDetector: an empty image");
  if (image.depth() != CV_8U) throw std::invalid_argument("MarkerDetector: an 8-bit image is needed");
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

double quad_area(const std::array<cv::Point2f, 4>& c) {
  double a = 0;
  for (int i = 0; i < 4; ++i) {
    const auto& p = c[static_cast<size_t>(i)];
    const auto& q = c[static_cast<size_t>((i + 1) % 4)];
    a += static_cast<double>(p.x) * q.y - static_cast<double>(q.x) * p.y;
  }
  return std::abs(a) / 2;
}

double rms_reprojection(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img, const cv::Vec3d& rvec,
                        const cv::Vec3d& tvec, const cv::Matx33d& k, const std::vector<double>& dist) {
  std::vector<cv::Point2f> proj;
  cv::projectPoints(obj, rvec, tvec, k, dist, proj);
  double s = 0;
  for (size_t i = 0; i < img.size(); ++i) {
    const cv::Point2f d = proj[i] - img[i];
    s += static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y;
  }
  return std::sqrt(s / static_cast<double>(img.size()));
}

// Sub-pixel refinement at full resolution, its window bounded by the marker's cell size so it does
// not reach the neighbouring corner of an inner cell.
void refine_corners(const cv::Mat& gray, const MarkerDetector::Options& opt, int bits, std::vector<cv::Point2f>& c) {
  if (opt.subpix_window <= 0) return;
  double perimeter = 0;
  for (size_t i = 0; i < 4; ++i) perimeter += cv::norm(c[i] - c[(i + 1) % 4]);
  const double cell = perimeter / 4 / (bits + 2);
  const int win = std::clamp(static_cast<int>(cell * 0.8), 2, opt.subpix_window);
  cv::cornerSubPix(gray, c, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.subpix_iterations,
                                    opt.subpix_epsilon));
}

}  // namespace

std::vector<MarkerObservation> MarkerDetector::detect_corners(const cv::Mat& image) const {
  const cv::Mat gray = to_gray(image);
  std::vector<MarkerObservation> out;
  auto keep = [&](int id) { return opt_.ids.empty() || std::find(opt_.ids.begin(), opt_.ids.end(), id) != opt_.ids.end(); };
  if (dict_.apriltag) {
    cv::Mat g = gray.isContinuous() ? gray : gray.clone();
    image_u8_t im{g.cols, g.rows, static_cast<int32_t>(g.step[0]), g.data};
    zarray_t* dets = apriltag_detector_detect(impl_->april, &im);
    for (int i = 0; i < zarray_size(dets); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(dets, i, &d);
      if (!keep(d->id)) continue;
      MarkerObservation o;
      o.id = d->id;
      // libapriltag wraps counter-clockwise from the bottom-left (p[0] at tag (-1, 1) with y
      // down the tag); OpenCV's order is clockwise from the top-left.
      for (size_t k = 0; k < 4; ++k)
        o.corners[k] = cv::Point2f(static_cast<float>(d->p[3 - k][0]), static_cast<float>(d->p[3 - k][1]));
      out.push_back(o);
    }
    apriltag_detections_destroy(dets);
  } else {
    cv::Mat small = gray;
    const double f = opt_.downscale;
    if (f > 1) cv::resize(gray, small, cv::Size(), 1 / f, 1 / f, cv::INTER_AREA);
    std::vector<std::vector<cv::Point2f>> corners, rejected;
    std::vector<int> ids;
    cv::aruco::detectMarkers(small, dict_.impl->aruco, corners, ids, impl_->params, rejected);
    const bool none_kept = std::none_of(ids.begin(), ids.end(), keep);
    if (none_kept && opt_.low_contrast_retry) {
      corners.clear();
      ids.clear();
      rejected.clear();
      cv::aruco::detectMarkers(small, dict_.impl->aruco, corners, ids, impl_->retry, rejected);
    }
    for (size_t i = 0; i < ids.size(); ++i) {
      if (!keep(ids[i])) continue;
      auto& c = corners[i];
      if (f > 1)
        for (auto& p : c) p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(f) - cv::Point2f(0.5f, 0.5f);
      refine_corners(gray, opt_, dict_.marker_bits, c);
      MarkerObservation o;
      o.id = ids[i];
      std::copy(c.begin(), c.end(), o.corners.begin());
      out.push_back(o);
    }
  }
  for (auto& o : out) o.area_px = quad_area(o.corners);
  std::sort(out.begin(), out.end(), [](const MarkerObservation& a, const MarkerObservation& b) {
    if (a.id != b.id) return a.id < b.id;
    if (a.corners[0].y != b.corners[0].y) return a.corners[0].y < b.corners[0].y;
    return a.corners[0].x < b.corners[0].x;
  });
  return out;
}

void MarkerDetector::estimate_pose(MarkerObservation& o, const CameraModel& camera) const {
  const auto oc = object_corners();
  const std::vector<cv::Point3f> obj(oc.begin(), oc.end());
  const std::vector<cv::Point2f> img(o.corners.begin(), o.corners.end());
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::Mat dist(camera.distortion(), false);
  cv::solvePnPGeneric(obj, img, camera.camera_matrix(), camera.distortion().empty() ? cv::Mat() : dist, rvecs, tvecs,
                      false, cv::SOLVEPNP_IPPE_SQUARE);
  std::vector<MarkerPose> poses;
  for (size_t i = 0; i < rvecs.size(); ++i) {
    MarkerPose p;
    p.rvec = cv::Vec3d(rvecs[i].ptr<double>());
    p.tvec = cv::Vec3d(tvecs[i].ptr<double>());
    p.reprojection_px = rms_reprojection(obj, img, p.rvec, p.tvec, camera.camera_matrix(), camera.distortion());
    poses.push_back(p);
  }
  std::sort(poses.begin(), poses.end(),
            [](const MarkerPose& a, const MarkerPose& b) { return a.reprojection_px < b.reprojection_px; });
  if (poses.empty()) {
    o.best = o.alternative = MarkerPose{};
    o.best.reprojection_px = o.alternative.reprojection_px = std::numeric_limits<double>::infinity();
    o.ambiguous = true;
  } else {
    o.best = poses[0];
    o.alternative = poses.size() > 1 ? poses[1] : poses[0];
    o.ambiguous = o.alternative.reprojection_px < opt_.ambiguity_ratio * std::max(o.best.reprojection_px, opt_.noise_floor_px);
  }
  o.area_px = quad_area(o.corners);
}

std::vector<MarkerObservation> MarkerDetector::detect(const cv::Mat& image, const CameraModel& camera) const {
  auto out = detect_corners(image);
  for (auto& o : out) estimate_pose(o, camera);
  return out;
}

const MarkerObservation* choose_marker(const std::vector<MarkerObservation>& obs, MarkerChoice choice) {
  if (obs.empty()) return nullptr;
  auto ratio = [](const MarkerObservation& o) {
    return o.alternative.reprojection_px / std::max(o.best.reprojection_px, 1e-9);
  };
  auto better = [&](const MarkerObservation& a, const MarkerObservation& b) {
    if (choice == MarkerChoice::BestConditioned) {
      if (a.ambiguous != b.ambiguous) return !a.ambiguous;
      const double ra = std::min(ratio(a), 1e6), rb = std::min(ratio(b), 1e6);
      if (ra != rb) return ra > rb;
    }
    return a.area_px > b.area_px;
  };
  const MarkerObservation* best = &obs.front();
  for (const auto& o : obs)
    if (better(o, *best)) best = &o;
  return best;
}

MarkerBoard MarkerBoard::grid(int cols, int rows, double marker_m, double gap_m, int first_id) {
  if (cols <= 0 || rows <= 0 || !(marker_m > 0) || gap_m < 0)
    throw std::invalid_argument("MarkerBoard::grid: positive columns, rows and marker size, gap >= 0");
  MarkerBoard b;
  const double max_y = rows * marker_m + (rows - 1) * gap_m;
  const auto l = static_cast<float>(marker_m);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const cv::Point3f tl(static_cast<float>(x * (marker_m + gap_m)), static_cast<float>(max_y - y * (marker_m + gap_m)), 0);
      b.corners[first_id + y * cols + x] = {tl, tl + cv::Point3f(l, 0, 0), tl + cv::Point3f(l, -l, 0), tl + cv::Point3f(0, -l, 0)};
    }
  return b;
}

std::optional<BoardPose> estimate_board_pose(const MarkerBoard& board, const std::vector<MarkerObservation>& obs,
                                             const CameraModel& camera) {
  std::vector<cv::Point3f> obj;
  std::vector<cv::Point2f> img;
  int used = 0;
  for (const auto& o : obs) {
    auto it = board.corners.find(o.id);
    if (it == board.corners.end()) continue;
    ++used;
    obj.insert(obj.end(), it->second.begin(), it->second.end());
    img.insert(img.end(), o.corners.begin(), o.corners.end());
  }
  if (used == 0) return std::nullopt;
  const cv::Mat dist = camera.distortion().empty() ? cv::Mat() : cv::Mat(camera.distortion(), true);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(obj, img, camera.camera_matrix(), dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) return std::nullopt;
  cv::solvePnPRefineLM(obj, img, camera.camera_matrix(), dist, rvec, tvec);
  BoardPose p;
  p.rvec = cv::Vec3d(rvec.ptr<double>());
  p.tvec = cv::Vec3d(tvec.ptr<double>());
  p.reprojection_px = rms_reprojection(obj, img, p.rvec, p.tvec, camera.camera_matrix(), camera.distortion());
  p.markers_used = used;
  return p;
}

}  // namespace kestrel::vision
