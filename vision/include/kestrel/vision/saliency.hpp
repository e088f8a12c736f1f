// The saliency map (thesis Algorithm 1, eq. 2.18): detections over frames, geolocated and fused into
// bodies. Every body keeps T_frame, the time its location was inside the camera's footprint, and
// T_body, the time it was detected there; its certainty is p = T_body / T_frame. A body is confirmed
// when p >= threshold and T_frame >= the minimum observation time; observations of the same class
// closer than the merge radius to a body belong to it, and its position is their average. Output:
// GeoJSON Points (written atomically) and events ("body confirmed", "body withdrawn") taken from a
// queue or handed to a callback, for the charts. Maps of several UAVs merge into one.
// Time is the caller's (frame stamps); nothing here reads a clock.
#pragma once

#include <deque>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/gis/geodesy.hpp"

namespace kestrel::vision {

class CameraModel;
struct CameraPose;

struct SaliencyConfig {
  gis::LatLonAlt origin;            ///< the map's local frame (positions are averaged in it)
  double merge_radius_m = 3.0;      ///< thesis: "depending on the geolocation accuracy"
  double threshold = 0.5;           ///< p_body for a body (0.5 in the thesis's flight tests)
  double min_observation_s = 1.0;   ///< T_frame needed before a body can be confirmed
  /// Footprints kept this long: a new body's T_frame also counts the earlier frames that had its
  /// place in view before its first detection (0: count from the first detection only).
  double history_s = 10.0;
};

/// A detection in image coordinates, as the saliency map needs it: the pixel to geolocate (a box's
/// centre), the class name and the score. The detectors' `Detection` (detection.hpp, the detection
/// half of vision/) converts to it with its box centre, class_name(cls) and score.
struct PixelDetection {
  std::string class_name;
  double u_px = 0, v_px = 0;
  double score = 1;
};

/// One geolocated detection.
struct Observation {
  gis::LatLonAlt position;
  std::string class_name;
  double score = 1;
};

/// What one frame contributes: its duration, the camera's footprint on the ground (a polygon of
/// WGS84 points in order) and the frame's geolocated detections.
struct SaliencyFrame {
  double t_s = 0;
  double dt_s = 0;
  std::vector<gis::LatLonAlt> footprint;
  std::vector<Observation> observations;
};

struct Body {
  int id = 0;
  std::string class_name;
  gis::LatLonAlt position;    ///< average of the observations
  double e_m = 0, n_m = 0;    ///< the same in the map's frame
  double t_frame_s = 0, t_body_s = 0;
  int observations = 0;
  double score_sum = 0;
  double first_seen_t_s = 0, last_seen_t_s = 0;
  bool confirmed = false;
  double certainty() const { return t_frame_s > 0 ? t_body_s / t_frame_s : 0; }
};

struct SaliencyEvent {
  enum class Kind { Confirmed, Withdrawn };
  Kind kind = Kind::Confirmed;
  double t_s = 0;
  Body body;
  /// {"event":"body_confirmed"|"body_withdrawn","t":..,"id":..,"class":..,"lat":..,"lon":..,"certainty":..}
  std::string json() const;
};

class SaliencyMap {
 public:
  explicit SaliencyMap(SaliencyConfig config);
  /// Algorithm 1, lines 5-15, for one frame: associate or add each observation, then T_frame += dt
  /// for every body inside the footprint (or seen), T_body += dt for every body seen, and emit an
  /// event for every body whose confirmation changed. Never throws on data; non-finite positions
  /// are ignored.
  void update(const SaliencyFrame& frame);
  /// Adds another UAV's map: bodies of a class closer than the merge radius are one (times summed,
  /// positions weighted by observation counts), others are added.
  void merge(const SaliencyMap& other, double t_s);

  const std::vector<Body>& bodies() const { return bodies_; }
  const SaliencyConfig& config() const { return config_; }
  /// The events since the last call, oldest first.
  std::vector<SaliencyEvent> take_events();
  /// Called with every event as it happens (in addition to the queue).
  void on_event(std::function<void(const SaliencyEvent&)> callback) { callback_ = std::move(callback); }

  /// A GeoJSON FeatureCollection of Points: id, class, certainty, is_body, t_frame_s, t_body_s,
  /// observations, mean_score, first_seen_t, last_seen_t.
  std::string geojson() const;
  void write_geojson(const std::string& path) const;

 private:
  Body* nearest(const std::string& cls, double e, double n);
  void refresh(Body& b, double t_s);

  SaliencyConfig config_;
  gis::LocalFrame frame_;
  std::vector<Body> bodies_;
  std::vector<SaliencyEvent> events_;
  std::function<void(const SaliencyEvent&)> callback_;
  struct PastFootprint {
    double t_s, dt_s, emin, emax, nmin, nmax;
    std::vector<std::pair<double, double>> poly;  // (e, n)
  };
  std::deque<PastFootprint> history_;  // oldest first
  std::vector<unsigned> seen_;  // frame stamp per body
  unsigned stamp_ = 0;
  int next_id_ = 1;
};

/// The ground footprint of a camera: `per_side` points along each image edge geolocated (rays above
/// the horizon are cut at `max_range_m` horizontally).
std::vector<gis::LatLonAlt> camera_footprint(const CameraModel& cam, const CameraPose& pose, const gis::GroundModel& ground,
                                             int per_side = 4, double max_range_m = 2000);
/// A frame for SaliencyMap::update: the footprint and the detections' pixels geolocated.
SaliencyFrame make_saliency_frame(const CameraModel& cam, const CameraPose& pose, const gis::GroundModel& ground,
                                  std::span<const PixelDetection> detections, double t_s, double dt_s);

}  // namespace kestrel::vision
