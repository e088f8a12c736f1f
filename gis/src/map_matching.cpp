// Online HMM map matching (Newson & Krumm 2009) with fixed-lag Viterbi decoding.
//  - columns: one per fix, or one per group of fixes less than aggregate_s apart (their mean), so a
//    tracker's 10-25 Hz fixes are matched at about 2 Hz with less noise, each fix still reported;
//  - states: road directions near the column's position (RoadNetwork::edges_within), at most
//    max_candidates, each at its closest along-road position; positions are corrected by the
//    track's bias estimate (update_bias);
//  - emission: Gaussian (sigma_m) of the lateral distance from the observation to the carriageway
//    of the state's direction (its lanes' span), plus any distance beyond the road's ends, plus a
//    heading term against the direction of motion;
//  - transition: exponential (beta_m) of |route distance - expected distance|; routes are along the
//    same road piece (small backward jitter allowed, turning round where the vehicle is) or over
//    the junction graph (RouteCache); routes needing more than max_speed_mps (plus the fixes'
//    noise) are impossible; turns and U-turns pay a cost;
//  - decoding: per track, a column stays undecided until `lag` newer fixes spanning lag_s exist;
//    it is then decided by backtracking from the newest best state, and states not descending from
//    the decision are pruned so later decisions stay consistent with it; the decision is placed
//    along the decided path by a local fit over time (smooth).
#include "kestrel/gis/map_matching.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <cstdlib>
#include <optional>
#include <unordered_map>

#include "route_cache.hpp"

namespace kestrel::gis {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr double kEmissionCutoff = 10;  // log-likelihood below the best candidate's: dropped

// 64 bytes: a track keeps lag x max_candidates of them, and many tracks are live at once.
struct State {
  std::uint32_t road;
  std::uint32_t edge;
  int back;  // index in the previous column, -1 at a chain start
  Direction dir;
  double s_m;
  double offset_m;
  double log_emission;
  double score;
  float hx, hy;  // unit vector of the road heading at s_m in dir (east, north)
  float link_m;  // route distance from `back`; NaN: none
};

// A decided chain state, kept for the along-path smoothing of later decisions.
struct Decided {
  double t_s;
  State st;
};

struct Column {
  double t_s = 0;
  Enu p;    // the fix corrected by the track's bias estimate at the time it came
  Enu raw;  // the fix as observed
  float mx = 0, my = 0;  // unit direction of motion over the last seconds; 0 when not yet known
  // The fixes this column stands for (time, observed position), when it is the mean of several
  // (MatcherConfig::aggregate_s); empty: the column is one fix, at t_s and raw.
  std::vector<std::pair<double, Enu>> members;
  std::vector<State> states;
  bool outlier = false;  // not linked into the chain: decided on its own emission
  int back_cols = 1;     // distance (in columns) to the chain column its states' `back` refers to
};

// Bias evidence (east, north) from the lateral residuals of decided fixes: information matrix
// A = sum n n^T and vector y = sum n * residual (n: right normal of the road), with forgetting, and the
// regularised least-squares estimate (A + lambda I) b = y + lambda b0 for a prior centred on b0.
struct BiasEvidence {
  double a_ee = 0, a_en = 0, a_nn = 0, y_e = 0, y_n = 0;
  double t = 0;        // time of the last update
  double e = 0, n = 0;  // the estimate
  void add(double t_s, double ne, double nn, double residual, double memory_s) {
    if (memory_s > 0 && t < t_s) {
      const double f = std::exp(-(t_s - t) / memory_s);
      a_ee *= f; a_en *= f; a_nn *= f; y_e *= f; y_n *= f;
    }
    if (t < t_s) t = t_s;
    a_ee += ne * ne; a_en += ne * nn; a_nn += nn * nn;
    y_e += ne * residual; y_n += nn * residual;
  }
  void solve(double lambda, double e0, double n0) {
    const double a = a_ee + lambda, b = a_en, d = a_nn + lambda;
    const double ye = y_e + lambda * e0, yn = y_n + lambda * n0;
    const double det = a * d - b * b;
    e = (d * ye - b * yn) / det;
    n = (a * yn - b * ye) / det;
  }
};

struct Track {
  std::deque<Column> columns;  // undecided, oldest first; columns.front() may be a chain start
  double last_t = 0;
  bool has_last = false;
  std::uint64_t order = 0;  // for flush ordering
  int outliers_in_row = 0;
  std::deque<std::pair<double, Enu>> recent;  // last valid positions, for the speed estimate
  std::vector<std::pair<double, Enu>> buffer;  // valid fixes not yet a column (aggregate_s)
  std::size_t fixes = 0;                       // fixes in `columns`
  std::deque<std::pair<double, Enu>> trail;   // valid positions at least 0.5 s apart over the last
                                              // 5 s, for the direction of motion at any fix rate
  std::deque<Decided> history;  // decided chain states, oldest first (along-path smoothing)
  BiasEvidence bias;  // the track's own bias estimate
};

}  // namespace

