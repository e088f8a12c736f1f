// The traffic pipeline: matched road positions -> anchoring (car hypotheses checked by MTL) ->
// qualitative relations with hysteresis -> primitive events -> chronicle recognition. Positions may
// arrive out of time order by up to `reorder.max_delay_s` (a map matcher decides with a lag); later
// ones are counted as late and reported. Everything is driven by the positions' own times.
//
// Primitive events (the chronicle vocabulary, argument names in brackets):
//   anchored(car, track)  unlinked(car, track)
//   on_road_start/on_road_end(car, road, direction)       direction: forward|backward
//   lane_start/lane_end(car, road, lane)                   lane: 0 = rightmost
//   opposite_lane_start/opposite_lane_end(car, road)
//   in_crossing_start/in_crossing_end(car, crossing)
//   near_crossing_start/near_crossing_end(car, crossing)
//   turned(car, crossing, direction)                       direction: left|right|straight|u_turn
//   behind_start/behind_end, beside_start/beside_end, in_front_start/in_front_end(car, other, road)
//   oncoming_near_start/oncoming_near_end(car, other, road)   (roads with one lane per direction)
//   stopped_start/stopped_end(car)
//   over_limit_start/over_limit_end(car, road)
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/reasoning/stream.hpp"
#include "kestrel/traffic/road_position.hpp"

