// Search and rescue, the cameras: the synthetic thermal frame from the vehicle's true pose, the
// detector on it, the person boxes geolocated with the pose the vehicle believes, into a saliency map.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "sar_internal.hpp"

namespace kestrel::tasks {

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180;

// The synthetic thermal sensor's 8-bit span (vision::SensorEffects defaults): it is radiometric,
// grey level g reads kMinC + g (kMaxC - kMinC) / 255 degrees.
constexpr double kMinC = 5, kMaxC = 40;

}  // namespace

std::vector<vision::PixelDetection> detect_bodies(const cv::Mat& celsius, double range_m, double hfov_deg,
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
  std::vector<vision::PixelDetection> out;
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

SarEyes::SarEyes(const SarConfig& c, double half_extent_m)
    : cfg_(c), renderer_(to_render_scene(c.scene, half_extent_m)), ground_(c.scene.origin.alt_m) {
  const auto cam = vision::CameraModel::from_fov("thermal", cv::Size(c.image_width_px, c.image_height_px),
                                                 c.mission.camera.fov_across_deg);
  vision::SensorEffects fx;
  fx.thermal_min_c = kMinC, fx.thermal_max_c = kMaxC;
  camera_ = renderer_.add_camera(cam, vision::Band::Thermal, fx);
  if (c.detector == "thesis") return;  // detect_bodies
  if (c.detector == "learned") {
    vision::LearnedDetectorConfig lc;
    lc.model_dir = c.model_dir;
    detector_ = vision::make_learned_detector(lc);
  } else {
    throw core::InputError("--detector", "expected thesis or learned, got '" + c.detector + "'");
  }
}

SarEyes::~SarEyes() = default;

const vision::CameraModel& SarEyes::camera() const { return renderer_.camera(camera_); }

std::vector<gis::LatLonAlt> SarEyes::footprint(const vision::VehiclePose& pose) const {
  return vision::camera_footprint(camera(), vision::camera_pose(camera(), pose, vision::PtuAngles{0, 90}), ground_, 1);
}

int SarEyes::frame(double t_s, double dt_s, const vision::VehiclePose& truth, const vision::VehiclePose& believed,
                   vision::SaliencyMap& map) {
  const vision::PtuAngles nadir{0, 90};
  renderer_.render(camera_, truth, nadir, t_s, grey_);
  const double height = std::max(1.0, believed.position.alt_m - cfg_.scene.origin.alt_m);
  std::vector<vision::PixelDetection> px;
  if (!detector_) {
    grey_.convertTo(celsius_, CV_32F, (kMaxC - kMinC) / 255.0, kMinC);
    px = detect_bodies(celsius_, height, camera().hfov_deg(), cfg_.body_filter);
  } else {
    vision::ThermalFrame f;
    f.grey8 = grey_;
    vision::FrameMeta meta;
    meta.altitude_m = height;
    meta.tilt_deg = 90;
    const auto dets = detector_->detect(f, meta, cv::Mat());
    for (const auto& d : dets)
      if (d.cls == vision::ObjectClass::kPerson)
        px.push_back({"person", (d.box.xmin + d.box.xmax) / 2.0, (d.box.ymin + d.box.ymax) / 2.0, d.score});
  }
  const auto pose = vision::camera_pose(camera(), believed, nadir);
  auto frame = vision::make_saliency_frame(camera(), pose, ground_, px, t_s, dt_s);
  // The footprint less the edge margin where detections are not taken and less the pose's
  // uncertainty (BodyFilter::footprint_margin_m): only where a body would surely be seen whole is it
  // counted as looked at (T_frame). Shrunk towards its middle.
  if (!frame.footprint.empty()) {
    const gis::LocalFrame mid(frame.footprint.front());
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> en;
    for (const auto& g : frame.footprint) {
      const auto e = mid.to_enu(g);
      en.emplace_back(e.e_m, e.n_m);
      centre += en.back();
    }
    centre /= static_cast<double>(en.size());
    const double gsd = 2 * height * std::tan(camera().hfov_deg() * kDegToRad / 2) / cfg_.image_width_px;
    const double margin_px = cfg_.body_filter.edge_px + cfg_.body_filter.footprint_margin_m / gsd;
    const double k = std::max(0.1, 1 - 2.0 * margin_px / std::min(cfg_.image_width_px, cfg_.image_height_px));
    for (size_t i = 0; i < en.size(); ++i) {
      const Eigen::Vector2d q = centre + (en[i] - centre) * k;
      frame.footprint[i] = mid.to_geodetic(gis::Enu{q.x(), q.y(), 0});
      frame.footprint[i].alt_m = cfg_.scene.origin.alt_m;
    }
  }
  map.update(frame);
  return static_cast<int>(px.size());
}

}  // namespace kestrel::tasks
