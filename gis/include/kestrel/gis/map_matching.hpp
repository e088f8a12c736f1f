// Online map matching: a hidden Markov model over road candidates (Newson & Krumm 2009, as in
// Valhalla Meili and FMM) decoded by Viterbi with a bounded lag. Feed time-ordered observations of
// any number of tracks; each result is final when emitted, once `lag` newer observations of its
// track spanning `lag_s` seconds exist (plus the next observation when fixes are grouped by
// aggregate_s). A position with no road within the search radius is off-road; a position that no
// route links to the chain is an outlier, decided on its own; after `max_outliers` of them in a
// row, a time gap, or time going backwards, a track's chain restarts.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

/// One geolocated position of a track. Observations of one track must come in increasing t_s.
struct Observation {
  double t_s = 0;  ///< seconds, any epoch
  std::string track_id;
  double lat_deg = 0;
  double lon_deg = 0;
};

/// The matched position of one observation.
struct MatchResult {
  double t_s = 0;
  std::string track_id;
  std::string road_id;  ///< Road::id; empty when off-road
  int road_index = -1;  ///< index into RoadNetwork::roads(); -1 when off-road
  Direction direction = Direction::forward;  ///< relative to the road's coordinate order
  double s_m = 0;       ///< along-road position from the road's first vertex
  double offset_m = 0;  ///< lateral offset from the road geometry, positive right of travel
  int lane = -1;        ///< lane guess, 0 = rightmost in the direction of travel; -1 when off-road
  bool in_crossing = false;
  std::string crossing_id;  ///< Crossing::id when in_crossing
  double p = 0;  ///< probability of the chosen candidate among its column's candidates; 0 off-road
  /// The track's bias estimate (metres east, north) subtracted from this fix before matching
  /// (MatcherConfig::bias_estimation); 0 when off. s_m, offset_m and lane refer to the corrected fix.
  double bias_e_m = 0;
  double bias_n_m = 0;
  bool on_road() const { return road_index >= 0; }
};

/// Model parameters. Defaults suit vehicle tracks at about 1 Hz with metre-level noise (bias up to
/// 3 m, spread up to 5 m); sparse GPS (minutes apart) wants a larger radius, sigma and beta.
struct MatcherConfig {
  double search_radius_m = 25;  ///< candidates farther than this are ignored; none -> off-road
  int max_candidates = 10;      ///< road directions kept per observation (closest first)
  double sigma_m = 5;           ///< emission: Gaussian of the lateral distance to the direction's lanes
  double beta_m = 10;           ///< transition: exponential of |route distance - straight distance|
  int lag = 12;                 ///< observations kept undecided per track (at least)
  /// ... and at least this long: at a tracker's 10-25 Hz, 12 fixes are half a second, too short a
  /// look-ahead to place a turn; a fix is decided once `lag` newer fixes exist that span lag_s
  /// (at most 16 * lag fixes are kept). At 10-20 Hz with 5 m of noise per axis, 2 s decided
  /// 97.7-98.5 % of positions right on SUMO traffic, 4 s 99.2-99.4 %, 6 s 0.1 % more (docs/GIS.md).
  double lag_s = 4;
  /// Fixes of a track less than this apart (from the first of a group) are matched as one HMM
  /// column at their mean time and position, and each still gets its own result; at 1 Hz every fix
  /// is its own column. A fix waits for the next one of its track (or a flush) before it is matched.
  double aggregate_s = 0.5;
  /// How long after a fix its result can come out at most in normal flow: the decision lag, the
  /// grouping window and the wait for the group's next fix (half a second of slack). Consumers that
  /// reorder results (kestrel traffic) size their buffers by it. With fixes `fix_interval_s` apart,
  /// `lag` of them can take longer than lag_s: at 1 Hz results come 12 s after their fix.
  double output_delay_s(double fix_interval_s = 0) const {
    const double by_fixes = lag * fix_interval_s;
    return (by_fixes > lag_s ? by_fixes : lag_s) + aggregate_s + 0.5;
  }
  double max_gap_s = 60;        ///< a longer time step starts a new chain
  double max_speed_mps = 70;    ///< a transition needing a faster route is impossible
  double backward_tolerance_m = 30;  ///< jitter backwards along the same road piece allowed
  double max_route_factor = 3;  ///< route search bound: factor * straight distance + 2 * radius
  int speed_window = 4;         ///< fixes back for the speed estimate in transitions (< 2: off)
  double speed_weight = 0.5;    ///< weight of speed * dt against the one-step straight distance
  double speed_max_step_s = 5;  ///< the speed estimate is used only for steps up to this long
  int max_outliers = 3;         ///< unlinkable positions skipped before the chain is restarted
  /// Along-path smoothing: a decided position is placed on the path by a least-squares fit of
  /// the path coordinate over this many seconds either side (within the lag); 0: off.
  double smooth_window_s = 5;
  /// Transition cost of changing road piece: turn_cost * (1 - cos(heading change)) / 2, i.e. 0
  /// straight on, turn_cost / 2 for a right angle, turn_cost for a U-turn (log-probability units).
  double turn_cost = 1.5;
  /// Emission cost of a road direction against the direction of motion over the last few seconds:
  /// heading_weight * (1 - cos(angle)) / 2, trusted only once the vehicle has moved 10-30 m.
  double heading_weight = 2;
  /// Extra transition cost of turning round onto the other direction of the same road piece.
  double u_turn_cost = 2;
  /// Per-track bias estimation: the constant part of a track's geolocation error is estimated
  /// from how far its confidently matched fixes lie beside their lanes, and later fixes are
  /// corrected by it before matching (offset_m and lane are then relative to the corrected fix).
  bool bias_estimation = true;
  double bias_prior_m = 2;     ///< prior standard deviation of the bias per axis (regularisation)
  double bias_memory_s = 300;  ///< the evidence fades with this time constant (a drifting bias); 0: never
  /// The tracks come from one sensor (one UAV's camera): most of their bias is the sensor's (GPS,
  /// mounting, PTU, calibration; thesis ch. 2), so every track's evidence also goes into one sensor
  /// estimate, and each track's estimate is regularised towards it instead of towards zero — a new track
  /// (a tracker loss) starts from the sensor's bias instead of from no estimate. With independent
  /// per-track biases the sensor estimate stays near their mean, about zero.
  bool shared_bias = true;
};

class OnlineMatcher {
 public:
  /// `network` must outlive the matcher.
  explicit OnlineMatcher(const RoadNetwork& network, MatcherConfig config = {});
  ~OnlineMatcher();
  OnlineMatcher(OnlineMatcher&&) noexcept;
  OnlineMatcher& operator=(OnlineMatcher&&) noexcept;

  /// Add one observation; appends the results that became final (for any track) to `out`, each
  /// track's results in its observation order. Never throws on data: a NaN/out-of-range position
  /// gives an off-road result, a non-increasing time starts a new chain.
  void push(const Observation& obs, std::vector<MatchResult>& out);
  /// Decide and emit everything pending for one track (e.g. when it ends) / for all tracks.
  void flush(const std::string& track_id, std::vector<MatchResult>& out);
  void flush(std::vector<MatchResult>& out);
  /// Observations received but not yet emitted.
  std::size_t pending() const;
  const MatcherConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::gis
