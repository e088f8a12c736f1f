// The simulator's camera over a marker map (target kestrel::simcamera; the only part of the simulator
// that links OpenCV and the vision module). `marker_scene` turns a map of floor markers into a scene
// for the vision renderer (each marker a landing pad with its ArUco DICT_4X4_50 face; the pad's white
// border is a quarter of the marker's side). Two sources of pose fixes for the vision-aided flight
// stack (vision_flight_stack.hpp), both run at a camera rate from the simulated body's *true* pose:
//  - `RenderedMarkerPoses`: the real image path — the renderer draws the camera's frame (blur, sensor
//    noise, vignetting), the marker detector (vision/markers.hpp) finds the markers in it, and the
//    marker navigator (estimation/marker_nav.hpp) solves the body's pose. What the scenario tests fly.
//  - `ProjectedMarkerPoses`: a fast stand-in for long runs — the corners of the mapped markers fully in
//    view are projected through the camera model, given Gaussian pixel noise (seeded), and go to the
//    same solver. No image, no detector.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/estimation/marker_nav.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/kernel/sim/rng.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"
#include "kestrel/kernel/vision_flight_stack.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::kernel::sim {

/// Side of a renderer landing pad carrying a marker of side `marker_m` (render_objects.cpp's texture:
/// a 120-pixel marker in a 160-pixel face, corner pixel centres at the pad's corners).
double pad_size_for_marker(double marker_m);

/// A renderer scene around `home` (the world origin; world x north, y east, z down) with every marker
/// of `map` as a landing pad on the floor. Markers must lie flat (face up) with ids 0..49.
vision::Scene marker_scene(const MarkerMapById& map, const gis::LatLonAlt& home, std::uint64_t seed,
                           double half_extent_m = 10, double ground_res_m = 0.01);

/// The renderer's vehicle pose for a body state in the world frame around `home`.
vision::VehiclePose vehicle_pose(const RigidBodyState& s, const gis::LocalFrame& home);

/// The markers of `map` whose four corners a camera at the body's pose sees inside the image.
std::vector<SeenMarker> projected_markers(const MarkerMapById& map, const vision::CameraModel& cam,
                                          const CameraMount& mount, const RigidBodyState& s);

/// The vision-aided filter's noise densities for this simulated IMU (per-sample deviations at the IMU
/// rate turned into densities; bias walks as they are).
EskfParams eskf_params_for(const SensorParams& s);

struct CameraRate {
  double rate_hz = 20;
  double next_s = 0;
  /// True when a frame falls due at `t_s` (and schedules the next).
  bool due(double t_s);
};

class RenderedMarkerPoses final : public PoseFixSource {
 public:
  /// `body` must outlive the source; the camera looks through its pan-tilt unit held at `ptu`.
  RenderedMarkerPoses(const RigidBody& body, const MarkerMapById& map, const gis::LatLonAlt& home,
                      vision::CameraModel cam, const vision::PtuAngles& ptu, double rate_hz,
                      std::uint64_t seed, const LocateParams& locate = {});
  ~RenderedMarkerPoses() override;
  void poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) override;
  int frames() const { return frames_; }
  int fixes() const { return fixes_; }
  /// The last frame rendered (grey).
  const cv::Mat& last_frame() const { return grey_; }

 private:
  struct Detector;
  const RigidBody& body_;
  MarkerMapById map_;
  gis::LocalFrame home_;
  vision::Renderer renderer_;
  int camera_ = 0;
  vision::PtuAngles ptu_;
  CameraMount mount_;
  CameraRate rate_;
  LocateParams locate_;
  std::unique_ptr<Detector> detector_;
  cv::Mat frame_, grey_;
  int frames_ = 0, fixes_ = 0;
};

class ProjectedMarkerPoses final : public PoseFixSource {
 public:
  ProjectedMarkerPoses(const RigidBody& body, const MarkerMapById& map, vision::CameraModel cam,
                       const vision::PtuAngles& ptu, double rate_hz, double pixel_noise_px, std::uint64_t seed,
                       const LocateParams& locate = {});
  void poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) override;
  int frames() const { return frames_; }
  int fixes() const { return fixes_; }

 private:
  const RigidBody& body_;
  MarkerMapById map_;
  vision::CameraModel cam_;
  CameraMount mount_;
  CameraRate rate_;
  double noise_px_;
  Rng rng_;
  LocateParams locate_;
  int frames_ = 0, fixes_ = 0;
};

}  // namespace kestrel::kernel::sim