struct OnlineMatcher::Impl {
  const RoadNetwork& net;
  MatcherConfig cfg;
  RouteCache routes;
  std::unordered_map<std::string, Track> tracks;
  std::vector<RoadHit> hits;
  std::vector<Column> spare;  // recycled columns
  std::vector<std::pair<int, int>> chain_;        // scratch: (column, state) of a backtrack, newest first
  std::vector<std::pair<double, double>> pts;     // scratch: (t - t0, path coordinate) for smoothing
  std::size_t pending = 0;   // fixes in columns not yet decided
  std::size_t buffered = 0;  // fixes waiting to become a column
  std::uint64_t next_order = 0;
  BiasEvidence sensor;  // every track's bias evidence (shared_bias): the sensor's own bias

  Impl(const RoadNetwork& n, MatcherConfig c) : net(n), cfg(c), routes(n) {
    cfg.max_candidates = std::max(1, cfg.max_candidates);
    cfg.lag = std::max(0, cfg.lag);
    if (!(cfg.sigma_m > 0)) cfg.sigma_m = 5;
    if (!(cfg.beta_m > 0)) cfg.beta_m = 10;
    if (!(cfg.bias_prior_m > 0) || !std::isfinite(cfg.bias_prior_m)) cfg.bias_estimation = false;
    if (!(cfg.bias_memory_s > 0)) cfg.bias_memory_s = 0;  // never fades
    if (!(cfg.lag_s >= 0)) cfg.lag_s = 0;
    if (!(cfg.aggregate_s > 0) || !std::isfinite(cfg.aggregate_s)) cfg.aggregate_s = 0;
  }

  Column take_column() {
    if (spare.empty()) return Column{};
    Column c = std::move(spare.back());
    spare.pop_back();
    c.states.clear();
    c.outlier = false;
    c.back_cols = 1;
    c.mx = c.my = 0;
    c.members.clear();
    return c;
  }

  double emission(const RoadHit& h) const {
    const Road& r = net.roads()[h.road];
    const double lw = r.lane_width_m();
    const double hi = r.width_m / 2, lo = hi - r.lanes(h.direction) * lw;
    double lateral = 0;
    if (h.offset_m > hi) lateral = h.offset_m - hi;
    else if (h.offset_m < lo) lateral = lo - h.offset_m;
    const double along2 = std::max(0.0, h.distance_m * h.distance_m - h.offset_m * h.offset_m);
    const double res2 = lateral * lateral + along2;
    return -0.5 * res2 / (cfg.sigma_m * cfg.sigma_m);
  }

  void candidates(const Enu& p, std::vector<State>& out) {
    net.edges_within(p, cfg.search_radius_m, hits);
    const size_t n = std::min(hits.size(), static_cast<size_t>(cfg.max_candidates));
    for (size_t i = 0; i < n; ++i) {
      const RoadHit& h = hits[i];
      const double hr = h.heading_deg * (M_PI / 180);
      out.push_back(State{h.road, h.edge, -1, h.direction, h.s_m, h.offset_m, emission(h), kNegInf,
                          static_cast<float>(std::sin(hr)), static_cast<float>(std::cos(hr)), kNaNf});
    }
    // a candidate e^-kEmissionCutoff as likely as the best one never wins; dropping it saves its
    // transitions
    double best = kNegInf;
    for (const auto& st : out) best = std::max(best, st.log_emission);
    std::erase_if(out, [&](const State& st) { return st.log_emission < best - kEmissionCutoff; });
  }

  // Signed route distance from state a to state b along the network (negative: b lies a little
  // behind a, within the backward tolerance), or nullopt when there is none within bound_m.
  std::optional<double> route(const State& a, const State& b, double bound_m) {
    const auto edges = net.edges();
    const bool fa = a.dir == Direction::forward;
    if (a.edge == b.edge) {
      if (a.dir != b.dir) return std::abs(b.s_m - a.s_m);  // turning round where it is (charged in step)
      const double progress = fa ? b.s_m - a.s_m : a.s_m - b.s_m;
      if (progress >= -cfg.backward_tolerance_m) return progress;
    }
    const Edge& ea = edges[a.edge];
    const Edge& eb = edges[b.edge];
    const double rem_a = fa ? ea.s_end_m - a.s_m : a.s_m - ea.s_begin_m;
    const std::uint32_t exit_a = fa ? ea.to_node : ea.from_node;
    const bool fb = b.dir == Direction::forward;
    const std::uint32_t entry_b = fb ? eb.from_node : eb.to_node;
    const double prog_b = fb ? b.s_m - eb.s_begin_m : eb.s_end_m - b.s_m;
    double best = 0;
    bool have = false;
    const double budget = bound_m - rem_a - prog_b;
    if (budget >= 0) {
      const double mid = routes.distance(exit_a, entry_b, budget);
      if (mid >= 0) { best = rem_a + mid + prog_b; have = true; }
    }
    if (!have) return std::nullopt;
    return best;
  }

