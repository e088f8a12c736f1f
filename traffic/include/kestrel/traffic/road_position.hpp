// The input of the traffic pipeline: one map-matched position of one track, and the static facts about
// the road network the pipeline needs (lanes, speed limits, crossing positions, turn classes). These are
// traffic types on purpose: the adapter from kestrel::gis (gis_feed.hpp) is the only place
// that knows the GIS types, so the pipeline can also run on matched positions from a file.
#pragma once

#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "kestrel/reasoning/symbols.hpp"

namespace kestrel::traffic {

// The traffic module speaks the vocabulary of the reasoning core.
using reasoning::kNoSymbol;
using reasoning::Symbol;
using reasoning::SymbolTable;

enum class TravelDirection : std::uint8_t { kNone, kForward, kBackward };

/// One matched position. `road` is kNoSymbol when off-road; `crossing` is kNoSymbol unless the position
/// is inside a crossing. s_m/offset_m as in the GIS: along the road's coordinate order from its first
/// vertex; offset positive to the right of the direction of travel. e_m/n_m: the observed position in
/// local metres when known (NaN otherwise).
struct RoadPosition {
  double t_s = 0;
  Symbol track = kNoSymbol;
  Symbol road = kNoSymbol;
  TravelDirection direction = TravelDirection::kNone;
  double s_m = 0;
  double offset_m = 0;
  int lane = -1;
  Symbol crossing = kNoSymbol;
  double p = 0;
  double e_m = std::numeric_limits<double>::quiet_NaN();
  double n_m = std::numeric_limits<double>::quiet_NaN();
};

struct RoadFacts {
  int lanes_forward = 1;
  int lanes_backward = 1;
  double speed_limit_mps = 13.9;
  double length_m = 0;
};

struct Point2 {
  double e_m = 0, n_m = 0;
};

/// One way into or out of a crossing: a road end (or a road passing through) at one of the crossing's
/// junction nodes. `line` follows the road from the node outwards (first point: the node), `inbound`
/// is the direction of travel on `road` towards the crossing (outbound is the other one).
struct CrossingArm {
  Symbol road = kNoSymbol;
  TravelDirection inbound = TravelDirection::kForward;
  std::vector<Point2> line;
};

struct CrossingFacts {
  Symbol id = kNoSymbol;
  double e_m = 0, n_m = 0;  // centre, local metres
  double radius_m = 0;      // largest distance of the area's corners from the centre
  std::vector<CrossingArm> arms;  // empty when unknown: turns then come from the matched roads alone
  std::vector<Point2> polygon;    // the area (local metres, ring without repeated first point); empty
                                  // when unknown: then the input's `crossing` field says what is inside
};

/// Static network facts. `turns` maps a (from road, from direction, to road, to direction) key made by
/// turn_key to the symbol of "left", "right", "straight" or "u_turn".
struct RoadContext {
  std::unordered_map<Symbol, RoadFacts> roads;
  std::vector<CrossingFacts> crossings;
  std::unordered_map<std::uint64_t, Symbol> turns;

  static std::uint64_t turn_key(Symbol from, TravelDirection fd, Symbol to, TravelDirection td) {
    return (static_cast<std::uint64_t>(from) << 34) ^ (static_cast<std::uint64_t>(fd) << 32) ^
           (static_cast<std::uint64_t>(to) << 2) ^ static_cast<std::uint64_t>(td);
  }
};

/// A track's usual sample interval, kept as a running mean of its steps: a step over kMaxSampleStepS is
/// a gap (a lost track), not its rate; 0 until the track has two samples. Rate-dependent timeouts of
/// the GIS feed and the traffic pipeline scale with it.
constexpr double kMaxSampleStepS = 5;
inline double next_sample_interval(double interval_s, double step_s) {
  if (!(step_s > 0 && step_s <= kMaxSampleStepS)) return interval_s;
  return interval_s > 0 ? interval_s + 0.1 * (step_s - interval_s) : step_s;
}

}  // namespace kestrel::traffic
