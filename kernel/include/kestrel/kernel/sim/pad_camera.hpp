// The simulator's downward camera over a landing pad (target kestrel::simcamera): a pad of side
// `pad_size_m` with an ArUco DICT_4X4_50 marker on the floor, rendered from the body's true pose at a
// camera rate (the vision renderer: blur, sensor noise), the frames handed to the pad tracker
// (estimation/marker_navigator.hpp), which places the pad with the vehicle's *estimate* — what a real
// vehicle's camera would do. `set_occluded` covers the pad in the frames (something lying on it).
#pragma once

#include <cstdint>
#include <memory>

#include <opencv2/core.hpp>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/estimation/marker_navigator.hpp"
#include "kestrel/kernel/sim/rigid_body.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::kernel::sim {

struct PadCameraParams {
  Eigen::Vector2d pad_ne_m = Eigen::Vector2d::Zero();  ///< where the pad really is (north, east from home)
  double pad_size_m = 1.0;
  int marker_id = 0;
  double rate_hz = 20;
  std::uint64_t seed = 1;
};

class PadCamera {
 public:
  /// `body` must outlive the camera. The default camera: 640 x 480, 90 degrees across (a wide landing camera), under the body, nadir.
  PadCamera(const RigidBody& body, const gis::LatLonAlt& home, const PadCameraParams& p);
  PadCamera(const RigidBody& body, const gis::LatLonAlt& home, const PadCameraParams& p, vision::CameraModel cam,
            const vision::PtuAngles& ptu);
  /// Takes a frame when one is due at `t_s` and looks for the pad in it; true when a frame was taken.
  bool step(double t_s, const NavEstimate& nav);
  void set_occluded(bool on) { occluded_ = on; }
  const LandingTargetSource& target() const { return tracker_; }
  const PadTracker& tracker() const { return tracker_; }
  const PadCameraParams& params() const { return p_; }
  const cv::Mat& last_frame() const { return grey_; }

 private:
  const RigidBody& body_;
  PadCameraParams p_;
  gis::LocalFrame home_;
  vision::Renderer renderer_;
  int camera_ = 0;
  vision::PtuAngles ptu_;
  PadTracker tracker_;
  double next_s_ = 0;
  bool occluded_ = false;
  cv::Mat frame_, grey_;
};

}  // namespace kestrel::kernel::sim