  // Forward step: scores of `cur` from `prev`. Returns false when no state is reachable.
  bool step(const Column& prev, Column& cur, double d_ref) {
    const double dt = cur.t_s - prev.t_s;
    const double d_gc = d_ref >= 0 ? d_ref : std::hypot(cur.p.e_m - prev.p.e_m, cur.p.n_m - prev.p.n_m);
    // the speed bound allows for the fixes' own noise: at 10-25 Hz a vehicle moves 1 m between fixes
    // while the fixes jitter by several, and a bound of max_speed * dt alone cuts the chain at every step
    const double bound = std::min(cfg.max_route_factor * d_gc + 2 * cfg.search_radius_m,
                                  cfg.max_speed_mps * dt + 3 * cfg.sigma_m);
    bool any = false;
    for (auto& b : cur.states) {
      b.score = kNegInf;
      b.back = -1;
      b.link_m = kNaNf;
    }
    for (size_t i = 0; i < prev.states.size(); ++i) {
      const State& a = prev.states[i];
      if (a.score == kNegInf) continue;
      for (auto& b : cur.states) {
        const auto r = route(a, b, bound);
        if (!r || std::abs(*r) > bound) continue;
        double s = a.score - std::abs(*r - d_gc) / cfg.beta_m + b.log_emission;
        // turning costs: a change of road piece pays for its change of heading (0 straight on,
        // turn_cost for a U-turn), so a side branch needs evidence beyond a fix or two
        if (a.edge != b.edge) s -= cfg.turn_cost * 0.5 * (1 - (a.hx * b.hx + a.hy * b.hy));
        else if (a.dir != b.dir) s -= cfg.turn_cost + cfg.u_turn_cost;  // turning round on the piece
        if (s > b.score) {
          b.score = s;
          b.back = static_cast<int>(i);
          b.link_m = static_cast<float>(*r);
          any = true;
        }
      }
    }
    return any;
  }

  static int best_state(const Column& c) {
    int best = -1;
    double s = kNegInf;
    for (size_t i = 0; i < c.states.size(); ++i)
      if (c.states[i].score > s) { s = c.states[i].score; best = static_cast<int>(i); }
    return best;
  }

  void place(MatchResult& m, std::uint32_t road, Direction dir, double s_m, double offset_m) const {
    m.road_id = net.roads()[road].id;
    m.road_index = static_cast<int>(road);
    m.direction = dir;
    m.s_m = s_m;
    m.offset_m = offset_m;
    m.lane = net.lane_estimate(road, dir, offset_m);
    const int x = net.crossing_at(net.point_at(road, s_m));
    m.in_crossing = x >= 0;
    m.crossing_id = x >= 0 ? net.crossings()[static_cast<size_t>(x)].id : std::string();
  }

  // Along-path smoothing of a decision. The decided chain (past decisions, the decided state, and
  // the best path through the undecided columns) is one path through the network; each state has
  // a path coordinate u (cumulative route distance). Projections put each fix's along-road error
  // (sigma) straight into its state, so near a junction a fix is often put on the wrong side of
  // it. A least-squares fit of u over time (quadratic within +-smooth_window_s) estimates where
  // the vehicle was along the path (u at the decided state's time, relative to the state) and how
  // fast it moved; when that is beyond the decided state's edge, the result is moved to the
  // neighbouring edge of the path (locate). The fit also places a grouped column's fixes (expand).
  struct PathFit {
    bool ok = false;
    double delta_m = 0;   // smoothed path coordinate at the column's time, relative to its state
    double speed_mps = 0; // along the path
  };
  PathFit smooth(const Track& tr, const Column& c0, const State& x0, MatchResult& m) {
    const double w = cfg.smooth_window_s;
    pts.clear();
    pts.emplace_back(0.0, 0.0);
    // future: chain_ is newest first
    double u = 0;
    for (auto it = chain_.rbegin(); it != chain_.rend(); ++it) {
      const Column& c = tr.columns[static_cast<size_t>(it->first)];
      const State& st = c.states[static_cast<size_t>(it->second)];
      const double dt = c.t_s - c0.t_s;
      if (dt > w || !std::isfinite(st.link_m)) break;
      u += st.link_m;
      pts.emplace_back(dt, u);
    }
    if (std::isfinite(x0.link_m)) {
      u = -x0.link_m;
      for (auto it = tr.history.rbegin(); it != tr.history.rend(); ++it) {
        const double dt = it->t_s - c0.t_s;
        if (dt < -w) break;
        pts.emplace_back(dt, u);
        if (!std::isfinite(it->st.link_m)) break;
        u -= it->st.link_m;
      }
    }
    PathFit f;
    if (pts.size() < 3) return f;
    f.ok = fit_at_zero(pts.size() >= 5, f.delta_m, f.speed_mps);
    if (f.ok) locate(tr, x0, f.delta_m, c0.p, m);
    return f;
  }

