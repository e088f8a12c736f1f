// Search and rescue, the cameras: the synthetic thermal frame from the vehicle's true pose, the
// detector on it, the person boxes geolocated with the pose the vehicle believes, into a saliency map.
#include <algorithm>

#include <opencv2/core.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/body_filter.hpp"
#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "sar_internal.hpp"

namespace kestrel::tasks {

SarEyes::SarEyes(const SarConfig& c, double half_extent_m)
    : cfg_(c), renderer_(to_render_scene(c.scene, half_extent_m)), ground_(c.scene.origin.alt_m) {
  const auto cam = vision::CameraModel::from_fov("thermal", cv::Size(c.image_width_px, c.image_height_px),
                                                 c.mission.camera.fov_across_deg);
  camera_ = renderer_.add_camera(cam, vision::Band::Thermal, effects_);
  if (c.detector == "thesis") return;  // vision::detect_bodies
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
    vision::thermal_to_celsius(grey_, effects_, celsius_);
    px = vision::detect_bodies(celsius_, height, camera().hfov_deg(), cfg_.body_filter);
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
  // counted as looked at (T_frame).
  vision::shrink_footprint(frame, camera(), height, cfg_.scene.origin.alt_m, cfg_.body_filter);
  map.update(frame);
  return static_cast<int>(px.size());
}

}  // namespace kestrel::tasks
