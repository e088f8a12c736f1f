// The traffic pipeline (traffic.hpp): reorder buffer, anchoring with MTL monitors, along-road filters,
// qualitative relations with hysteresis, primitive events into the chronicle engine.
#include "kestrel/reasoning/traffic.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>
#include <unordered_set>

#include "kestrel/reasoning/mtl.hpp"

namespace kestrel::reasoning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Constant-velocity Kalman filter along the road, in the direction of travel.
struct AlongFilter {
  double x = 0, v = 0;
  double p00 = 0, p01 = 0, p11 = 0;
  double t = 0;
  bool init = false;

  void reset(double t_s, double z, double v0, double r) {
    x = z;
    v = v0;
    p00 = r;
    p01 = 0;
    p11 = v0 == 0 ? 100 : 4;
    t = t_s;
    init = true;
  }
  void predict(double t_s, double q) {
    double dt = t_s - t;
    if (dt <= 0) return;
    x += v * dt;
    double dt2 = dt * dt;
    p00 += 2 * dt * p01 + dt2 * p11 + q * dt2 * dt2 / 4;
    p01 += dt * p11 + q * dt2 * dt / 2;
    p11 += q * dt2;
    t = t_s;
  }
  double innovation(double z) const { return z - x; }
  void update(double z, double r) {
    double y = z - x, s = p00 + r;
    double k0 = p00 / s, k1 = p01 / s;
    x += k0 * y;
    v += k1 * y;
    double n00 = (1 - k0) * p00, n01 = (1 - k0) * p01, n11 = p11 - k1 * p01;
    p00 = n00;
    p01 = n01;
    p11 = n11;
  }
};

// A value that changes only after `n` consecutive samples agree on the new value.
template <class T>
struct Confirmed {
  T value{};
  T candidate{};
  int count = 0;
  double since = 0;
  bool set = false;
  /// Returns true when the confirmed value changed: the new value was seen in `n` consecutive samples
  /// spanning at least `min_s` seconds.
  bool observe(const T& raw, int n, double t_s = 0, double min_s = 0) {
    if (!set) {
      value = raw;
      set = true;
      return true;
    }
    if (raw == value) {
      count = 0;
      return false;
    }
    if (raw == candidate && count > 0) ++count;
    else {
      candidate = raw;
      count = 1;
      since = t_s;
    }
    if (count >= n && t_s - since >= min_s) {
      value = raw;
      count = 0;
      return true;
    }
    return false;
  }
};

// A value decided by majority over the samples of the last `window_s` seconds, and at least the last
// `min_votes` (at least that many votes: a track with fewer samples per window still decides).
template <class T>
struct Majority {
  T value{};
  std::deque<std::pair<double, T>> votes;
  /// Returns true when the decided value changed.
  bool observe(const T& raw, double t_s, double window_s, bool allow_change = true, std::size_t min_votes = 2) {
    votes.push_back({t_s, raw});
    while (votes.size() > min_votes && votes.front().first < t_s - window_s) votes.pop_front();
    std::size_t best = 0;
    T best_v{};
    for (const auto& [t, v] : votes) {
      std::size_t n = 0;
      for (const auto& [t2, v2] : votes) n += v2 == v;
      if (n > best) {
        best = n;
        best_v = v;
      }
    }
    if (!allow_change || best_v == value || best < min_votes || 2 * best <= votes.size()) return false;
    value = best_v;
    return true;
  }
};

struct RoadDir {
  Symbol road = kNoSymbol;
  TravelDirection dir = TravelDirection::kNone;
  bool operator==(const RoadDir&) const = default;
  std::uint64_t key() const { return (static_cast<std::uint64_t>(road) << 2) | static_cast<std::uint64_t>(dir); }
};

double along(const RoadPosition& p) { return p.direction == TravelDirection::kBackward ? -p.s_m : p.s_m; }

TravelDirection reversed(TravelDirection d) {
  return d == TravelDirection::kForward ? TravelDirection::kBackward : TravelDirection::kForward;
}

// Distance of (e, n) from a polyline and the along-line position of its closest point.
std::pair<double, double> to_line(const std::vector<Point2>& line, double e, double n) {
  double best = 1e300, best_s = 0, s0 = 0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double ax = line[i].e_m, ay = line[i].n_m, dx = line[i + 1].e_m - ax, dy = line[i + 1].n_m - ay;
    const double l2 = dx * dx + dy * dy, l = std::sqrt(l2);
    const double f = l2 > 0 ? std::clamp(((e - ax) * dx + (n - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    const double d = std::hypot(e - ax - f * dx, n - ay - f * dy);
    if (d < best) {
      best = d;
      best_s = s0 + f * l;
    }
    s0 += l;
  }
  return {best, best_s};
}

// Whether (e, n) lies inside a polygon (even-odd rule), and its distance from the polygon's border.
bool in_polygon(const std::vector<Point2>& poly, double e, double n) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Point2 &a = poly[i], &b = poly[j];
    if ((a.n_m > n) != (b.n_m > n) && e < a.e_m + (n - a.n_m) * (b.e_m - a.e_m) / (b.n_m - a.n_m)) inside = !inside;
  }
  return inside;
}
double to_border(const std::vector<Point2>& poly, double e, double n) {
  double best = 1e300;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const double ax = poly[j].e_m, ay = poly[j].n_m, dx = poly[i].e_m - ax, dy = poly[i].n_m - ay;
    const double l2 = dx * dx + dy * dy;
    const double f = l2 > 0 ? std::clamp(((e - ax) * dx + (n - ay) * dy) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(e - ax - f * dx, n - ay - f * dy));
  }
  return best;
}

// Unit vector of an arm pointing away from its crossing (over its first ~20 m).
std::pair<double, double> arm_heading(const CrossingArm& a) {
  const auto& p = a.line[std::min<std::size_t>(2, a.line.size() - 1)];
  const double dx = p.e_m - a.line[0].e_m, dy = p.n_m - a.line[0].n_m, l = std::hypot(dx, dy);
  return l > 0 ? std::pair{dx / l, dy / l} : std::pair{0.0, 0.0};
}

// The least-squares line through a window of observed positions (time, east, north), kept as running
// sums: its slope is the mean velocity over the window. Times and coordinates are taken relative to the
// first position (re-based every 30 s, the sums then recomputed) so the sums stay small.
struct LineFit {
  struct P {
    double t, e, n;
  };
  std::deque<P> pts;
  double t0 = 0, e0 = 0, n0 = 0;
  double k = 0, st = 0, stt = 0, se = 0, ste = 0, sn = 0, stn = 0;

  void clear() {
    pts.clear();
    k = st = stt = se = ste = sn = stn = 0;
  }
  void add(double t, double e, double n) {
    if (pts.empty()) {
      clear();
      t0 = t, e0 = e, n0 = n;
    }
    pts.push_back({t, e, n});
    if (t - t0 > 30) rebase();
    else acc(pts.back(), 1);
  }
  void drop_before(double t) {
    while (!pts.empty() && pts.front().t < t) {
      acc(pts.front(), -1);
      pts.pop_front();
    }
    if (pts.empty()) clear();
  }
  /// The speed of the line and the window's span; span 0 with fewer than 3 positions or a span below
  /// `min_span_s`.
  std::pair<double, double> speed(double min_span_s) const {
    if (pts.size() < 3) return {0, 0};
    const double span = pts.back().t - pts.front().t;
    const double den = k * stt - st * st;
    if (span < min_span_s || den <= 0) return {0, 0};
    return {std::hypot(k * ste - st * se, k * stn - st * sn) / den, span};
  }