namespace kestrel::traffic {

using reasoning::ChronicleSet;
using reasoning::EngineStats;
using reasoning::Event;
using reasoning::StreamPolicy;
using reasoning::Vocabulary;

/// Thresholds of the pipeline (metres, seconds, metres per second). Defaults are tuned on the SUMO
/// scenarios of scripts/traffic with the geolocation noise of the original system.
struct TrafficConfig {
  // Reorder bound 3 s for matched input; behind the GIS matcher (`kestrel traffic --tracks`) it must be
  // at least gis_feed_delay_s at the tracks' rate (5.75 s at 10-25 Hz), or matched positions are late.
  StreamPolicy reorder{0.04, 3, 3.0, 1 << 16};
  // Anchoring: a track becomes a car when `anchor_formula` is satisfied; a car loses its track when
  // `keep_formula` is violated. Signals: on_network (0/1), speed_mps, match_p.
  std::string anchor_formula = "eventually (historically[0,0.5] (on_network && speed_mps < 70) && once[0.5,inf] true)";
  std::string keep_formula = "always (once[0,3] on_network) && always speed_mps < 90";
  double lost_after_s = 0.3;       // a car whose track is silent this long may be re-linked
  double relink_max_gap_s = 5;     // ... up to this long
  double relink_gate_m = 8;        // gate on the predicted along-road position
  double relink_gate_mps = 3;      // gate growth per second of gap
  double relink_speed_gate_mps = 8;  // and on the speed difference
  double relink_probation_s = 0.8; // a new track is compared with lost cars after this long
  // Re-linking across a crossing (the new track may be on any of its roads), on observed positions.
  double relink_crossing_probation_s = 0.25;  // tried once, this long after the new track's first sample
  double relink_crossing_max_gap_s = 3;  // a car gone longer at a crossing may have left the scene
  double relink_crossing_reach_m = 40;  // the new track within this of the crossing's area
  double relink_crossing_gate_m = 4;    // |path - speed * gap| within this + fraction * speed * gap
  double relink_crossing_gate_fraction = 0.15;  // (+ relink_gate_mps per second of gap)
  double relink_crossing_min_cos = 0.2;  // the displacement not backwards from the car's heading
  // Filters.
  double position_sigma_m = 3;     // measurement noise of s
  double accel_sigma_mps2 = 2;     // process noise of the constant-velocity filter
  double outlier_gate_m = 12;      // an along-road jump beyond this (after prediction) is an outlier
  int confirm_samples = 2;         // consecutive samples that confirm a road, lane or crossing change
  double crossing_window_s = 0.2;  // in/out of a crossing: majority of the samples of this window
  // In a crossing (when its area is known): the observed position filtered per axis (constant velocity,
  // measurement sigma fix_sigma_m, process noise fix_accel_mps2) inside the area by crossing_enter_m; a
  // car inside leaves it only crossing_exit_m beyond the border.
  double fix_sigma_m = 2.5;
  double fix_accel_mps2 = 3;
  double crossing_enter_m = 0;
  // A car slower than crossing_slow_mps (filtered) enters only crossing_enter_slow_m inside the area: a
  // car queued at the stop line, at the border, with a biased position already inside it, has not entered.
  double crossing_slow_mps = 2.5;
  double crossing_enter_slow_m = 2.0;
  double crossing_exit_m = 0.5;
  double crossing_lost_s = 0.6;    // a car unseen this long inside a crossing has left it
  double turn_lookback_s = 3.0;    // the road before a crossing: the one held longest in this window
  double turn_exit_skip_s = 0.5;   // the road after it: the one held longest from this long after leaving ...
  double turn_decide_s = 3;        // ... until this long after leaving (or entering the next crossing)
  // With the crossing's arms known (RoadContext), the way in and out are the arms the car's own
  // positions lie along: each point's distance capped at arm_cap_m, an arm the car moves along the wrong
  // way (more than arm_motion_m) loses. The way out is decided turn_exit_m beyond the area (at least
  // turn_exit_min_s after leaving), from the positions since turn_exit_back_s before leaving.
  double arm_cap_m = 10;
  double arm_motion_m = 4;
  double turn_exit_m = 15;
  double turn_exit_min_s = 0.8;
  double turn_exit_back_s = 0.3;
  double crossing_move_m = 3;      // ... and this much travel along the road since the last change
  double confirm_road_s = 0.2;     // ... for a road or lane change
  // Relations between cars on the same road and direction (centre to centre along the road).
  double beside_m = 3;             // |ds| <= beside_m: beside
  double hysteresis_m = 0.5;       // a relation changes only beyond its border by this much
  double pair_range_m = 80;       // pairs farther apart along the road are not related
  double wrong_direction_mps = 2.0;  // moving backwards in the matched direction this fast ...
  double wrong_direction_s = 0.6;    // ... this long: the car travels the other way (direction corrected)
  double wrong_direction_m = 5;      // ... once it has also gone back this far (beyond the position noise)
  double backwards_mps = 1.0;      // a car this fast against its matched direction is not related
  double opposite_lane_m = 0.6;    // offset left of the road geometry (negative) beyond this: opposite lane
  double oncoming_near_m = 150;
  double near_crossing_m = 25;     // distance from a crossing's area (approximated by its radius)
  double stopped_mps = 1.0, moving_mps = 2.0;  // stopped below, moving again above: the speed of a line
  double stop_window_s = 3;        // through the observed positions of this window (of one track) ...
  double stop_min_span_s = 2.7;    // ... once they span this long (a new track decides only then)
  double over_limit_mps = 2.0;     // tolerance above the speed limit (ends 1 m/s lower) ...
  double limit_window_s = 8;     // ... on the mean speed over this window (the line through the observed
                                 // positions of one track; without them, the along-road travel)
};

/// Counts for the end-of-run report.
struct TrafficStats {
  std::uint64_t positions = 0;
  std::uint64_t late = 0;          // behind the reorder buffer's watermark (not processed)
  std::uint64_t outliers = 0;      // rejected by the along-road gate
  std::uint64_t off_road = 0;
  std::uint64_t primitive_events = 0;
  std::uint64_t cars = 0;
  std::uint64_t relinks = 0;
  std::uint64_t unlinks = 0;
};

/// Argument names and which arguments are cars, for each primitive event.
struct PrimitiveSpec {
  std::string name;
  std::vector<std::string> args;
  std::vector<bool> is_car;
};
const std::vector<PrimitiveSpec>& traffic_primitives();
Vocabulary traffic_vocabulary();

/// The standard traffic chronicles (examples/chronicles/traffic.chron, compiled in).
const std::string& standard_traffic_chronicles();

class TrafficPipeline {
 public:
  /// `context`, `symbols` and `chronicles` (finalized) must outlive the pipeline.
  TrafficPipeline(const RoadContext& context, SymbolTable& symbols, const ChronicleSet& chronicles,
                  TrafficConfig config = {});
  ~TrafficPipeline();

  /// One matched position; recognised chronicle events (private ones too) are appended to `out`.
  void push(const RoadPosition& p, std::vector<Event>& out);
  /// End of input: releases buffered positions and completes what the stream allows.
  void finish(std::vector<Event>& out);
  /// Optional observer of every primitive event (tests, --explain debugging).
  void on_primitive(std::function<void(const Event&)> f);
  /// Optional observer of late positions (the CLI reports them).
  void on_late(std::function<void(const RoadPosition&)> f);

  /// Every input track id anchored to `car`, in the order they were linked (empty if not a car).
  const std::vector<Symbol>& tracks_of(Symbol car) const;
  /// Where `car` was observed closest to time `t` among its recent positions (the last few seconds it
  /// keeps), else its last observed position; local metres of the network's frame. False when the car
  /// is unknown or has no observed position (matched input without lat/lon).
  bool position_at(Symbol car, double t, double& e_m, double& n_m) const;
  /// The car's road and along-road position (from the road's first vertex) as last filtered; false
  /// when the car is unknown or not on a road. For where an event happened without observed positions.
  bool road_position_of(Symbol car, Symbol& road, double& s_m) const;
  const TrafficStats& stats() const;
  const EngineStats& engine_stats() const;
  std::size_t live_cars() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::traffic
