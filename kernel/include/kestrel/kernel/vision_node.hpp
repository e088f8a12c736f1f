// The kernel's vision node hosting the vision services (issue 14): from the vehicle's pose and
// pan-tilt angles, which the flight node sends over the vision link at 25 Hz (`vision.pose`), it
// renders the synthetic thermal frame of a scene (vision/render.hpp) at the camera's rate, runs the
// thesis-style body detector on the radiometric frame (vision::detect_bodies), geolocates each
// detection on flat ground (the scene's, or the config's ground_alt_m) and feeds the saliency map
// (Algorithm 1). A confirmed body is the chart event `vision.body_confirmed` (data: id, class, lat,
// lon, certainty), goes to the flight node and on to the deliberative node's log; the map is written
// as GeoJSON Points (atomically) when the scan stops, on the chart's request and when the node stops.
//
// Config (the "vision" key of a kernel config, paths relative to the config file):
//   "vision": true | false | {"scene": "scene.json", "seed": 7,
//              "camera": {"width_px": 640, "height_px": 512, "hfov_deg": 40} | "camera.yaml" (OpenCV YAML),
//              "rate_hz": 5, "ground_alt_m": 0, "geojson": "bodies.geojson",
//              "saliency": {"merge_radius_m": 3, "threshold": 0.5, "min_observation_s": 1}}
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/vision/body_filter.hpp"
#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/saliency.hpp"

namespace kestrel::kernel {

struct VisionServicesConfig {
  std::filesystem::path scene_file;
  vision::Scene scene;                       ///< read and checked when the kernel config is loaded
  vision::CameraModel camera = vision::CameraModel::from_fov("thermal", {640, 512}, 40);
  double rate_hz = 5;                        ///< frames rendered and processed per second of node time
  std::optional<double> ground_alt_m;        ///< flat ground for geolocation (default: the scene's)
  vision::BodyFilter filter;
  double merge_radius_m = 3, threshold = 0.5, min_observation_s = 1;
  std::filesystem::path geojson;             ///< where the saliency map goes (empty: not written)
  double nadir_tolerance_deg = 10;           ///< frames are processed only this close to straight down
};

/// Reads the "vision" object of the kernel config `file` (`where(key)` gives the line of a key).
/// Throws sim::ConfigError "file:line: message" naming the key (a missing or malformed scene
/// file's own error is quoted).
VisionServicesConfig parse_vision_services(const nlohmann::json& v, const std::filesystem::path& file,
                                           const std::function<int(const std::string&)>& where);

/// The vehicle's pose as the flight node sends it to the vision node (sample `vision.pose`).
struct VisionPoseSample {
  double t_s = 0;
  vision::VehiclePose believed, truth;  ///< the estimate, and the simulator's truth (the synthetic sensor's)
  double pan_deg = 0, tilt_deg = 0;     ///< the kernel's PTU angles (tilt negative below the horizon)
  bool on_ground = true;
  double alt_m = 0;                     ///< height above home (estimate)
};
std::vector<double> vision_pose_values(const VisionPoseSample& s);
std::optional<VisionPoseSample> vision_pose_from(const std::vector<double>& v);

/// The services for one frame period: render, detect, geolocate, saliency. Deterministic: the
/// same config, poses and stamps give the same bodies.
class VisionServices {
 public:
  explicit VisionServices(const VisionServicesConfig& config);
  /// Processes one frame at `t_s` lasting `dt_s` from `pose`; false when skipped (PTU not near nadir,
  /// on the ground). Saliency events are in the map's queue.
  bool frame(double t_s, double dt_s, const VisionPoseSample& pose);
  vision::SaliencyMap& map() { return map_; }
  const vision::SaliencyMap& map() const { return map_; }
  long frames() const { return frames_; }
  long detections() const { return detections_; }
  const VisionServicesConfig& config() const { return cfg_; }

 private:
  const VisionServicesConfig& cfg_;
  vision::Renderer renderer_;
  vision::SensorEffects effects_;  ///< the thermal camera's (defaults); its span reads grey levels back as C
  int camera_ = 0;
  double ground_alt_m_ = 0;
  vision::SaliencyMap map_;
  cv::Mat grey_, celsius_;
  long frames_ = 0, detections_ = 0;
};

}  // namespace kestrel::kernel