 private:
  void acc(const P& p, double w) {
    const double t = p.t - t0, e = p.e - e0, n = p.n - n0;
    k += w;
    st += w * t;
    stt += w * t * t;
    se += w * e;
    ste += w * t * e;
    sn += w * n;
    stn += w * t * n;
  }
  void rebase() {
    k = st = stt = se = ste = sn = stn = 0;
    t0 = pts.front().t, e0 = pts.front().e, n0 = pts.front().n;
    for (const auto& p : pts) acc(p, 1);
  }
};

}  // namespace

const std::vector<PrimitiveSpec>& traffic_primitives() {
  static const std::vector<PrimitiveSpec> specs = [] {
    std::vector<PrimitiveSpec> s;
    auto add = [&](std::string name, std::vector<std::string> args) {
      std::vector<bool> car;
      for (auto& a : args) car.push_back(a == "car" || a == "other");
      s.push_back({std::move(name), std::move(args), std::move(car)});
    };
    add("anchored", {"car", "track"});
    add("unlinked", {"car", "track"});
    for (auto se : {"_start", "_end"}) {
      std::string e = se;
      add("on_road" + e, {"car", "road", "direction"});
      add("lane" + e, {"car", "road", "lane"});
      add("opposite_lane" + e, {"car", "road"});
      add("in_crossing" + e, {"car", "crossing"});
      add("near_crossing" + e, {"car", "crossing"});
      add("behind" + e, {"car", "other", "road"});
      add("beside" + e, {"car", "other", "road"});
      add("in_front" + e, {"car", "other", "road"});
      add("oncoming_near" + e, {"car", "other", "road"});
      add("stopped" + e, {"car"});
      add("over_limit" + e, {"car", "road"});
    }
    add("turned", {"car", "crossing", "direction"});
    return s;
  }();
  return specs;
}

