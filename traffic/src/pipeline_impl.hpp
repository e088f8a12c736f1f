// Private to the traffic pipeline: the state of TrafficPipeline::Impl (tracks, cars, pairs, the
// reorder buffer and the chronicle engine) and the declarations of its steps, which live in one file per
// concern:
//   pipeline.cpp   construction, the per-position flow (reorder, along-road filter, anchoring), the API
//   anchoring.cpp  new cars, re-linking a new track to a lost car (on its road or across a crossing),
//                  retiring and forgetting cars
//   car.cpp        one car's update from its track's position (road, crossing, lane, nearness)
//   crossings.cpp  inside/near a crossing, entering, stopping at the border, lost inside
//   turns.cpp      the arms a car came in and went out on, the turn class
//   speeds.cpp     the position filter and the line fits behind the stopped and over-limit states
//   relations.cpp  roads, pairwise relations with hysteresis, oncoming cars
// and primitives.cpp (the event vocabulary), geometry.cpp and filters.hpp (small helpers).
#pragma once

#include <cmath>
#include <deque>
#include <functional>
#include <initializer_list>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "filters.hpp"
#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/reasoning/mtl.hpp"
#include "kestrel/reasoning/stream.hpp"
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::traffic {

using namespace detail;
using reasoning::ChronicleEngine;
using reasoning::MtlFormula;
using reasoning::MtlMonitor;
using reasoning::ReorderBuffer;
using reasoning::Sample;
using reasoning::Verdict;

struct TrafficPipeline::Impl {
  enum Ev : int {
    kAnchored, kUnlinked, kOnRoadS, kOnRoadE, kLaneS, kLaneE, kOppS, kOppE, kInXS, kInXE, kNearXS, kNearXE,
    kBehindS, kBehindE, kBesideS, kBesideE, kFrontS, kFrontE, kOncS, kOncE, kStopS, kStopE, kLimS, kLimE,
    kTurned, kEvCount
  };

  struct Fix {
    double t, e, n;
  };

  struct Track {
    Symbol id = kNoSymbol;
    int car = -1;
    MtlMonitor anchor;
    double first_t = 0, last_t = 0;
    double interval_s = 0;  // the track's usual sample interval (running mean; 0 until two samples)
    Confirmed<RoadDir> road;
    AlongFilter f;
    int rejected = 0;
    bool probation_done = false;
    bool crossing_tried = false;
    Symbol flip_road = kNoSymbol;  // road on which the matcher's direction is inverted
    double backwards_since = -1;
    double backwards_from = 0;  // the filtered along-road position when it started going backwards
    std::deque<Fix> fixes;  // observed positions before the track is a car's (handed to it when linked)
    explicit Track(MtlMonitor m) : anchor(std::move(m)) {}
  };

  struct Car {
    Symbol id = kNoSymbol;
    Symbol track = kNoSymbol;
    std::vector<Symbol> tracks;
    MtlMonitor keep;
    bool active = true;
    double last_t = 0, retired_t = 0;
    double interval_s = 0;  // its current track's sample interval
    RoadDir road;  // confirmed, kNoSymbol when off-road
    double u = 0, v = 0;  // along-road position in the direction of travel, speed
    bool have_u = false;
    Confirmed<int> lane;
    Majority<Symbol> crossing{kNoSymbol, {}};
    Symbol near = kNoSymbol;
    Symbol crossing_prev = kNoSymbol;
    RoadDir crossing_road;   // road and position at the last crossing change
    double crossing_u = 0;
    Symbol limit_road = kNoSymbol;
    int lane_prev = -1;
    double offset_ema = 0;
    bool opposite = false, stopped = false, over_limit = false;
    double e_m = kNaN, n_m = kNaN;
    RoadDir entry;                     // road before entering the current/last crossing
    RoadDir road_outside;              // confirmed road at the last sample outside any crossing
    std::deque<std::pair<double, RoadDir>> road_hist;  // recent (time, road) changes, newest last
    Symbol turn_crossing = kNoSymbol;  // pending turn decision
    double turn_leave_t = 0;
    int entry_arm = -1;                // arm of the current/last crossing the car came from (-1: unknown)
    std::deque<Fix> fixes;             // recent observed positions (local metres)
    AlongFilter pe, pn;                // constant-velocity filter of the observed position, east and north
    Symbol pos_track = kNoSymbol;      // ... of this track (a new track has a new bias: the filter restarts)
    std::deque<std::pair<double, double>> u_hist;  // (time, u) of the last limit_window_s on this road ...
    Symbol u_track = kNoSymbol;                    // ... and track (a new track has a new bias)
    // Observed positions that passed the outlier gate, of the current track (a new track has another bias,
    // which would look like motion): the last stop_window_s (stopped state) and limit_window_s (over limit).
    LineFit stop_fit, limit_fit;
    Symbol fit_track = kNoSymbol;
    double fit_track_t = 0;  // the first position of that track
    double entry_e = kNaN, entry_n = kNaN;  // filtered position where the current visit was entered
    bool held = false;  // a visit was undone (stopped at the border) and the car still stands
    double road_since = 0;  // when the current road was confirmed
    double limit_from = -1e300;  // the over-limit speed is from positions since then (the last turn's end)
    int pos_rejected = 0;
    explicit Car(MtlMonitor m) : keep(std::move(m)) {}
  };

  // When the separation `d` of a pair crossed a border `b`: a relation is decided only beyond the
  // border by the hysteresis (and from filtered, noisy positions), so the decision comes after the
  // crossing. The crossing is estimated as the midpoint between the first sample beyond the border in
  // the current approach and the last sample before it (without noise: between the two samples that
  // straddle it; with noise: the middle of the samples that flicker across it).
  struct Border {
    double last_low = kNaN, last_high = kNaN;    // last sample with d < b / d >= b
    double first_low = kNaN, first_high = kNaN;  // first such sample since d was beyond the far side
    void observe(double t, double d, double b, double h) {
      if (d < b) {
        last_low = t;
        if (std::isnan(first_low)) first_low = t;
      } else {
        last_high = t;
        if (std::isnan(first_high)) first_high = t;
      }
      if (d < b - h) first_high = kNaN;  // an approach from below starts afresh
      if (d > b + h) first_low = kNaN;
    }
    static double mid(double a, double b, double now) {
      return std::isnan(a) || std::isnan(b) ? now : std::min(now, 0.5 * (a + b));
    }
    double rose(double now) const { return mid(first_high, last_low, now); }
    double fell(double now) const { return mid(first_low, last_high, now); }
  };

  struct Pair {
    int rel = 0;  // of the lower-index car relative to the higher: -1 behind, 0 beside, 1 in front
    Symbol road = kNoSymbol;
    Border lo, hi;          // the borders -beside_m and +beside_m
    double changed = -1e300;  // estimated time of the last relation change
  };

  Impl(const RoadContext& c, SymbolTable& s, const ChronicleSet& cs, TrafficConfig cfg);

  static long cell(double m) { return static_cast<long>(std::floor(m / 50.0)); }
  static std::uint64_t grid_key(long x, long y) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y);
  }
  static std::uint64_t pair_key(int a, int b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
  }

  // An event decided at `t`; `t_change` (<= t, default t) is when the change it reports is estimated
  // to have happened (relations: the border crossing), bound by `from t_change to t` in a chronicle.
  void emit(int kind, double t, std::initializer_list<Symbol> args, double t_change = kNaN) {
    Event e;
    e.name = ev[kind];
    e.arity = static_cast<std::uint8_t>(args.size());
    std::size_t i = 0;
    for (Symbol a : args) e.args[i++] = a;
    e.t_start = e.t_end = t;
    if (!std::isnan(t_change)) e.t_start = std::min(t, t_change);
    ++stats.primitive_events;
    if (prim_cb) prim_cb(e);
    engine.push(e, *out);
  }
  Symbol dir_sym(TravelDirection d) const { return d == TravelDirection::kBackward ? s_backward : s_forward; }
  const RoadFacts* facts(Symbol road) const {
    auto it = ctx.roads.find(road);
    return it == ctx.roads.end() ? nullptr : &it->second;
  }
  const CrossingFacts* crossing_facts(Symbol x) const {
    auto it = crossing_index.find(x);
    return it == crossing_index.end() ? nullptr : &ctx.crossings[it->second];
  }
  // A car silent this long may be re-linked: lost_after_s, or more than one of its track's sample
  // intervals (a 1 Hz car is not lost between two samples).
  double lost_after(const Car& c) const { return std::max(config.lost_after_s, 1.5 * c.interval_s); }

  // pipeline.cpp
  void push(const RoadPosition& p) {
    ++stats.positions;
    buffer.push(Sample<RoadPosition>{p.t_s, p});
  }
  void process(const RoadPosition& raw);
  // anchoring.cpp
  void new_car(Track& tr);
  Car& link_track(Track& tr, int idx);
  void take_fixes(Car& c, Track& tr);
  double relink_score(const Track& tr, const Car& c, double t) const;
  bool try_relink(Track& tr, const RoadPosition& p);
  static int nearest_arm(const CrossingFacts& x, double e, double n);
  bool try_relink_crossing(Track& tr, const RoadPosition& p);
  static std::pair<double, double> gap_visit_times(const CrossingFacts& x, const Fix& a, const Fix& b);
  void retire(int idx);
  void sweep();
  // car.cpp
  void update_car(int idx, const Track& tr, const RoadPosition& p);
  // crossings.cpp
  Symbol crossing_of(const Car& c, const RoadPosition& p) const;
  Symbol nearest_crossing(double e, double n, Symbol current) const;
  void enter_crossing(Car& c, Symbol x);
  void stopped_at_the_border(Car& c);
  bool exit_decidable(const Car& c) const;
  void close_lost_visits();
  // turns.cpp
  int pick_arm(const Car& c, const CrossingFacts& x, double t0, double t1, bool entering,
               std::pair<int, double>* along = nullptr) const;
  Symbol classify(const CrossingArm& in, const CrossingArm& out, bool same_arm) const;
  void decide_turn(Car& c);
  RoadDir road_held_longest(const Car& c, double t0, double t1) const;
  // speeds.cpp
  void update_speed_states(Car& c);
  void filter_position(Car& c, Symbol track, double t_s, double e, double n);
  void keep_fix(Car& c, Symbol track, double t_s, double e, double n);
  // relations.cpp
  void change_road(int idx, RoadDir rd);
  void rel_events(int low, int high, int rel, bool start, Symbol road, double t_change = kNaN);
  void set_rel(int low, int high, Pair& pr, int target);
  void relate(int idx);
  void dissolve_all(int idx);

  const RoadContext& ctx;
  SymbolTable& sym;
  ChronicleEngine engine;
  TrafficConfig config;
  ReorderBuffer<RoadPosition> buffer;
  MtlFormula anchor_f, keep_f;
  std::vector<Event>* out = nullptr;
  std::function<void(const Event&)> prim_cb;
  std::function<void(const RoadPosition&)> late_cb;
  Symbol ev[kEvCount]{};
  Symbol s_forward, s_backward, s_straight, s_uturn, s_left, s_right;
  Symbol lane_sym[8]{};
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  std::unordered_map<Symbol, std::size_t> crossing_index;
  std::unordered_map<Symbol, Track> tracks;
  std::vector<Car> cars;
  std::vector<int> free_cars;
  std::deque<int> retired;
  std::unordered_map<Symbol, int> by_symbol;
  std::unordered_map<std::string, int> car_names;
  std::unordered_map<Symbol, std::vector<Symbol>> forgotten_tracks;
  std::unordered_map<std::uint64_t, std::vector<int>> groups;
  std::unordered_map<std::uint64_t, Pair> pairs;
  std::unordered_set<std::uint64_t> oncoming;
  double now = -1e300, next_sweep = -1e300, next_lost_check = -1e300;
  std::size_t live = 0;
  std::uint64_t turn_unknown = 0;
  TrafficStats stats;
};

}  // namespace kestrel::traffic
