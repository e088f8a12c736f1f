// The vehicle tracker of the traffic application (thesis 2.8.1). Tracks live on the ground (local
// east/north metres, a constant-velocity filter); every frame each track's predicted position is
// projected into the views (one view = one UAV's thermal camera, optionally with its colour camera, and
// the pose the UAV believes), and measured where it falls in view:
//   - thermal: the extreme value (warmest spot) in a small window (window_fraction of the image,
//     5 % as in the thesis) around the projected prediction; the warm blob around it (pixels within
//     blob_delta of the extreme) nearest the prediction, inside the gate, is the car's engine;
//   - colour: the centre of mass of the colour blob around it in HSV space, with the threshold set
//     every frame between the car's colour model and the window's background (so it follows
//     illumination changes), the model updated from the blob; it gives the car's centre;
//   - the position is the colour centre geolocated through the camera model, or (no colour blob) the
//     thermal spot moved back by `thermal_lead_m` along the track's motion; its covariance is
//     geolocation.hpp's first-order covariance from the pose, PTU, calibration and pixel sigmas.
// A track not found in its gate looks `reid_gate_m` further for a blob of its colour before new tracks
// start (a car's identity kept across a lane change or the hand-over between views). A track whose
// thermal blob is not found in two consecutive frames is lost: it reports nothing but keeps
// predicting and searching (its gate growing) for `reacquire_s`; found again it resumes under the same id
// (short occlusions), otherwise it is dropped. Two tracks near each other are merged only when neither
// was measured in the frame (two measured in it are two cars). Initialisation is automatic (every `init_every` frames: a
// car-sized warm blob, on a road of the GIS network, within `max_range_m` of the camera, not already
// tracked, with a colour blob of car size around it) or manual (a pixel). The tracker reads no clock:
// frames carry their stamps.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/gis/geodesy.hpp"
#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/geolocation.hpp"

namespace kestrel::gis {
class RoadNetwork;
}