Vocabulary traffic_vocabulary() {
  Vocabulary v;
  for (const auto& s : traffic_primitives()) v[s.name] = static_cast<int>(s.args.size());
  return v;
}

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

  Impl(const RoadContext& c, SymbolTable& s, const ChronicleSet& cs, TrafficConfig cfg)
      : ctx(c), sym(s), engine(cs), config(std::move(cfg)),
        buffer(config.reorder, [this](const Sample<RoadPosition>& x) { process(x.value); },
               [this](const Sample<RoadPosition>& x) {
                 ++stats.late;
                 if (late_cb) late_cb(x.value);
               }) {
    static const std::vector<std::string> signals = {"on_network", "speed_mps", "match_p"};
    anchor_f = MtlFormula::parse(config.anchor_formula, signals);
    keep_f = MtlFormula::parse(config.keep_formula, signals);
    const auto& specs = traffic_primitives();
    const char* names[kEvCount] = {"anchored", "unlinked", "on_road_start", "on_road_end", "lane_start", "lane_end",
                                   "opposite_lane_start", "opposite_lane_end", "in_crossing_start", "in_crossing_end",
                                   "near_crossing_start", "near_crossing_end", "behind_start", "behind_end",
                                   "beside_start", "beside_end", "in_front_start", "in_front_end",
                                   "oncoming_near_start", "oncoming_near_end", "stopped_start", "stopped_end",
                                   "over_limit_start", "over_limit_end", "turned"};
    for (int i = 0; i < kEvCount; ++i) ev[i] = sym.intern(names[i]);
    (void)specs;
    s_forward = sym.intern("forward");
    s_backward = sym.intern("backward");
    s_straight = sym.intern("straight");
    s_uturn = sym.intern("u_turn");
    s_left = sym.intern("left");
    s_right = sym.intern("right");
    for (int i = 0; i < 8; ++i) lane_sym[i] = sym.intern(std::to_string(i));
    // Grid over crossings for near-crossing queries.
    for (std::size_t i = 0; i < ctx.crossings.size(); ++i) {
      const auto& x = ctx.crossings[i];
      crossing_index[x.id] = i;
      double reach = x.radius_m + config.near_crossing_m;
      for (long gx = cell(x.e_m - reach); gx <= cell(x.e_m + reach); ++gx)
        for (long gy = cell(x.n_m - reach); gy <= cell(x.n_m + reach); ++gy) grid[grid_key(gx, gy)].push_back(i);
    }
  }

  static long cell(double m) { return static_cast<long>(std::floor(m / 50.0)); }
  static std::uint64_t grid_key(long x, long y) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y);
  }

  // ------------------------------------------------------------------------------------------ events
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

  // ---------------------------------------------------------------------------------------- pipeline
  void push(const RoadPosition& p) {
    ++stats.positions;
    buffer.push(Sample<RoadPosition>{p.t_s, p});
  }

  void process(const RoadPosition& raw) {
    now = raw.t_s;
    RoadPosition p = raw;
    engine.advance(now, *out);
    if (now >= next_lost_check) {
      close_lost_visits();
      next_lost_check = now + 0.25;
    }
    if (now >= next_sweep) {
      sweep();
      next_sweep = now + 1.0;
    }
    auto it = tracks.find(p.track);
    if (it == tracks.end()) {
      it = tracks.emplace(p.track, Track(MtlMonitor(anchor_f))).first;
      it->second.id = p.track;
      it->second.first_t = p.t_s;
    }
    Track& tr = it->second;
    // Direction correction: a track that keeps moving backwards in the direction the matcher gave travels
    // the other way (a lateral bias can put a car on the wrong side of a two-way road).
    if (p.road != kNoSymbol && p.road == tr.flip_road) {
      p.direction = p.direction == TravelDirection::kForward ? TravelDirection::kBackward : TravelDirection::kForward;
      p.offset_m = -p.offset_m;
      p.lane = -1;
    }
    const bool on_road = p.road != kNoSymbol && p.direction != TravelDirection::kNone;
    if (!on_road) ++stats.off_road;
    bool usable = true;
    // Along-road filter of the track, in the frame of its confirmed road.
    RoadDir rd{on_road ? p.road : kNoSymbol, on_road ? p.direction : TravelDirection::kNone};
    const double r = config.position_sigma_m * config.position_sigma_m;
    const double q = config.accel_sigma_mps2 * config.accel_sigma_mps2;
    if (on_road) {
      double prev_v = tr.f.init ? tr.f.v : 0;
      const RoadDir last_road_ = tr.road.set ? tr.road.value : RoadDir{};
      if (tr.road.observe(rd, tr.f.init ? config.confirm_samples : 1, p.t_s, tr.f.init ? config.confirm_road_s : 0)) {
        // Keep the physical speed across road changes; a flip of direction on the same road reverses it
        // (a wrong-direction match then shows as negative speed and is not related to other cars).
        double v0 = prev_v;
        if (tr.road.value.road == last_road_.road && !(tr.road.value == last_road_)) v0 = -prev_v;
        tr.f.reset(p.t_s, along(p), v0, r);
      } else if (tr.road.value == rd) {
        tr.f.predict(p.t_s, q);
        double y = tr.f.innovation(along(p));
        if (std::fabs(y) > std::max(config.outlier_gate_m + std::fabs(tr.f.v) * 0.2, 3 * std::sqrt(tr.f.p00 + r))) {
          ++stats.outliers;
          usable = false;
          if (++tr.rejected >= 4) {
            tr.f.reset(p.t_s, along(p), tr.f.v, r);
            tr.rejected = 0;
            usable = true;
          }
        } else {
          tr.rejected = 0;
          tr.f.update(along(p), r);
        }
      } else {
        tr.f.predict(p.t_s, q);
      }
    } else if (tr.f.init) {
      tr.f.predict(p.t_s, q);
    }
    if (p.t_s > tr.first_t) tr.interval_s = next_sample_interval(tr.interval_s, p.t_s - tr.last_t);
    tr.last_t = p.t_s;
    if (on_road && tr.f.init && tr.road.value == rd) {
      if (tr.f.v < -config.wrong_direction_mps) {
        if (tr.backwards_since < 0) tr.backwards_since = p.t_s;
        if (p.t_s - tr.backwards_since >= config.wrong_direction_s) {
          tr.flip_road = tr.flip_road == rd.road ? kNoSymbol : rd.road;
          tr.backwards_since = -1;
        }
      } else {
        tr.backwards_since = -1;
      }
    }
    if (tr.flip_road != kNoSymbol && rd.road != kNoSymbol && rd.road != tr.flip_road) tr.flip_road = kNoSymbol;
    double speed = tr.f.init ? std::fabs(tr.f.v) : 0;
    const double sig[3] = {(on_road || p.crossing != kNoSymbol) ? 1.0 : 0.0, speed, p.p};

    if (tr.car < 0) {
      if (!std::isnan(p.e_m)) {
        tr.fixes.push_back({p.t_s, p.e_m, p.n_m});
        while (tr.fixes.front().t < p.t_s - config.turn_lookback_s - 1) tr.fixes.pop_front();
      }
      tr.anchor.step(p.t_s, sig);
      if (!tr.probation_done) {
        // A new track near a crossing where a car was just lost continues it (the car may come out on
        // any of the crossing's roads): decided on the observed positions, early, so the crossing's
        // events keep their times.
        if (!tr.crossing_tried && !std::isnan(p.e_m) && p.t_s - tr.first_t >= config.relink_crossing_probation_s) {
          tr.crossing_tried = true;
          try_relink_crossing(tr, p);
        }
        if (tr.car < 0) {
          // Otherwise it waits a moment so its along-road position and speed can be compared with the
          // predictions of recently lost cars on its road.
          if (p.t_s - tr.first_t < config.relink_probation_s) return;
          tr.probation_done = true;
          try_relink(tr, p);
        } else {
          tr.probation_done = true;
        }
      }
      if (tr.car < 0 && tr.anchor.verdict() == Verdict::kSatisfied) new_car(tr);
    } else {
      Car& c = cars[static_cast<std::size_t>(tr.car)];
      if (c.track != tr.id) {
        tr.car = -1;  // this track was replaced by a re-linked one; treat it as new
        tr.anchor.reset(true);
        return;
      }
      if (c.keep.step(p.t_s, sig) == Verdict::kViolated) {
        ++stats.unlinks;
        emit(kUnlinked, now, {c.id, tr.id});
        retire(tr.car);
        tr.car = -1;
        tr.anchor.reset(true);
        return;
      }
    }
    if (tr.car >= 0 && usable) update_car(tr.car, tr, p);
  }

  void new_car(Track& tr) {
    std::string base = sym.text(tr.id);
    int& n = car_names[base];
    ++n;
    Symbol id = sym.intern(n == 1 ? base : base + "#" + std::to_string(n));
    Car c{MtlMonitor(keep_f)};
    c.id = id;
    c.track = tr.id;
    c.tracks = {tr.id};
    c.last_t = now;
    int idx;
    if (!free_cars.empty()) {
      idx = free_cars.back();
      free_cars.pop_back();
      cars[static_cast<std::size_t>(idx)] = std::move(c);
    } else {
      idx = static_cast<int>(cars.size());
      cars.push_back(std::move(c));
    }
    by_symbol[id] = idx;
    tr.car = idx;
    take_fixes(cars[static_cast<std::size_t>(idx)], tr);
    ++stats.cars;
    ++live;
    emit(kAnchored, now, {id, tr.id});
  }

  // The new track `tr` continues car `idx`.
  Car& link_track(Track& tr, int idx) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    c.track = tr.id;
    c.tracks.push_back(tr.id);
    tr.car = idx;
    take_fixes(c, tr);
    ++stats.relinks;
    emit(kAnchored, now, {c.id, tr.id});
    return c;
  }

  // The track's positions from before it was linked belong to the car's history (the way into a
  // crossing it entered meanwhile, its filtered position).
  void take_fixes(Car& c, Track& tr) {
    for (const auto& fx : tr.fixes) {
      if (!c.fixes.empty() && fx.t <= c.fixes.back().t) continue;
      c.fixes.push_back(fx);
      filter_position(c, tr.id, fx.t, fx.e, fx.n);
    }
    tr.fixes.clear();
  }

  bool try_relink(Track& tr, const RoadPosition& p) {
    if (!tr.road.set || tr.road.value.road == kNoSymbol || !tr.f.init) return false;
    if (tr.f.v < -config.backwards_mps) return false;  // moving against the road it is matched to
    int best = -1;
    double best_score = 1e18;
    for (std::size_t i = 0; i < cars.size(); ++i) {
      const Car& c = cars[i];
      // A track seen while the car was still seen is another object.
      if (!c.active || !c.have_u || !(c.road == tr.road.value) || tr.first_t <= c.last_t) continue;
      double gap = p.t_s - c.last_t;
      if (gap < lost_after(c) || gap > config.relink_max_gap_s) continue;
      double gate = config.relink_gate_m + config.relink_gate_mps * gap;
      double d = std::fabs(tr.f.x - (c.u + c.v * gap));
      double dv = std::fabs(tr.f.v - c.v);
      if (d > gate || dv > config.relink_speed_gate_mps) continue;
      double score = d / gate + dv / config.relink_speed_gate_mps;
      if (score < best_score) {
        best_score = score;
        best = static_cast<int>(i);
      }
    }
    if (best < 0) return false;
    link_track(tr, best);
    return true;
  }

  // The arm of `x` closest to a point.
  static int nearest_arm(const CrossingFacts& x, double e, double n) {
    int best = -1;
    double best_d = 1e300;
    for (std::size_t a = 0; a < x.arms.size(); ++a) {
      double d = to_line(x.arms[a].line, e, n).first;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(a);
      }
    }
    return best;
  }

  // Re-link across a crossing: the car was lost in or near crossing X (inside it, leaving it with its turn
  // open, or approaching it) at most relink_crossing_max_gap_s ago, and the new track appears near X where
  // the car could be by now: the path (through the crossing's centre unless it had already left) about
  // what the car's speed covers in the gap, not backwards from its heading, and not back on the road it
  // came in on.
  bool try_relink_crossing(Track& tr, const RoadPosition& p) {
    int best = -1;
    double best_score = 1e18;
    Symbol best_x = kNoSymbol;
    int best_in = -1;
    for (std::size_t i = 0; i < cars.size(); ++i) {
      const Car& c = cars[i];
      if (!c.active || std::isnan(c.e_m) || c.fixes.size() < 2 || tr.first_t <= c.last_t) continue;
      const double gap = p.t_s - c.last_t;
      if (gap < lost_after(c) || gap > config.relink_crossing_max_gap_s) continue;
      const bool left = c.crossing.value == kNoSymbol && c.turn_crossing != kNoSymbol;
      Symbol x = c.crossing.value != kNoSymbol ? c.crossing.value : (left ? c.turn_crossing : c.near);
      const CrossingFacts* f = x != kNoSymbol ? crossing_facts(x) : nullptr;
      if (!f || f->arms.empty()) continue;
      const double b = std::hypot(p.e_m - f->e_m, p.n_m - f->n_m);
      if (b > f->radius_m + config.relink_crossing_reach_m) continue;
      const double de = p.e_m - c.e_m, dn = p.n_m - c.n_m, d = std::hypot(de, dn);
      // A car lost standing outside the area (waiting at the stop line, in a queue) is found where it
      // stood or a little on: the path is the straight one, its length about nothing.
      const bool waiting = c.stopped && c.crossing.value == kNoSymbol && !left;
      const double path = left || waiting ? d : std::hypot(c.e_m - f->e_m, c.n_m - f->n_m) + b;
      const double expect = waiting ? 0.0 : std::fabs(c.v) * gap;
      const double tol = config.relink_crossing_gate_m + config.relink_crossing_gate_fraction * expect +
                         config.relink_gate_mps * gap;
      if (std::fabs(path - expect) > tol) continue;
      // The car's heading from its positions of the last second.
      const Fix* old = nullptr;
      for (const auto& fx : c.fixes)
        if (fx.t >= c.last_t - 1.0) {
          old = &fx;
          break;
        }
      if (!old) continue;
      const double he = c.e_m - old->e, hn = c.n_m - old->n, hl = std::hypot(he, hn);
      if (!waiting && d > 5 && hl > 2 && (de * he + dn * hn) / (d * hl) < config.relink_crossing_min_cos) continue;
      int arm_in = -1;
      if (!left && !waiting) {
        arm_in = c.crossing.value != kNoSymbol ? c.entry_arm : pick_arm(c, *f, c.last_t - config.turn_lookback_s, c.last_t, true);
        if (arm_in >= 0 && b > f->radius_m && nearest_arm(*f, p.e_m, p.n_m) == arm_in) continue;
      }
      const double score = std::fabs(path - expect) / tol;
      if (score < best_score) {
        best_score = score;
        best = static_cast<int>(i);
        best_x = x;
        best_in = arm_in;
      }
    }
    if (best < 0) return false;
    // Where the car was last seen and where the new track was first seen (before linking merges them).
    const Car& lost = cars[static_cast<std::size_t>(best)];
    const Fix seen0{lost.last_t, lost.e_m, lost.n_m};
    const Fix seen1 = tr.fixes.empty() ? Fix{p.t_s, p.e_m, p.n_m} : tr.fixes.front();
    Car& c = link_track(tr, best);
    // Lost on the way in and found on the way out: the car went through X while unseen. Its entry and
    // exit are decided now (the first moment it is known to have passed) and carry the times estimated
    // from the way through the gap at constant speed (t_change); the turn is decided from the arms of
    // its positions before and after.
    const CrossingFacts& f = *crossing_facts(best_x);
    if (c.crossing.value == kNoSymbol && c.turn_crossing != best_x && p.crossing != best_x && best_in >= 0 &&
        std::hypot(p.e_m - f.e_m, p.n_m - f.n_m) > f.radius_m) {
      if (c.turn_crossing != kNoSymbol) decide_turn(c);
      c.entry = road_held_longest(c, c.last_t - config.turn_lookback_s, c.last_t);
      c.entry_arm = best_in;
      const auto [t_in, t_out] = gap_visit_times(f, seen0, seen1);
      emit(kInXS, now, {c.id, best_x}, t_in);
      emit(kInXE, now, {c.id, best_x}, t_out);
      c.turn_crossing = best_x;
      c.turn_leave_t = now;
    }
    return true;
  }

  // When a car unseen between a (outside crossing x, on the way in) and b (outside it, on the way out)
  // entered and left x: at constant speed along a -> centre -> b, the area's border at each end taken
  // from the positions' distances to it (positions inside the area count as at the border; without a
  // polygon, the distance beyond the area's radius).
  static std::pair<double, double> gap_visit_times(const CrossingFacts& x, const Fix& a, const Fix& b) {
    const double la = std::hypot(a.e - x.e_m, a.n - x.n_m), lb = std::hypot(b.e - x.e_m, b.n - x.n_m);
    const double dt = b.t - a.t, len = la + lb;
    if (dt <= 0 || len <= 0) return {b.t, b.t};
    auto to_area = [&](const Fix& f, double l) {  // without a polygon: the area's radius
      if (x.polygon.size() < 3) return std::max(0.0, l - x.radius_m);
      return in_polygon(x.polygon, f.e, f.n) ? 0.0 : std::min(l, to_border(x.polygon, f.e, f.n));
    };
    const double da = to_area(a, la), db = to_area(b, lb);
    const double t_in = a.t + dt * da / len, t_out = b.t - dt * db / len;
    return t_in <= t_out ? std::pair{t_in, t_out} : std::pair{0.5 * (t_in + t_out), 0.5 * (t_in + t_out)};
  }

  void update_car(int idx, const Track& tr, const RoadPosition& p) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    c.last_t = p.t_s;
    c.interval_s = tr.interval_s;
    Symbol in_x = p.crossing;
    if (!std::isnan(p.e_m)) {
      if (c.fixes.empty() || p.t_s > c.fixes.back().t) {  // (the sample that linked the track is in already)
        filter_position(c, tr.id, p.t_s, p.e_m, p.n_m);
        c.fixes.push_back({p.t_s, p.e_m, p.n_m});
      }
      in_x = crossing_of(c, p);
      c.e_m = p.e_m;
      c.n_m = p.n_m;
      // Keep what the entry of a crossing needs, and everything since leaving one while its turn is open.
      const double keep_from = c.turn_crossing != kNoSymbol ? std::min(c.turn_leave_t - 1, now - config.turn_lookback_s - 1)
                                                            : now - config.turn_lookback_s - 1;
      while (c.fixes.front().t < keep_from) c.fixes.pop_front();
    }
    // Road: the track's confirmed road.
    RoadDir rd = tr.road.set ? tr.road.value : RoadDir{};
    const bool raw_on_confirmed = p.road == rd.road && p.direction == rd.dir && rd.road != kNoSymbol;
    if (!(rd == c.road)) change_road(idx, rd);
    if (rd.road != kNoSymbol && tr.f.init) {
      c.u = tr.f.x;
      c.v = tr.f.v;
      c.have_u = true;
    }
    // Crossing.
    // A crossing change also needs some travel since the previous one: a car waiting at the border of
    // the area must not flicker in and out with the noise.
    bool moved = !c.have_u || !(c.road == c.crossing_road) || std::fabs(c.u - c.crossing_u) >= config.crossing_move_m;
    // After a visit undone at the border, the car does not enter again while it stands (its matched road
    // flickers between the crossing's roads, a new track has another bias): only once it drives on.
    if (c.held && !c.stopped) c.held = false;
    if (c.held) moved = false;
    // (a track at 2 Hz or slower decides on each sample: a crossing may hold only one of them)
    if (c.crossing.observe(in_x, p.t_s, config.crossing_window_s, moved, c.interval_s >= 0.4 ? 1 : 2)) {
      c.crossing_road = c.road;
      c.crossing_u = c.u;
      Symbol old = c.crossing_prev;
      Symbol cur = c.crossing.value;
      if (old != kNoSymbol) {
        emit(kInXE, now, {c.id, old});
        c.turn_crossing = old;
        c.turn_leave_t = now;
      }
      if (cur != kNoSymbol) {
        // Inside a crossing a car is on no road: its relations to other cars end (as in the ground
        // truth, where a car in a junction is on no edge) and start afresh after it.
        dissolve_all(idx);
        enter_crossing(c, cur);
      }
      c.crossing_prev = cur;
    }
    if (c.crossing.value == kNoSymbol && in_x == kNoSymbol) {
      c.road_outside = c.road;
      if (c.turn_crossing != kNoSymbol && exit_decidable(c)) decide_turn(c);
    }
    // Lane and opposite lane (only from samples on the confirmed road).
    if (raw_on_confirmed) {
      if (c.lane.observe(p.lane, config.confirm_samples, p.t_s, config.confirm_road_s)) {
        if (c.lane_prev >= 0 && c.lane_prev < 8) emit(kLaneE, now, {c.id, rd.road, lane_sym[c.lane_prev]});
        if (c.lane.value >= 0 && c.lane.value < 8) emit(kLaneS, now, {c.id, rd.road, lane_sym[c.lane.value]});
        c.lane_prev = c.lane.value;
      }
      c.offset_ema += 0.15 * (p.offset_m - c.offset_ema);
      const RoadFacts* f = facts(rd.road);
      bool two_way = f && f->lanes_forward > 0 && f->lanes_backward > 0;
      bool opp = c.opposite ? c.offset_ema < -config.opposite_lane_m + 0.5 : c.offset_ema < -config.opposite_lane_m;
      opp = opp && two_way;
      if (opp != c.opposite) {
        c.opposite = opp;
        emit(opp ? kOppS : kOppE, now, {c.id, rd.road});
      }
    }
    // Near a crossing: from the observed position; while the car stands, from the filtered one (the
    // spread of a car waiting at the edge of the distance, or a single outlier, would end it and start
    // it again).
    if (!std::isnan(c.e_m)) {
      const bool still = c.stopped && c.pe.init;
      const Symbol near = nearest_crossing(still ? c.pe.x : c.e_m, still ? c.pn.x : c.n_m, c.near);
      if (near != c.near) {
        if (c.near != kNoSymbol) emit(kNearXE, now, {c.id, c.near});
        if (near != kNoSymbol) emit(kNearXS, now, {c.id, near});
        c.near = near;
      }
    }
    // Speed states. Stopped / moving again from the speed over the window of observed positions, each
    // change stamped (t_change) at the middle of the window; a car without observed positions (matched
    // input without lat/lon) from its filtered along-road speed. The state is the car's: it holds through
    // tracker losses and re-links (a new track decides again once its window is long enough).
    // The speed of the line through the positions of the last stop_window_s: single positions scatter by
    // the geolocation's spread, and a filter tuned to follow braking and accelerating cars lets a standing
    // car's speed swing across the stopped / moving thresholds; the line through a few seconds does not.
    const auto [win_v, win_span] = c.stop_fit.speed(config.stop_min_span_s);
    if (win_span > 0 || (c.stop_fit.pts.empty() && c.have_u)) {
      const double speed = win_span > 0 ? win_v : std::fabs(c.v);
      const bool st = c.stopped ? speed < config.moving_mps : speed < config.stopped_mps;
      if (st != c.stopped) {
        c.stopped = st;
        emit(st ? kStopS : kStopE, now, {c.id}, now - 0.5 * win_span);
        if (st) stopped_at_the_border(c);
      }
    }
    if (c.have_u) {
      // Over the limit: from the mean speed over the last limit_window_s (the filtered speed from noisy
      // positions crosses the threshold back and forth and would cut one episode into several), each
      // change stamped (t_change) at the middle of the window, where that mean speed is the speed.
      if (c.u_track != c.track) {
        c.u_hist.clear();
        c.u_track = c.track;
      }
      c.u_hist.push_back({now, c.u});
      while (c.u_hist.size() > 2 && c.u_hist[1].first <= now - config.limit_window_s) c.u_hist.pop_front();
      const double span = now - c.u_hist.front().first;
      const RoadFacts* f = c.road.road != kNoSymbol ? facts(c.road.road) : nullptr;
      bool over = c.over_limit;
      // With observed positions, the speed of the line through those of the window since the car left the
      // crossing of its last turn (a line through a turn is shorter than the way): it does not restart
      // where the matched road changes (the car's speed does not), so a car that comes onto a road above
      // its limit is over it from the moment it is on it.
      c.limit_fit.drop_before(c.limit_from);  // (a turn decided since the last position)
      const auto [pos_v, pos_span] = c.limit_fit.speed(0.5 * config.limit_window_s);
      const double w_span = pos_span > 0 ? pos_span : span;
      if (f && (pos_span > 0 || span >= 0.5 * config.limit_window_s)) {
        const double mean_v = pos_span > 0 ? pos_v : std::fabs(c.u - c.u_hist.front().second) / span;
        const double lim = f->speed_limit_mps + config.over_limit_mps;
        over = c.over_limit ? mean_v > lim - 1.0 : mean_v > lim;
      }
      if (over != c.over_limit) {
        c.over_limit = over;
        // Stamped at the middle of the window, where its mean speed is the speed; in a window not yet full
        // because the car or its track just appeared, at its start: the car was that fast since it was
        // seen (after a turn it accelerates: the middle).
        const bool since_seen = pos_span == 0 || c.limit_from <= std::max(c.fit_track_t, now - config.limit_window_s);
        const double t_est = w_span < 0.9 * config.limit_window_s && since_seen ? now - w_span : now - 0.5 * w_span;
        emit(over ? kLimS : kLimE, now, {c.id, c.road.road != kNoSymbol ? c.road.road : c.limit_road},
             std::max(t_est, c.road_since));
      }
      if (over) c.limit_road = c.road.road;
    }
    if (c.road.road != kNoSymbol && c.have_u) relate(idx);
  }

  // The observed position filtered per axis (constant velocity): the single samples scatter by the
  // geolocation's spread, which is as large as a small junction's area.
  void filter_position(Car& c, Symbol track, double t_s, double e, double n) {
    const double r = config.fix_sigma_m * config.fix_sigma_m, q = config.fix_accel_mps2 * config.fix_accel_mps2;
    if (c.pos_track != track || !c.pe.init || t_s - c.pe.t > std::max(1.0, 2.5 * c.interval_s)) {
      c.pe.reset(t_s, e, 0, r);
      c.pn.reset(t_s, n, 0, r);
      c.pos_track = track;
      c.pos_rejected = 0;
      keep_fix(c, track, t_s, e, n);
      return;
    }
    c.pe.predict(t_s, q);
    c.pn.predict(t_s, q);
    const double gate = std::max(config.outlier_gate_m, 3 * std::sqrt(c.pe.p00 + c.pn.p00 + 2 * r));
    if (std::hypot(c.pe.innovation(e), c.pn.innovation(n)) > gate && ++c.pos_rejected < 4) return;
    c.pos_rejected = 0;
    c.pe.update(e, r);
    c.pn.update(n, r);
    keep_fix(c, track, t_s, e, n);
  }

  // The positions the stopped and over-limit states are decided from.
  void keep_fix(Car& c, Symbol track, double t_s, double e, double n) {
    if (c.fit_track != track) {
      c.stop_fit.clear();
      c.limit_fit.clear();
      c.fit_track = track;
      c.fit_track_t = t_s;
    }
    c.stop_fit.add(t_s, e, n);
    c.stop_fit.drop_before(t_s - config.stop_window_s);
    c.limit_fit.add(t_s, e, n);
    c.limit_fit.drop_before(std::max(t_s - config.limit_window_s, c.limit_from));
  }

  // A car silent this long may be re-linked: lost_after_s, or more than one of its track's sample
  // intervals (a 1 Hz car is not lost between two samples).
  double lost_after(const Car& c) const { return std::max(config.lost_after_s, 1.5 * c.interval_s); }

  // The crossing whose area holds the car's filtered position; a car inside stays inside until it is
  // crossing_exit_m beyond the border. Crossings without a polygon: the input's own flag.
  Symbol crossing_of(const Car& c, const RoadPosition& p) const {
    auto it = grid.find(grid_key(cell(c.pe.x), cell(c.pn.x)));
    if (it == grid.end()) return p.crossing;
    for (std::size_t i : it->second) {
      const auto& x = ctx.crossings[i];
      if (x.polygon.size() < 3) {
        if (p.crossing == x.id) return x.id;
        continue;
      }
      const bool inside = in_polygon(x.polygon, c.pe.x, c.pn.x);
      if (c.crossing.value == x.id) {
        if (inside || to_border(x.polygon, c.pe.x, c.pn.x) <= config.crossing_exit_m) return x.id;
      } else if (inside && to_border(x.polygon, c.pe.x, c.pn.x) >=
                               (std::hypot(c.pe.v, c.pn.v) < config.crossing_slow_mps ? config.crossing_enter_slow_m
                                                                                      : config.crossing_enter_m)) {
        return x.id;
      }
    }
    return kNoSymbol;
  }

  const RoadFacts* facts(Symbol road) const {
    auto it = ctx.roads.find(road);
    return it == ctx.roads.end() ? nullptr : &it->second;
  }

  Symbol nearest_crossing(double e, double n, Symbol current) const {
    auto it = grid.find(grid_key(cell(e), cell(n)));
    if (it == grid.end()) return kNoSymbol;
    Symbol best = kNoSymbol;
    double best_d = 1e18;
    for (std::size_t i : it->second) {
      const auto& x = ctx.crossings[i];
      double d = std::hypot(e - x.e_m, n - x.n_m) - x.radius_m;
      double limit = config.near_crossing_m + (x.id == current ? 5.0 : 0.0);
      if (d <= limit && d < best_d) {
        best_d = d;
        best = x.id;
      }
    }
    return best;
  }

  const CrossingFacts* crossing_facts(Symbol x) const {
    auto it = crossing_index.find(x);
    return it == crossing_index.end() ? nullptr : &ctx.crossings[it->second];
  }

  void enter_crossing(Car& c, Symbol x) {
    if (c.turn_crossing != kNoSymbol) decide_turn(c);
    // Near and inside the area the matched road is unreliable (all roads meet). The way in is the arm of
    // the crossing the car's own positions of the last seconds lie along and move in on; without arms,
    // the road the car was matched to longest a moment before it entered.
    c.entry = road_held_longest(c, now - config.turn_lookback_s, now);
    const CrossingFacts* f = crossing_facts(x);
    c.entry_arm = f ? pick_arm(c, *f, now - config.turn_lookback_s, now, true) : -1;
    c.entry_e = c.pe.init ? c.pe.x : kNaN;
    c.entry_n = c.pn.init ? c.pn.x : kNaN;
    emit(kInXS, now, {c.id, x});
  }

  // A car that stops within crossing_move_m of where it entered an area has not gone through: braking to
  // the stop line, its biased position reached into the area. Its visit ends now (without a turn) and it
  // enters again when it drives on.
  void stopped_at_the_border(Car& c) {
    const Symbol x = c.crossing.value;
    if (x == kNoSymbol || std::isnan(c.entry_e) || !c.pe.init) return;
    if (std::hypot(c.pe.x - c.entry_e, c.pn.x - c.entry_n) >= config.crossing_move_m) return;
    emit(kInXE, now, {c.id, x});
    c.crossing.value = kNoSymbol;
    c.crossing.votes.clear();
    c.crossing_prev = kNoSymbol;
    c.crossing_road = c.road;
    c.crossing_u = c.u;
    c.entry_e = c.entry_n = kNaN;
    c.held = true;
  }

  // The turn after leaving a crossing is decided once the car is clear of it (turn_exit_m beyond its
  // area, at least turn_exit_min_s after leaving), or turn_decide_s after leaving, or when it enters the
  // next crossing or is lost.
  bool exit_decidable(const Car& c) const {
    const double since = now - c.turn_leave_t;
    if (since >= config.turn_decide_s) return true;
    const CrossingFacts* f = crossing_facts(c.turn_crossing);
    if (!f || f->arms.empty() || c.entry_arm < 0 || std::isnan(c.e_m) || since < config.turn_exit_min_s) return false;
    return std::hypot(c.e_m - f->e_m, c.n_m - f->n_m) >= f->radius_m + config.turn_exit_m;
  }

  // The arm of crossing `x` that the car's observed positions in [t0, t1] lie along (mean squared
  // distance, each point's capped), moving in (entering) or out (leaving) along it. Points close to the
  // centre, where all arms meet, and far from the crossing are not used; -1 when fewer than 2 remain.
  // `along`, when given, receives the arm the positions lie closest to regardless of the motion, and
  // the motion along it (positive outwards).
  int pick_arm(const Car& c, const CrossingFacts& x, double t0, double t1, bool entering,
               std::pair<int, double>* along = nullptr) const {
    if (x.arms.empty()) return -1;
    const double inner = std::max(0.6 * x.radius_m, 3.0), outer = x.radius_m + 50;
    int best = -1;
    double best_cost = 1e300, best_raw = 1e300;
    for (std::size_t a = 0; a < x.arms.size(); ++a) {
      double cost = 0, first_s = 0, last_s = 0;
      int n = 0;
      for (const auto& fx : c.fixes) {
        if (fx.t < t0 || fx.t > t1) continue;
        const double r = std::hypot(fx.e - x.e_m, fx.n - x.n_m);
        if (r < inner || r > outer) continue;
        auto [d, s] = to_line(x.arms[a].line, fx.e, fx.n);
        d = std::min(d, config.arm_cap_m);
        cost += d * d;
        if (n++ == 0) first_s = s;
        last_s = s;
      }
      if (n < 2) return -1;
      cost /= n;
      const double outward = last_s - first_s;
      if (along && cost < best_raw) {
        best_raw = cost;
        *along = {static_cast<int>(a), outward};
      }
      if (entering ? outward > config.arm_motion_m : outward < -config.arm_motion_m) cost += 4 * config.arm_cap_m * config.arm_cap_m;
      if (cost < best_cost) {
        best_cost = cost;
        best = static_cast<int>(a);
      }
    }
    return best;
  }

  // Turn class of a way through a crossing: the topology's (GIS Connection) when it has one, else from
  // the angle between the arms (as the GIS classifies: within 30 degrees straight, beyond 150 u-turn).
  Symbol classify(const CrossingArm& in, const CrossingArm& out, bool same_arm) const {
    const TravelDirection out_dir = reversed(out.inbound);
    if (same_arm) return s_uturn;
    if (in.road == out.road) return in.inbound == out_dir ? s_straight : s_uturn;
    auto it = ctx.turns.find(RoadContext::turn_key(in.road, in.inbound, out.road, out_dir));
    if (it != ctx.turns.end()) return it->second;
    auto [ie, in_] = arm_heading(in);
    auto [oe, on] = arm_heading(out);
    // Travel heading in is -in, out is +out; the angle is positive to the right (clockwise).
    const double deg = -std::atan2(-ie * on + in_ * oe, -ie * oe - in_ * on) * 180 / 3.14159265358979323846;
    if (std::fabs(deg) <= 30) return s_straight;
    if (deg > 30 && deg <= 150) return s_right;
    if (deg < -30 && deg >= -150) return s_left;
    return s_uturn;
  }

  void decide_turn(Car& c) {
    Symbol x = c.turn_crossing;
    c.turn_crossing = kNoSymbol;
    Symbol dir = kNoSymbol;
    const CrossingFacts* f = crossing_facts(x);
    std::pair<int, double> along{-1, 0};
    const int exit_arm =
        f && c.entry_arm >= 0 ? pick_arm(c, *f, c.turn_leave_t - config.turn_exit_back_s, now, false, &along) : -1;
    if (exit_arm >= 0 && along.first == c.entry_arm && along.second < config.arm_motion_m) {
      // Still on the arm it came in on and not driving away along it: a car at the border of the area
      // (creeping to the stop line), which did not go through; no u-turn, no turn.
      ++turn_unknown;
      return;
    }
    if (exit_arm >= 0) {
      dir = classify(f->arms[static_cast<std::size_t>(c.entry_arm)], f->arms[static_cast<std::size_t>(exit_arm)],
                     exit_arm == c.entry_arm);
    } else {
      // The road after the crossing: the one held longest since shortly after leaving it.
      const RoadDir exit = road_held_longest(c, std::min(now, c.turn_leave_t + config.turn_exit_skip_s), now);
      if (c.entry.road == kNoSymbol || exit.road == kNoSymbol) return;
      if (c.entry.road == exit.road) {
        dir = c.entry.dir == exit.dir ? s_straight : s_uturn;
      } else {
        auto it = ctx.turns.find(RoadContext::turn_key(c.entry.road, c.entry.dir, exit.road, exit.dir));
        if (it != ctx.turns.end()) dir = it->second;
      }
    }
    if (dir == kNoSymbol) {
      ++turn_unknown;
      return;
    }
    if (dir != s_straight) c.limit_from = c.turn_leave_t;  // (see the over-limit speed)
    emit(kTurned, now, {c.id, x, dir});
  }

  // The road held longest in [t0, t1] (from the change history); brief mis-matches near a crossing lose.
  RoadDir road_held_longest(const Car& c, double t0, double t1) const {
    std::vector<std::pair<RoadDir, double>> held;
    for (std::size_t i = 0; i < c.road_hist.size(); ++i) {
      double a = std::max(t0, c.road_hist[i].first);
      double b = std::min(t1, i + 1 < c.road_hist.size() ? c.road_hist[i + 1].first : t1);
      if (b <= a || c.road_hist[i].second.road == kNoSymbol) continue;
      auto it = std::find_if(held.begin(), held.end(), [&](auto& h) { return h.first == c.road_hist[i].second; });
      if (it == held.end()) held.push_back({c.road_hist[i].second, b - a});
      else it->second += b - a;
    }
    RoadDir best = c.road_outside;
    double best_s = -1;
    for (auto& [r, d] : held)
      if (d > best_s) {
        best_s = d;
        best = r;
      }
    return best;
  }

  static RoadDir road_at(const Car& c, double t) {
    RoadDir r = c.road_outside;
    for (auto it = c.road_hist.rbegin(); it != c.road_hist.rend(); ++it) {
      if (it->first <= t) return it->second.road != kNoSymbol ? it->second : r;
      if (it->second.road != kNoSymbol) r = it->second;
    }
    return r;
  }

  void change_road(int idx, RoadDir rd) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    c.road_hist.push_back({now, rd});
    if (c.road_hist.size() > 8) c.road_hist.pop_front();
    if (c.road.road != kNoSymbol) {
      dissolve_all(idx);
      auto& g = groups[c.road.key()];
      g.erase(std::remove(g.begin(), g.end(), idx), g.end());
      if (c.lane_prev >= 0 && c.lane_prev < 8) emit(kLaneE, now, {c.id, c.road.road, lane_sym[c.lane_prev]});
      c.lane_prev = -1;
      c.lane = {};
      if (c.opposite) {
        c.opposite = false;
        emit(kOppE, now, {c.id, c.road.road});
      }
      if (c.over_limit) {
        c.over_limit = false;
        emit(kLimE, now, {c.id, c.road.road});
      }
      emit(kOnRoadE, now, {c.id, c.road.road, dir_sym(c.road.dir)});
    }
    c.road = rd;
    c.road_since = now;
    c.have_u = false;
    c.u_hist.clear();
    c.offset_ema = 0;
    if (rd.road != kNoSymbol) {
      groups[rd.key()].push_back(idx);
      emit(kOnRoadS, now, {c.id, rd.road, dir_sym(rd.dir)});
    }
  }

  static std::uint64_t pair_key(int a, int b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
  }

  void rel_events(int low, int high, int rel, bool start, Symbol road, double t_change = kNaN) {
    static constexpr int kStart[3] = {kBehindS, kBesideS, kFrontS};
    static constexpr int kEnd[3] = {kBehindE, kBesideE, kFrontE};
    const Symbol a = cars[static_cast<std::size_t>(low)].id, b = cars[static_cast<std::size_t>(high)].id;
    const int* k = start ? kStart : kEnd;
    emit(k[rel + 1], now, {a, b, road}, t_change);
    emit(k[-rel + 1], now, {b, a, road}, t_change);
  }

  // Steps the relation to `target` through beside; each change is stamped (t_change) with the estimated
  // time its border was crossed, never before the previous change.
  void set_rel(int low, int high, Pair& pr, int target) {
    while (pr.rel != target) {
      const int next = pr.rel + (target > pr.rel ? 1 : -1);
      double t = next > pr.rel ? (pr.rel < 0 ? pr.lo.rose(now) : pr.hi.rose(now))
                               : (pr.rel > 0 ? pr.hi.fell(now) : pr.lo.fell(now));
      t = std::max(t, pr.changed);
      pr.changed = t;
      rel_events(low, high, pr.rel, false, pr.road, t);
      pr.rel = next;
      rel_events(low, high, pr.rel, true, pr.road, t);
    }
  }

  void relate(int idx) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    const double B = config.beside_m, H = config.hysteresis_m;
    if (c.v < -config.backwards_mps) return;  // moving against its matched direction: a wrong match
    if (c.crossing.value != kNoSymbol) return;
    for (int o : groups[c.road.key()]) {
      if (o == idx) continue;
      const Car& oc = cars[static_cast<std::size_t>(o)];
      if (!oc.have_u || oc.v < -config.backwards_mps || oc.crossing.value != kNoSymbol) continue;
      double dt = now - oc.last_t;
      if (dt > 1.0) continue;
      double uo = oc.u + oc.v * dt;
      int low = std::min(idx, o), high = std::max(idx, o);
      double d = idx == low ? c.u - uo : uo - c.u;  // low relative to high, + = in front
      auto key = pair_key(low, high);
      auto it = pairs.find(key);
      if (it == pairs.end()) {
        if (std::fabs(d) > config.pair_range_m) continue;
        Pair pr;
        pr.road = c.road.road;
        pr.rel = d < -B ? -1 : (d > B ? 1 : 0);
        pr.lo.observe(now, d, -B, H);
        pr.hi.observe(now, d, B, H);
        pairs.emplace(key, pr);
        rel_events(low, high, pr.rel, true, pr.road);
        continue;
      }
      Pair& pr = it->second;
      pr.lo.observe(now, d, -B, H);
      pr.hi.observe(now, d, B, H);
      if (std::fabs(d) > config.pair_range_m + 10) {
        rel_events(low, high, pr.rel, false, pr.road);
        pairs.erase(it);
        continue;
      }
      int target = pr.rel;
      if (pr.rel == -1) {
        if (d > B + H) target = 1;
        else if (d > -(B - H)) target = 0;
      } else if (pr.rel == 0) {
        if (d < -(B + H)) target = -1;
        else if (d > B + H) target = 1;
      } else {
        if (d < -(B + H)) target = -1;
        else if (d < B - H) target = 0;
      }
      set_rel(low, high, pr, target);
    }
    // Oncoming cars on roads with one lane per direction.
    const RoadFacts* f = facts(c.road.road);
    if (!f || f->lanes_forward != 1 || f->lanes_backward != 1) return;
    RoadDir opp{c.road.road, c.road.dir == TravelDirection::kForward ? TravelDirection::kBackward : TravelDirection::kForward};
    auto g = groups.find(opp.key());
    if (g == groups.end()) return;
    double sc = c.road.dir == TravelDirection::kForward ? c.u : -c.u;
    for (int o : g->second) {
      const Car& oc = cars[static_cast<std::size_t>(o)];
      if (!oc.have_u || now - oc.last_t > 1.0) continue;
      double so = oc.road.dir == TravelDirection::kForward ? oc.u + oc.v * (now - oc.last_t) : -(oc.u + oc.v * (now - oc.last_t));
      double gap = c.road.dir == TravelDirection::kForward ? so - sc : sc - so;  // > 0: approaching
      auto key = pair_key(idx, o);
      bool was = oncoming.count(key) > 0;
      bool near = gap > 0 && gap < config.oncoming_near_m + (was ? 20 : 0);
      if (near == was) continue;
      if (near) oncoming.insert(key);
      else oncoming.erase(key);
      emit(near ? kOncS : kOncE, now, {c.id, oc.id, c.road.road});
      emit(near ? kOncS : kOncE, now, {oc.id, c.id, c.road.road});
    }
  }

  void dissolve_all(int idx) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    if (c.road.road == kNoSymbol) return;
    auto& g = groups[c.road.key()];
    for (int o : g) {
      if (o == idx) continue;
      auto it = pairs.find(pair_key(idx, o));
      if (it == pairs.end()) continue;
      rel_events(std::min(idx, o), std::max(idx, o), it->second.rel, false, it->second.road);
      pairs.erase(it);
    }
    RoadDir opp{c.road.road, c.road.dir == TravelDirection::kForward ? TravelDirection::kBackward : TravelDirection::kForward};
    auto og = groups.find(opp.key());
    if (og != groups.end()) {
      for (int o : og->second) {
        if (oncoming.erase(pair_key(idx, o))) {
          emit(kOncE, now, {c.id, cars[static_cast<std::size_t>(o)].id, c.road.road});
          emit(kOncE, now, {cars[static_cast<std::size_t>(o)].id, c.id, c.road.road});
        }
      }
    }
  }

  void retire(int idx) {
    Car& c = cars[static_cast<std::size_t>(idx)];
    if (!c.active) return;
    if (c.turn_crossing != kNoSymbol) decide_turn(c);
    if (c.crossing_prev != kNoSymbol) emit(kInXE, now, {c.id, c.crossing_prev});
    if (c.near != kNoSymbol) emit(kNearXE, now, {c.id, c.near});
    if (c.stopped) emit(kStopE, now, {c.id});
    change_road(idx, RoadDir{});
    c.active = false;
    c.retired_t = now;
    --live;
    retired.push_back(idx);
  }

  // A car lost inside a crossing has left it by the time it could be re-linked: its visit ends now
  // (within crossing_lost_s + 0.25 s of its last position) rather than when it is given up, and its
  // turn is decided as usual (from a re-linked track's positions, or when it is given up).
  void close_lost_visits() {
    for (auto& c : cars) {
      if (!c.active || c.crossing.value == kNoSymbol || now - c.last_t < std::max(config.crossing_lost_s, 2.5 * c.interval_s))
        continue;
      emit(kInXE, now, {c.id, c.crossing.value});
      c.turn_crossing = c.crossing.value;
      c.turn_leave_t = c.last_t;
      c.crossing.value = kNoSymbol;
      c.crossing.votes.clear();
      c.crossing_prev = kNoSymbol;
    }
  }

  void sweep() {
    for (std::size_t i = 0; i < cars.size(); ++i) {
      Car& c = cars[i];
      if (c.active && now - c.last_t > config.relink_max_gap_s) retire(static_cast<int>(i));
    }
    for (auto it = tracks.begin(); it != tracks.end();) {
      bool linked = it->second.car >= 0 && cars[static_cast<std::size_t>(it->second.car)].active &&
                    cars[static_cast<std::size_t>(it->second.car)].track == it->first;
      if (!linked && now - it->second.last_t > config.relink_max_gap_s + 5) it = tracks.erase(it);
      else ++it;
    }
    // Forget retired cars after a while (their recognitions are reported long before).
    while (!retired.empty() && now - cars[static_cast<std::size_t>(retired.front())].retired_t > 300) {
      int idx = retired.front();
      retired.pop_front();
      Car& c = cars[static_cast<std::size_t>(idx)];
      if (c.active) continue;
      forgotten_tracks[c.id] = c.tracks;
      if (forgotten_tracks.size() > 100000) forgotten_tracks.clear();
      by_symbol.erase(c.id);
      c.tracks.clear();
      c.tracks.shrink_to_fit();
      free_cars.push_back(idx);
    }
  }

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