  // Place m at path coordinate delta (relative to the decided state x0) when that lies on another
  // edge of the path than x0's: the next one the chain goes to (chain_) or the one it came from
  // (history). Returns false (m unchanged) when delta is on x0's edge or the path does not say.
  bool locate(const Track& tr, const State& x0, double delta, const Enu& p, MatchResult& m) const {
    const Edge& e0 = net.edges()[x0.edge];
    const bool f0 = x0.dir == Direction::forward;
    const double rem0 = f0 ? e0.s_end_m - x0.s_m : x0.s_m - e0.s_begin_m;
    const double prog0 = f0 ? x0.s_m - e0.s_begin_m : e0.s_end_m - x0.s_m;
    if (delta > rem0) {
      // the first later state on another edge of the path
      double u = 0;
      for (auto it = chain_.rbegin(); it != chain_.rend(); ++it) {
        const State& st = tr.columns[static_cast<size_t>(it->first)].states[static_cast<size_t>(it->second)];
        if (!std::isfinite(st.link_m)) return false;
        u += st.link_m;
        if (st.edge == x0.edge && st.dir == x0.dir) continue;
        const Edge& e = net.edges()[st.edge];
        const bool f = st.dir == Direction::forward;
        const double prog = f ? st.s_m - e.s_begin_m : e.s_end_m - st.s_m;
        const double along = delta - (u - prog);  // metres past the entry of st's edge
        if (along < 0) return false;  // between the two: on an edge the chain does not name
        const double sa = f ? std::min(e.s_begin_m + along, e.s_end_m) : std::max(e.s_end_m - along, e.s_begin_m);
        place(m, st.road, st.dir, sa, net.project(st.road, p, st.dir).offset_m);
        return true;
      }
    } else if (-delta > prog0 && std::isfinite(x0.link_m)) {
      double u = -x0.link_m;
      for (auto it = tr.history.rbegin(); it != tr.history.rend(); ++it) {
        const State& st = it->st;
        if (!(st.edge == x0.edge && st.dir == x0.dir)) {
          const Edge& e = net.edges()[st.edge];
          const bool f = st.dir == Direction::forward;
          const double rem = f ? e.s_end_m - st.s_m : st.s_m - e.s_begin_m;
          const double before = (u + rem) - delta;  // metres before the exit of st's edge
          if (before < 0) return false;
          const double sb = f ? std::max(e.s_end_m - before, e.s_begin_m) : std::min(e.s_begin_m + before, e.s_end_m);
          place(m, st.road, st.dir, sb, net.project(st.road, p, st.dir).offset_m);
          return true;
        }
        if (!std::isfinite(st.link_m)) return false;
        u -= st.link_m;
      }
    }
    return false;
  }

