// A map of fiducial markers (thesis 3.5.3, eq. 3.3-3.6): every marker's pose in the frame of the
// first marker seen (the origin), built online from a sequence of frames — a new marker's pose
// comes from a frame in which an already-mapped marker is also seen — and then optimised as one
// bundle adjustment over every frame kept (marker poses and camera poses, the corners'
// reprojection errors) for one globally consistent map, where the online chain accumulates error
// with the distance from the origin. Saved and reloaded as JSON. A camera is located in the map from
// every mapped marker it sees (eq. 3.5-3.6, refined over all their corners).
//
// Frames: a marker's pose (rvec, tvec) maps marker-frame points into the map frame (the origin
// marker's frame, markers.hpp's conventions: x right, y up, z out of the face); a camera pose maps
// map-frame points into the camera frame.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/markers.hpp"

namespace kestrel::vision {

struct MapMarker {
  int id = -1;
  double size_m = 0;
  cv::Vec3d rvec{0, 0, 0}, tvec{0, 0, 0};  ///< marker frame -> map frame
  /// The four corners in the map frame (OpenCV's order, markers.hpp).
  std::array<cv::Vec3d, 4> corners() const;
};

/// A camera's pose in the map.
struct MapCameraPose {
  cv::Vec3d rvec{0, 0, 0}, tvec{0, 0, 0};  ///< map frame -> camera frame
  double reprojection_px = 0;             ///< RMS over every corner used
  int markers_used = 0;
  /// The camera's centre in the map frame.
  cv::Vec3d position() const;
};

class MarkerMap {
 public:
  struct Options {
    /// Observations whose IPPE solutions are ambiguous are not used to place new markers unless
    /// nothing better is in the frame.
    bool skip_ambiguous = true;
    /// Frames kept for the optimisation: those that see at least two mapped markers, at most this
    /// many (evenly thinned beyond).
    int max_frames = 300;
    /// Levenberg-Marquardt: iterations and the stop on relative cost decrease.
    int max_iterations = 50;
    double tolerance = 1e-10;
    /// Huber threshold of the corner residuals, pixels (down-weights a bad corner).
    double huber_px = 2.0;
  };

  MarkerMap() = default;
  /// An empty map of markers of `dictionary` (a name or a custom dictionary's file) and side
  /// `size_m` (every marker added gets this size).
  MarkerMap(std::string dictionary, double size_m, Options options);
  MarkerMap(std::string dictionary, double size_m) : MarkerMap(std::move(dictionary), size_m, Options{}) {}

  /// The online step: adds one frame's observations seen by `camera`. The first marker of the first
  /// frame becomes the origin; a marker not yet mapped is placed from the frame's camera pose,
  /// itself found from the mapped markers seen (eq. 3.3-3.6). Returns the frame's camera pose, or
  /// nullopt when it saw no mapped marker (then nothing is added).
  std::optional<MapCameraPose> add_frame(const std::vector<MarkerObservation>& obs, const CameraModel& camera);

  struct Report {
    double initial_rms_px = 0, final_rms_px = 0;
    int iterations = 0, frames = 0, markers = 0, residuals = 0;
  };
  /// Bundle adjustment over the frames kept by add_frame: every marker but the origin and every
  /// frame's camera pose, minimising the corners' reprojection errors (Levenberg-Marquardt on
  /// Eigen's dense Cholesky, Huber-weighted). The map's markers are replaced by the optimum.
  Report optimise();

  /// The camera's pose from every mapped marker in `obs` (best-conditioned marker first, then all
  /// corners together refined by Levenberg-Marquardt); nullopt when none is mapped.
  std::optional<MapCameraPose> locate(const std::vector<MarkerObservation>& obs, const CameraModel& camera) const;

  const std::map<int, MapMarker>& markers() const { return markers_; }
  int origin_id() const { return origin_id_; }
  const std::string& dictionary() const { return dictionary_; }
  double size_m() const { return size_m_; }
  size_t frames() const { return frames_.size(); }
  /// Adds or replaces a marker (for maps surveyed by other means); the first becomes the origin.
  void set_marker(const MapMarker& m);

  /// {"format": "kestrel-marker-map", "version": 1, "dictionary", "size_m", "origin_id",
  /// "markers": [{"id", "size_m", "rvec": [3], "tvec": [3]}]}.
  std::string to_json() const;
  /// Throws core::InputError naming `source`, the item and what was expected.
  static MarkerMap parse_json(const std::string& text, const std::string& source);
  /// Written atomically.
  void save(const std::string& path) const;
  static MarkerMap load(const std::string& path);

 private:
  struct Frame {
    cv::Vec3d rvec, tvec;  ///< map -> camera (the online estimate, then the optimum)
    double fx = 1;         ///< residual scale: pixels per normalised unit
    std::vector<std::pair<int, std::array<cv::Point2d, 4>>> corners;  ///< undistorted, normalised
  };
  std::string dictionary_;
  double size_m_ = 0;
  Options opt_;
  int origin_id_ = -1;
  std::map<int, MapMarker> markers_;
  std::vector<Frame> frames_;
};

}  // namespace kestrel::vision