TrafficPipeline::TrafficPipeline(const RoadContext& context, SymbolTable& symbols, const ChronicleSet& chronicles,
                                 TrafficConfig config)
    : impl_(std::make_unique<Impl>(context, symbols, chronicles, std::move(config))) {}
TrafficPipeline::~TrafficPipeline() = default;

void TrafficPipeline::push(const RoadPosition& p, std::vector<Event>& out) {
  impl_->out = &out;
  impl_->push(p);
}

void TrafficPipeline::finish(std::vector<Event>& out) {
  impl_->out = &out;
  impl_->buffer.flush();
  for (std::size_t i = 0; i < impl_->cars.size(); ++i)
    if (impl_->cars[i].active) impl_->retire(static_cast<int>(i));
  impl_->engine.finish(out);
}

void TrafficPipeline::on_primitive(std::function<void(const Event&)> f) { impl_->prim_cb = std::move(f); }
void TrafficPipeline::on_late(std::function<void(const RoadPosition&)> f) { impl_->late_cb = std::move(f); }

const std::vector<Symbol>& TrafficPipeline::tracks_of(Symbol car) const {
  static const std::vector<Symbol> none;
  auto it = impl_->by_symbol.find(car);
  if (it != impl_->by_symbol.end()) return impl_->cars[static_cast<std::size_t>(it->second)].tracks;
  auto f = impl_->forgotten_tracks.find(car);
  return f == impl_->forgotten_tracks.end() ? none : f->second;
}

const TrafficStats& TrafficPipeline::stats() const {
  impl_->stats.late = impl_->buffer.stats().late;
  return impl_->stats;
}
const EngineStats& TrafficPipeline::engine_stats() const { return impl_->engine.stats(); }
std::size_t TrafficPipeline::live_cars() const { return impl_->live; }

}  // namespace kestrel::reasoning
