// The marker detector (vision/markers.hpp) feeding marker navigation (marker_nav.hpp): a grey (or
// BGR) frame in, the body's pose fix out, from every mapped marker found in it. And the landing
// target of vision-based landing: the pad's marker seen by a downward camera, placed in the local
// frame with the vehicle's estimate — a `LandingTargetSource` for the landing mode (control_modes.hpp,
// marker_landing.hpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/kernel/control_modes.hpp"
#include "kestrel/kernel/estimation/marker_nav.hpp"
#include "kestrel/vision/markers.hpp"

namespace kestrel::kernel {

class MarkerNavigator {
 public:
  /// Detects markers of `dictionary` (OpenCV's names; throws core::InputError on an unknown one) with
  /// the camera `cam` mounted as `mount`. Markers not in `map` are ignored.
  MarkerNavigator(MarkerMapById map, vision::CameraModel cam, CameraMount mount,
                  const std::string& dictionary = "DICT_4X4_50", const LocateParams& locate = {});
  /// The body's pose from the frame taken at `t_s`; empty when no mapped marker was usable.
  std::optional<PoseFix> process(const cv::Mat& frame, double t_s, const NavEstimate* predicted);
  /// The mapped markers among `obs`, with both pose candidates (scaled to each marker's size).
  std::vector<SeenMarker> mapped(const std::vector<vision::MarkerObservation>& obs) const;
  const std::vector<vision::MarkerObservation>& last_observations() const { return last_; }
  const MarkerMapById& map() const { return map_; }

 private:
  MarkerMapById map_;
  vision::CameraModel cam_;
  CameraMount mount_;
  LocateParams locate_;
  vision::MarkerDetector detector_;
  std::vector<vision::MarkerObservation> last_;
};

/// The landing pad's position from its marker (id `pad_id`, side `size_m`) in a downward camera's
/// frames: the marker's position in the camera (the IPPE solution, whose translation is unambiguous)
/// through the camera mount and the vehicle's estimated attitude and position into the local frame.
class PadTracker final : public LandingTargetSource {
 public:
  PadTracker(int pad_id, double size_m, vision::CameraModel cam, CameraMount mount,
             const std::string& dictionary = "DICT_4X4_50");
  /// Looks for the pad in `frame` taken at `t_s` from the estimated state `x`; true when it was seen.
  bool process(const cv::Mat& frame, double t_s, const NavEstimate& x);
  /// The same from a marker observation made elsewhere (corners and pose in this camera).
  void observe(const vision::MarkerObservation& obs, double t_s, const NavEstimate& x);
  std::optional<Eigen::Vector3d> pad_ned_m(double& seen_at_s) const override;
  /// Frames processed and frames the pad was seen in.
  int frames() const { return frames_; }
  int seen() const { return seen_; }

 private:
  int pad_id_;
  vision::CameraModel cam_;
  CameraMount mount_;
  vision::MarkerDetector detector_;
  std::optional<Eigen::Vector3d> pad_;
  double seen_at_s_ = 0;
  int frames_ = 0, seen_ = 0;
};

}  // namespace kestrel::kernel