namespace kestrel::vision {

/// One UAV's frames at one time. `thermal` (CV_8UC1, brighter = warmer) is required; `colour`
/// (CV_8UC3 BGR) may be empty. The pose is what the UAV believes (its estimator's).
struct TrackerView {
  const CameraModel* thermal_camera = nullptr;
  cv::Mat thermal;
  const CameraModel* colour_camera = nullptr;
  cv::Mat colour;
  VehiclePose vehicle;
  PtuAngles ptu;
  bool start_tracks = true;  ///< automatic initialisation in this view (false: it only measures tracks)
};

struct TrackerConfig {
  double window_fraction = 0.05;    ///< search window area / image area (thesis: 5 %)
  int min_contrast = 40;            ///< 8-bit levels: the extreme above the window's mean by this
  int blob_delta = 40;              ///< the blob: pixels within this of the extreme
  double gate_m = 3.5;              ///< a blob's distance from the prediction (grows while lost)
  double gate_growth_mps = 4;       ///< gate growth per second unseen (plus 3 sigma of the velocity times the step)
  double claim_m = 2;               ///< a blob measured by one track is not another's within this
  double merge_m = 2.5;             ///< two live tracks this close, neither measured, are one car (the shorter streak goes)
  int max_misses = 2;               ///< lost after this many consecutive missed frames
  double reacquire_s = 3;           ///< a lost track searches this long before it is dropped
  double thermal_lead_m = 1.5;      ///< the engine's distance ahead of the car's centre
  /// A track not measured in its gate this frame looks this much further for a blob its colour model
  /// finds (a lane change, a car at the hand-over between views) before any new track is started.
  double reid_gate_m = 4;
  // Colour blob.
  double colour_window_m = 9;       ///< side of the colour search window on the ground
  double colour_min_threshold = 18, colour_max_threshold = 70;  ///< HSV distance bounds of the adaptive threshold
  double colour_model_rate = 0.1;   ///< the colour model's update per frame
  double colour_min_area_m2 = 3, colour_max_area_m2 = 16;  ///< the blob's minimum-area rectangle
  /// Pieces of paint join while their minimum-area rectangle fits this: a car is 4.4 m here; 5.2 m stops
  /// at the gap (2.5 m in a queue) to the car ahead.
  double car_max_length_m = 5.2, car_max_width_m = 2.6;
  /// The colour centre this near the warm spot (heading unknown), or this near where the heading puts the
  /// centre (thermal_lead_m behind it); else it is another car's paint.
  double colour_warm_max_m = 2.6, colour_centre_max_m = 1.5;
  double heading_min_speed_mps = 1.5;  ///< a track's heading follows its velocity above this (kept below)
  // Automatic initialisation.
  int init_every = 5;               ///< frames between searches for new cars (0: manual only)
  double warm_min_area_m2 = 0.6, warm_max_area_m2 = 6;   ///< the engine's warm blob
  double max_range_m = 250;         ///< from the camera centre
  double road_margin_m = 1.5;       ///< beyond the carriageway's half width
  double min_separation_m = 3;      ///< from every live track's position
  // Filter.
  double position_sigma_m = 0.6, accel_sigma_mps2 = 3;
  /// Uncertainties of the geolocation (for each position's covariance).
  GeolocationSigmas sigmas;
  double ground_alt_m = 0;          ///< flat ground at this altitude (metres above the ellipsoid)
  /// Blobs are geolocated on the plane this high above the ground (a car's roof and bonnet): seen
  /// obliquely a roof on the ground plane would be off by its height times the ray's slope.
  double target_height_m = 0.9;
  int view_margin_px = 24;          ///< a track stays with its view while this far inside the image
  /// A view seeing the ground at a track coarser than this times the sharpest view there is tried last.
  double coarse_view_ratio = 0.75;
};

/// One tracked position (the `t,track_id,lat,lon` stream plus its covariance).
struct TrackPoint {
  double t_s = 0;
  std::uint32_t track_id = 0;
  gis::LatLonAlt position;
  cv::Matx22d cov_ne_m2 = cv::Matx22d::zeros();  ///< north, east
  int view = 0;                 ///< the view that measured it (the one that measured it before while it
                                ///< is view_margin_px inside, else the one seeing it nearest its centre)
  cv::Point2d thermal_px;       ///< where its thermal blob is in that view
  bool colour = false;          ///< true when the colour blob gave the centre
};

struct TrackerStats {
  std::uint64_t frames = 0, started = 0, lost = 0, reacquired = 0, dropped = 0, merged = 0;
  std::uint64_t reidentified = 0;  ///< measurements found only by the re-identification pass
};

class VehicleTracker {
 public:
  /// `roads` (may be null: initialisation anywhere) must outlive the tracker; `origin` is the local frame
  /// the filters work in (any point near the scene).
  VehicleTracker(const gis::RoadNetwork* roads, const gis::LatLonAlt& origin, TrackerConfig config = {});
  ~VehicleTracker();
  VehicleTracker(VehicleTracker&&) noexcept;
  VehicleTracker& operator=(VehicleTracker&&) noexcept;

  /// Processes the frames of time `t_s` (strictly increasing): measures every track, starts new ones
  /// (every init_every frames) and returns the positions of the tracks measured in this frame.
  std::vector<TrackPoint> step(double t_s, const std::vector<TrackerView>& views);
  /// Manual initialisation: starts a track on the warm blob nearest `thermal_px` of view `view` (within the
  /// search window) in the frames of the last step (or of `views` when given). Returns its id, or nullopt
  /// when there is no warm blob there.
  std::optional<std::uint32_t> start_track(const std::vector<TrackerView>& views, int view, cv::Point2d thermal_px,
                                           double t_s);

  /// Live tracks (not lost), with their filtered position.
  struct Live {
    std::uint32_t id;
    gis::LatLonAlt position;
    double ve_mps, vn_mps;
  };
  std::vector<Live> live() const;
  /// The filtered position of a live or lost track (for the PTU to follow), nullopt if dropped.
  std::optional<gis::LatLonAlt> position_of(std::uint32_t id) const;
  const TrackerStats& stats() const;
  const TrackerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::vision
