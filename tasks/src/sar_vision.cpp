// Search and rescue, the cameras: the synthetic thermal frame from the vehicle's true pose, the
// detector on it, the person boxes geolocated with the pose the vehicle believes, into a saliency map.
#include <cmath>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/detect_thesis.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "sar_internal.hpp"

namespace kestrel::tasks {

namespace {

// The synthetic thermal sensor's 8-bit span (vision::SensorEffects defaults): it is radiometric,
// grey level g reads kMinC + g (kMaxC - kMinC) / 255 degrees.
constexpr double kMinC = 5, kMaxC = 40;

}  // namespace

SarEyes::SarEyes(const SarConfig& c, double half_extent_m)
    : cfg_(c), renderer_(to_render_scene(c.scene, half_extent_m)), ground_(c.scene.origin.alt_m) {
  const auto cam = vision::CameraModel::from_fov("thermal", cv::Size(c.image_width_px, c.image_height_px),
                                                 c.mission.camera.fov_across_deg);
  vision::SensorEffects fx;
  fx.thermal_min_c = kMinC, fx.thermal_max_c = kMaxC;
  camera_ = renderer_.add_camera(cam, vision::Band::Thermal, fx);
  if (c.detector == "learned") {
    vision::LearnedDetectorConfig lc;
    lc.model_dir = c.model_dir;
    detector_ = vision::make_learned_detector(lc);
  } else if (c.detector == "thesis") {
    vision::ThesisConfig tc;
    tc.hfov_deg = cam.hfov_deg();
    // Bodies read warmer than the ground by several degrees, clothing included (heated dummies
    // too); a car's engine saturates the span: a body is not hotter than 39 C.
    tc.body_min_c = 26;
    tc.body_max_c = 39;
    detector_ = vision::make_thesis_detector(tc);
  } else {
    throw core::InputError("--detector", "expected thesis or learned, got '" + c.detector + "'");
  }
}

SarEyes::~SarEyes() = default;

const vision::CameraModel& SarEyes::camera() const { return renderer_.camera(camera_); }

int SarEyes::frame(double t_s, double dt_s, const vision::VehiclePose& truth, const vision::VehiclePose& believed,
                   vision::SaliencyMap& map) {
  const vision::PtuAngles nadir{0, 90};
  renderer_.render(camera_, truth, nadir, t_s, grey_);
  vision::ThermalFrame f;
  f.grey8 = grey_;
  if (cfg_.detector == "thesis") grey_.convertTo(f.celsius, CV_32F, (kMaxC - kMinC) / 255.0, kMinC);
  vision::FrameMeta meta;
  meta.altitude_m = std::max(1.0, believed.position.alt_m - cfg_.scene.origin.alt_m);
  meta.tilt_deg = 90;
  const auto dets = detector_->detect(f, meta, cv::Mat());
  std::vector<vision::PixelDetection> px;
  for (const auto& d : dets) {
    if (d.cls != vision::ObjectClass::kPerson) continue;
    px.push_back({"person", (d.box.xmin + d.box.xmax) / 2.0, (d.box.ymin + d.box.ymax) / 2.0, d.score});
  }
  const auto pose = vision::camera_pose(camera(), believed, nadir);
  map.update(vision::make_saliency_frame(camera(), pose, ground_, px, t_s, dt_s));
  return static_cast<int>(px.size());
}

}  // namespace kestrel::tasks
