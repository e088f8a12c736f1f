// Search and rescue, private to tasks/: the planning helpers and the UAVs' cameras (render, detect,
// geolocate into a saliency map).
#pragma once

#include <memory>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/tasks/sar.hpp"
#include "kestrel/vision/detection.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/saliency.hpp"

namespace kestrel::tasks {

/// Eq. 2.1-2.2: the swath a camera at `alt_m` can use: its footprint, capped where the smallest object
/// would cover fewer than min_object_px pixels.
double sar_usable_swath_m(const SarConfig& c, double alt_m);
/// A fence zone's outline in metres east/north of `at`.
std::vector<Eigen::Vector2d> zone_polygon_en(const SarFenceZone& z, const gis::LatLonAlt& at);
bool inside_zone(const SarFenceZone& z, double lat, double lon);

/// The cameras of all UAVs over one rendered scene: a frame renders the thermal view from the true
/// pose, detects people in it and geolocates them with the believed pose into a saliency map.
class SarEyes {
 public:
  SarEyes(const SarConfig& config, double half_extent_m);
  ~SarEyes();
  /// One frame of a UAV at `t_s` lasting `dt_s`; returns the person detections it geolocated.
  int frame(double t_s, double dt_s, const vision::VehiclePose& truth, const vision::VehiclePose& believed,
            vision::SaliencyMap& map);
  const vision::CameraModel& camera() const;
  /// The camera's footprint on the ground seen straight down from `pose` (4 corners).
  std::vector<gis::LatLonAlt> footprint(const vision::VehiclePose& pose) const;
  const vision::Renderer& renderer() const { return renderer_; }

 private:
  const SarConfig& cfg_;
  vision::Renderer renderer_;
  vision::SensorEffects effects_;  ///< the thermal camera's (defaults); its span reads grey levels back as C
  int camera_ = 0;
  std::unique_ptr<vision::Detector> detector_;
  gis::FlatGround ground_;
  cv::Mat grey_, celsius_;
};

}  // namespace kestrel::tasks
