// Synthetic colour and thermal sensors for the simulator. A `Scene` is flat ground around an origin
// with a procedural texture (seeded), roads (from a gis::RoadNetwork or the scene file), and objects:
// people and dummies lying or standing with their temperatures, cars with warm engines, warm
// patches that are body-hot but not body-shaped, landing pads with ArUco markers. The `Renderer`
// bakes the ground into colour and temperature rasters once; a frame maps every pixel to the ground
// by the camera's precomputed ray grid times a homography (flat ground) and cv::remap, then splats
// the objects in view (projected polygons), then applies the sensor: thermal halos, blur, exposure,
// vignetting and noise (a precomputed noise tile, shifted per frame). Everything is deterministic
// from the scene's seed and the frame's stamp; a camera's frame stamped t shows the pose at
// t - time_offset_s.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/geolocation.hpp"

namespace kestrel::gis {
class RoadNetwork;
}

namespace kestrel::vision {

enum class ObjectKind { Person, Dummy, Car, WarmPatch, LandingPad };
const char* to_string(ObjectKind k);

struct SceneObject {
  ObjectKind kind = ObjectKind::Person;
  double e_m = 0, n_m = 0;      ///< position in the scene's ENU frame
  double heading_deg = 0;       ///< long axis (head / car front), clockwise from north
  bool standing = false;        ///< people and dummies
  double temperature_c = 34;    ///< skin (people), surface (dummy, patch), engine (car)
  cv::Vec3b colour_bgr{60, 60, 160};
  double size_m = 2.0;          ///< pad side, patch diameter
  int marker_id = 0;            ///< landing pads: ArUco DICT_4X4_50 id
};

struct SceneRoad {
  std::vector<cv::Point2d> en_m;  ///< polyline (east, north) in the scene frame
  double width_m = 7;
};

struct Scene {
  gis::LatLonAlt origin;          ///< ground is flat at origin.alt_m
  std::uint64_t seed = 1;
  double half_extent_m = 150;     ///< the baked ground covers [-h, h] in east and north
  double ground_res_m = 0.1;
  double ground_temperature_c = 15, road_temperature_c = 24;
  std::vector<SceneObject> objects;
  std::vector<SceneRoad> roads;
  /// Adds every road of a network (its geometry converted into this scene's frame).
  void add_roads(const gis::RoadNetwork& net);
};

/// Reads a scene: {"origin": [lat, lon, alt], "seed": n, "half_extent_m", "ground_res_m",
/// "ground_temperature_c", "road_temperature_c", "objects": [{"kind": "person"|"dummy"|"car"|
/// "warm_patch"|"landing_pad", "e_m"/"n_m" or "lat"/"lon", "heading_deg", "standing",
/// "temperature_c", "colour": [b, g, r], "size_m", "marker_id"}], "roads": [{"en_m": [[e, n], ...],
/// "width_m"}]}. Throws core::InputError naming the file, the object and the field.
Scene read_scene_json(const std::string& path);
Scene parse_scene_json(const std::string& text, const std::string& source);

enum class Band { Colour, Thermal };

struct SensorEffects {
  double exposure = 1.0;              ///< colour gain
  double thermal_min_c = 5, thermal_max_c = 40;  ///< 8-bit span of the thermal output
  double noise_sigma = 2.0;           ///< 8-bit levels
  double vignetting = 0.25;           ///< relative fall-off at the image corner
  double blur_sigma_px = 0.7;         ///< optics (0: none)
  double halo_c = 2.5;                ///< thermal: cool halo depth around warm objects
};

/// The synthetic thermal sensor is radiometric: grey level g of its 8-bit output reads
/// thermal_min_c + g (thermal_max_c - thermal_min_c) / 255 degrees C. `celsius` becomes CV_32F.
void thermal_to_celsius(const cv::Mat& grey8, const SensorEffects& effects, cv::Mat& celsius);

/// An object where a camera sees it: its index in Scene::objects, the pixel of its centre and the
/// bounding box of its projected outline (inclusive pixel coordinates, clipped to the image).
struct VisibleObject {
  size_t index = 0;
  cv::Point2d centre_px;
  cv::Rect box;
};

class Renderer {
 public:
  explicit Renderer(Scene scene);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Registers a camera (its ray grid, vignetting and noise tile are computed here); returns its index.
  int add_camera(const CameraModel& cam, Band band, const SensorEffects& effects = {});
  const CameraModel& camera(int index) const;
  const Scene& scene() const;
  /// Replaces the scene's objects (moving vehicles: once per frame time); the baked ground is kept.
  void set_objects(std::vector<SceneObject> objects);

  /// A frame (CV_8UC3 colour, CV_8UC1 thermal) seen from `vehicle` with `ptu`; `t_s` seeds the
  /// frame's noise. `out` is reused when it has the right size and type.
  void render(int camera, const VehiclePose& vehicle, const PtuAngles& ptu, double t_s, cv::Mat& out) const;
  /// The same with the pose looked up at t_s - camera's time offset.
  using PoseAt = std::function<std::pair<VehiclePose, PtuAngles>(double t_s)>;
  void render_at(int camera, const PoseAt& pose_at, double t_s, cv::Mat& out) const;
  /// Ground truth: the objects whose centre projects inside the image.
  std::vector<VisibleObject> visible(int camera, const VehiclePose& vehicle, const PtuAngles& ptu) const;
  /// A scene position (east, north, up in metres) as WGS84.
  gis::LatLonAlt to_wgs84(double e_m, double n_m, double u_m = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What `camera` (with its ray grid `grid`) sees of a calibration target image `board` (e.g.
/// calibration.hpp's pattern_image, `board_res_m` metres per pixel) lying flat on the ground at
/// `board_centre`, from `vehicle` with `ptu`: for rehearsing calibration on rendered views. Ground
/// outside the board is black; no noise (add it as wanted).
cv::Mat render_calibration_view(const RayGrid& grid, const CameraModel& camera, const cv::Mat& board, double board_res_m,
                                const VehiclePose& vehicle, const PtuAngles& ptu, const gis::LatLonAlt& board_centre);

}  // namespace kestrel::vision