  // Least-squares fit of u(t) (pts) with a line or a parabola: its value and slope at t = 0.
  bool fit_at_zero(bool quadratic, double& value, double& slope) const {
    // normal equations in t (centred on the decided fix)
    double s[5] = {0, 0, 0, 0, 0}, r[3] = {0, 0, 0};
    for (const auto& [t, u] : pts) {
      double tp = 1;
      for (int k = 0; k < 5; ++k) { s[k] += tp; if (k < 3) r[k] += tp * u; tp *= t; }
    }
    if (!quadratic) {
      const double det = s[0] * s[2] - s[1] * s[1];
      if (std::abs(det) < 1e-9) return false;
      value = (r[0] * s[2] - s[1] * r[1]) / det;
      slope = (s[0] * r[1] - s[1] * r[0]) / det;
      return true;
    }
    // 3x3: [s0 s1 s2; s1 s2 s3; s2 s3 s4] [a b c] = r, Cramer's rule for a and b
    const auto det3 = [](double a, double b, double c, double d, double e, double f, double g, double h, double i) {
      return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    };
    const double det = det3(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
    if (std::abs(det) < 1e-9) return false;
    value = det3(r[0], s[1], s[2], r[1], s[2], s[3], r[2], s[3], s[4]) / det;
    slope = det3(s[0], r[0], s[2], s[1], r[1], s[3], s[2], r[2], s[4]) / det;
    return true;
  }

  MatchResult result(const std::string& track_id, const Column& c, int chosen) const {
    MatchResult m;
    m.t_s = c.t_s;
    m.track_id = track_id;
    if (std::isfinite(c.raw.e_m)) {
      m.bias_e_m = c.raw.e_m - c.p.e_m;
      m.bias_n_m = c.raw.n_m - c.p.n_m;
    }
    if (chosen < 0 || c.states.empty()) {
      const int x = net.crossing_at(c.p);
      m.in_crossing = x >= 0;
      if (x >= 0) m.crossing_id = net.crossings()[x].id;
      return m;
    }
    const State& s = c.states[chosen];
    place(m, s.road, s.dir, s.s_m, s.offset_m);
    double mx = kNegInf;
    for (const auto& st : c.states) mx = std::max(mx, st.score);
    double sum = 0;
    for (const auto& st : c.states)
      if (st.score != kNegInf) sum += std::exp(st.score - mx);
    m.p = sum > 0 && s.score != kNegInf ? std::exp(s.score - mx) / sum : 0;
    return m;
  }

  // The distance the vehicle is expected to have travelled since `prev`: the straight distance
  // between the two fixes, blended with speed * dt where the speed comes from a longer baseline
  // (speed_window fixes back), which is far less noisy than one step. Negative: use the straight one.
  double expected_distance(const Track& tr, const Column& cur, const Column& prev) const {
    if (cfg.speed_window < 2 || tr.recent.size() < static_cast<size_t>(cfg.speed_window)) return -1;
    if (cur.t_s - prev.t_s > cfg.speed_max_step_s) return -1;  // sparse fixes: routes curve between them
    const auto& [t0, p0] = tr.recent.front();
    const double span = cur.t_s - t0;
    if (!(span > 0) || span > cfg.max_gap_s) return -1;
    const double v = std::hypot(cur.p.e_m - p0.e_m, cur.p.n_m - p0.n_m) / span;
    const double d_gc = std::hypot(cur.p.e_m - prev.p.e_m, cur.p.n_m - prev.p.n_m);
    return cfg.speed_weight * v * (cur.t_s - prev.t_s) + (1 - cfg.speed_weight) * d_gc;
  }

  // Direction of motion: the displacement from a fix up to 4.5 s back to this one, trusted in
  // proportion to its length (10 m: not at all, 30 m and more: fully). A state whose road heading
  // disagrees with it pays heading_weight * trust * (1 - cos(angle)) / 2 in its emission.
  void motion_heading(const Track& tr, Column& col) const {
    for (const auto& [t, p] : tr.trail) {
      if (col.t_s - t > 4.5) continue;
      const double dx = col.p.e_m - p.e_m, dy = col.p.n_m - p.n_m;
      const double d = std::hypot(dx, dy);
      const double trust = std::clamp((d - 10) / 20, 0.0, 1.0);
      if (trust <= 0) return;
      if (trust >= 1) { col.mx = static_cast<float>(dx / d); col.my = static_cast<float>(dy / d); }
      const double k = cfg.heading_weight * trust * 0.5;
      for (auto& st : col.states) st.log_emission -= k * (1 - (dx * st.hx + dy * st.hy) / d);
      return;
    }
  }

  // Per-track bias estimation. A geolocated track's error is mostly a constant offset (camera
  // mounting, PTU and GPS errors; thesis ch. 2) plus white spread. A decided fix tells how far it
  // lies beside the lanes of its road: residual = n . bias + noise, where n is the road's right
  // normal; fixes on roads of different headings make both components observable. The estimate is
  // the regularised least-squares solution (prior: bias ~ N(0, bias_prior_m^2) per axis), with the
  // information decaying over bias_memory_s so a slowly drifting bias is followed. Only confident
  // decisions (p >= 0.9) of a vehicle seen moving along its road (the direction of motion over the
  // last seconds within 45 degrees of the road's) and within 3 sigma of the current estimate count,
  // so a wrong road or direction does not drag the estimate towards itself.
  void update_bias(Track& tr, const Column& c, const State& x, const MatchResult& m) {
    if (!(m.p >= 0.9) || m.road_index != static_cast<int>(x.road)) return;
    // only while the vehicle is seen moving along the road: a stopped or just-started vehicle is
    // placed by its side of the road alone, which is what the bias distorts
    if (c.mx * x.hx + c.my * x.hy < 0.7f) return;
    const Road& r = net.roads()[x.road];
    const double hi = r.width_m / 2;
    const double mid = hi - r.lanes(x.dir) * r.lane_width_m() / 2;  // middle of the direction's lanes
    // the state's offset is of the corrected fix; the observed fix lies the applied correction further
    const double ne = x.hy, nn = -x.hx;  // right of the direction of travel (east, north)
    const double lateral = x.offset_m + ne * (c.raw.e_m - c.p.e_m) + nn * (c.raw.n_m - c.p.n_m) - mid;
    if (std::abs(lateral - (ne * tr.bias.e + nn * tr.bias.n)) > 3 * cfg.sigma_m) return;
    tr.bias.add(c.t_s, ne, nn, lateral, cfg.bias_memory_s);
    if (cfg.shared_bias) {
      sensor.add(c.t_s, ne, nn, lateral, cfg.bias_memory_s);
      sensor.solve(bias_lambda(), 0, 0);
    }
    refresh_bias(tr);
  }

  double bias_lambda() const { return cfg.sigma_m * cfg.sigma_m / (cfg.bias_prior_m * cfg.bias_prior_m); }
  // The track's estimate: its own evidence against a prior centred on the sensor's estimate (shared_bias)
  // or on zero, so a new track starts from what the sensor's other tracks have shown.
  void refresh_bias(Track& tr) const {
    if (cfg.shared_bias) tr.bias.solve(bias_lambda(), sensor.e, sensor.n);
    else tr.bias.solve(bias_lambda(), 0, 0);
  }

  // Index of the newest chain (non-outlier) column, or -1.
  static int newest_chain(const std::deque<Column>& cols) {
    for (int k = static_cast<int>(cols.size()) - 1; k >= 0; --k)
      if (!cols[static_cast<size_t>(k)].outlier) return k;
    return -1;
  }

  void pop_front(Track& tr) {
    const std::size_t n = std::max<std::size_t>(1, tr.columns.front().members.size());
    pending -= n;
    tr.fixes -= n;
    spare.push_back(std::move(tr.columns.front()));
    tr.columns.pop_front();
  }

  // The results of a decided column: its own, or one per fix it stands for. Each is placed on the
  // decided road at the column's along-road position and offset shifted by the fix's displacement
  // from the column's mean, along and across the decided state's heading. A group spans 0.5 s, some
  // metres, and often a junction: with a path fit (smooth), the fitted path coordinate at the fix's
  // own time says on which side of it the fix is, and one past the edge's end goes on the path's
  // neighbouring edge (locate). The along-road position itself stays the fix's own: a smoothed one
  // made `kestrel traffic`'s own along-road filter and re-linking worse (grid turns 0.953 -> 0.943).
  void expand(const Track& tr, const Column& c, const State* st, const MatchResult& m, const PathFit& fit,
              std::vector<MatchResult>& out) const {
    if (c.members.empty()) {
      out.push_back(m);
      return;
    }
    const double ce = c.raw.e_m - c.p.e_m, cn = c.raw.n_m - c.p.n_m;  // the bias correction applied
    for (const auto& [t, raw] : c.members) {
      MatchResult r = m;
      r.t_s = t;
      const Enu q{raw.e_m - ce, raw.n_m - cn, 0};
      if (m.on_road() && st) {
        const double de = q.e_m - c.p.e_m, dn = q.n_m - c.p.n_m;
        const double along = de * st->hx + dn * st->hy, across = de * st->hy - dn * st->hx;
        if (fit.ok) {
          const double delta = fit.delta_m + fit.speed_mps * (t - c.t_s);
          if (!locate(tr, *st, delta, q, r)) {
            const Edge& e = net.edges()[st->edge];
            const double sa = std::clamp(st->s_m + (st->dir == Direction::forward ? along : -along), e.s_begin_m, e.s_end_m);
            place(r, st->road, st->dir, sa, st->offset_m + across);
          }
          out.push_back(std::move(r));
          continue;
        }
        const Road& road = net.roads()[static_cast<size_t>(m.road_index)];
        const double sa = std::clamp(m.s_m + (m.direction == Direction::forward ? along : -along), 0.0, road.length_m);
        place(r, static_cast<std::uint32_t>(m.road_index), m.direction, sa, m.offset_m + across);
      } else if (!m.on_road()) {
        const int x = std::isfinite(q.e_m) ? net.crossing_at(q) : -1;
        r.in_crossing = x >= 0;
        r.crossing_id = x >= 0 ? net.crossings()[static_cast<size_t>(x)].id : std::string();
      }
      out.push_back(std::move(r));
    }
  }

  // Emit leading outlier columns (their result depends on nothing else) and make the first chain
  // column a chain start.
  void emit_leading_outliers(const std::string& id, Track& tr, std::vector<MatchResult>& out) {
    auto& cols = tr.columns;
    while (!cols.empty() && cols.front().outlier) {
      const int b = best_state(cols.front());
      expand(tr, cols.front(), b >= 0 ? &cols.front().states[static_cast<size_t>(b)] : nullptr,
             result(id, cols.front(), b), PathFit{}, out);
      pop_front(tr);
    }
    if (!cols.empty())
      for (auto& st : cols.front().states) st.back = -1;
  }

  // Decide the oldest column of a track and drop it.
  void emit_front(const std::string& id, Track& tr, std::vector<MatchResult>& out) {
    auto& cols = tr.columns;
    emit_leading_outliers(id, tr, out);
    if (cols.empty()) return;
    // backtrack from the newest chain column's best state to the front
    int k = newest_chain(cols);
    int b = best_state(cols[static_cast<size_t>(k)]);
    chain_.clear();
    while (k > 0 && b >= 0) {
      chain_.emplace_back(k, b);
      const Column& c = cols[static_cast<size_t>(k)];
      b = c.states[static_cast<size_t>(b)].back;
      k -= c.back_cols;
    }
    const bool on_chain = k == 0 && b >= 0;
    const int chosen = on_chain ? b : best_state(cols.front());
    MatchResult m = result(id, cols.front(), chosen);
    PathFit fit;
    const State* x0 = chosen >= 0 ? &cols.front().states[static_cast<size_t>(chosen)] : nullptr;
    if (x0) {
      if (!on_chain) chain_.clear();
      if (cfg.smooth_window_s > 0) fit = smooth(tr, cols.front(), *x0, m);
    }
    expand(tr, cols.front(), x0, m, fit, out);  // before x0 joins the history (locate walks it)
    if (x0) {
      tr.history.push_back(Decided{cols.front().t_s, *x0});
      if (cfg.bias_estimation && on_chain) update_bias(tr, cols.front(), *x0, m);
      while (!tr.history.empty() && tr.history.front().t_s < cols.front().t_s - cfg.smooth_window_s)
        tr.history.pop_front();
    }
    // prune states that do not descend from the decision, so later decisions stay consistent
    if (chosen >= 0) {
      for (size_t i = 0; i < cols.front().states.size(); ++i)
        if (static_cast<int>(i) != chosen) cols.front().states[i].score = kNegInf;
      for (size_t j = 1; j < cols.size(); ++j) {
        Column& c = cols[j];
        if (c.outlier) continue;
        const Column& pc = cols[j - static_cast<size_t>(c.back_cols)];
        for (auto& st : c.states)
          if (st.back < 0 || pc.states[static_cast<size_t>(st.back)].score == kNegInf) st.score = kNegInf;
      }
    }
    pop_front(tr);
    emit_leading_outliers(id, tr, out);
  }

  void flush_track(const std::string& id, Track& tr, std::vector<MatchResult>& out) {
    close_buffer(id, tr, out);
    while (!tr.columns.empty()) emit_front(id, tr, out);
    tr.outliers_in_row = 0;
    tr.history.clear();
  }

  // Fixes closer in time than aggregate_s are matched as one column at their mean time and
  // position (a tracker's 10-25 Hz fixes with metres of independent noise: the mean of five is a
  // fix with 2.2 times less noise, and the HMM's transitions see the vehicle move rather than the
  // noise jump); each fix still gets its own result (expand).
  void push(const Observation& o, std::vector<MatchResult>& out) {
    auto [it, fresh] = tracks.try_emplace(o.track_id);
    Track& tr = it->second;
    if (fresh) tr.order = next_order++;
    const LatLonAlt ll{o.lat_deg, o.lon_deg, 0};
    const bool valid = is_valid(ll) && std::isfinite(o.t_s);
    const bool out_of_order = tr.has_last && !(o.t_s > tr.last_t);
    if (std::isfinite(o.t_s)) { tr.last_t = o.t_s; tr.has_last = true; }
    if (cfg.aggregate_s > 0 && valid && !out_of_order &&
        (tr.buffer.empty() || o.t_s - tr.buffer.front().first < cfg.aggregate_s)) {
      tr.buffer.emplace_back(o.t_s, net.to_local(ll));
      ++buffered;
      return;
    }
    close_buffer(o.track_id, tr, out);
    if (cfg.aggregate_s > 0 && valid && !out_of_order) {  // starts the next column
      tr.buffer.emplace_back(o.t_s, net.to_local(ll));
      ++buffered;
      return;
    }
    add_column(o.track_id, tr, o.t_s, valid ? net.to_local(ll) : Enu{std::nan(""), std::nan(""), 0}, valid,
               out_of_order, nullptr, out);
  }

  // The buffered fixes of a track become one column (or stay one fix).
  void close_buffer(const std::string& id, Track& tr, std::vector<MatchResult>& out) {
    if (tr.buffer.empty()) return;
    std::vector<std::pair<double, Enu>> members;
    members.swap(tr.buffer);
    buffered -= members.size();
    double t = 0, e = 0, n = 0;
    for (const auto& [tt, p] : members) { t += tt; e += p.e_m; n += p.n_m; }
    const double k = static_cast<double>(members.size());
    const bool one = members.size() == 1;
    add_column(id, tr, one ? members[0].first : t / k, one ? members[0].second : Enu{e / k, n / k, 0}, true, false,
               one ? nullptr : &members, out);
    members.clear();
    tr.buffer.swap(members);  // keep the capacity
  }

  void add_column(const std::string& track_id, Track& tr, double t_s, const Enu& raw, bool valid, bool out_of_order,
                  std::vector<std::pair<double, Enu>>* members, std::vector<MatchResult>& out) {
    Column col = take_column();
    col.t_s = t_s;
    if (members) col.members.assign(members->begin(), members->end());
    col.raw = raw;
    col.p = col.raw;
    if (valid && cfg.bias_estimation) {
      refresh_bias(tr);  // the sensor's estimate may have moved since this track's last update
      col.p.e_m -= tr.bias.e;
      col.p.n_m -= tr.bias.n;
    }
    if (out_of_order) tr.trail.clear();
    if (valid) candidates(col.p, col.states);
    if (valid && cfg.heading_weight > 0) motion_heading(tr, col);
    for (auto& st : col.states) { st.score = st.log_emission; st.back = -1; }

    const int pk = newest_chain(tr.columns);
    const Column* prev = pk >= 0 ? &tr.columns[static_cast<size_t>(pk)] : nullptr;
    const bool brk = out_of_order || !valid || (prev && !(t_s - prev->t_s <= cfg.max_gap_s));
    bool linked = false;
    if (!col.states.empty() && prev && !brk) {
      linked = step(*prev, col, expected_distance(tr, col, *prev));
      col.back_cols = static_cast<int>(tr.columns.size()) - pk;
    }
    if (linked) {
      tr.outliers_in_row = 0;
    } else if (prev && !brk && tr.outliers_in_row < cfg.max_outliers) {
      // an outlier (or an off-road position): keep the chain, skip this one
      for (auto& st : col.states) { st.score = st.log_emission; st.back = -1; }
      col.outlier = true;
      ++tr.outliers_in_row;
    } else {
      // a new chain: decide everything before it, then start from the emissions alone
      flush_track(track_id, tr, out);
      for (auto& st : col.states) { st.score = st.log_emission; st.back = -1; }
      col.outlier = col.states.empty();
      col.back_cols = 1;
    }
    if (valid) {
      tr.recent.emplace_back(col.t_s, col.p);
      while (tr.recent.size() > static_cast<size_t>(std::max(1, cfg.speed_window)) + 1) tr.recent.pop_front();
      if (tr.trail.empty() || col.t_s - tr.trail.back().first >= 0.5) tr.trail.emplace_back(col.t_s, col.p);
      while (tr.trail.size() > 1 && tr.trail.front().first < col.t_s - 5) tr.trail.pop_front();
    }
    pending += std::max<std::size_t>(1, col.members.size());
    tr.fixes += std::max<std::size_t>(1, col.members.size());
    tr.columns.push_back(std::move(col));
    emit_leading_outliers(track_id, tr, out);
    // decide the oldest column once `lag` newer fixes exist and they span lag_s (at most 16 x lag
    // columns are kept)
    while (!tr.columns.empty()) {
      const Column& front = tr.columns.front();
      const size_t newer = tr.fixes - std::max<size_t>(1, front.members.size());
      const bool enough = newer >= static_cast<size_t>(cfg.lag) && tr.columns.back().t_s - front.t_s >= cfg.lag_s;
      if (!enough && tr.columns.size() <= static_cast<size_t>(16 * std::max(1, cfg.lag))) break;
      emit_front(track_id, tr, out);
    }
  }
};

OnlineMatcher::OnlineMatcher(const RoadNetwork& network, MatcherConfig config)
    : impl_(std::make_unique<Impl>(network, config)) {}
OnlineMatcher::~OnlineMatcher() = default;
OnlineMatcher::OnlineMatcher(OnlineMatcher&&) noexcept = default;
OnlineMatcher& OnlineMatcher::operator=(OnlineMatcher&&) noexcept = default;

void OnlineMatcher::push(const Observation& obs, std::vector<MatchResult>& out) { impl_->push(obs, out); }

void OnlineMatcher::flush(const std::string& track_id, std::vector<MatchResult>& out) {
  auto it = impl_->tracks.find(track_id);
  if (it == impl_->tracks.end()) return;
  impl_->flush_track(track_id, it->second, out);
  impl_->tracks.erase(it);
}

void OnlineMatcher::flush(std::vector<MatchResult>& out) {
  std::vector<std::pair<std::uint64_t, std::string>> order;
  for (auto& [id, tr] : impl_->tracks) order.emplace_back(tr.order, id);
  std::sort(order.begin(), order.end());
  for (auto& [o, id] : order) impl_->flush_track(id, impl_->tracks[id], out);
  impl_->tracks.clear();
}

std::size_t OnlineMatcher::pending() const { return impl_->pending + impl_->buffered; }
const MatcherConfig& OnlineMatcher::config() const { return impl_->cfg; }

}  // namespace kestrel::gis
