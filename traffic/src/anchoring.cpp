// Anchoring of the traffic pipeline (pipeline_impl.hpp): a track becomes a car when its anchoring
// formula holds; a new track continues a recently lost car on its road (predicted along-road position
// and speed) or across a crossing (observed positions); cars are retired and, later, forgotten.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

void TrafficPipeline::Impl::new_car(Track& tr) {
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
TrafficPipeline::Impl::Car& TrafficPipeline::Impl::link_track(Track& tr, int idx) {
  Car& c = cars[static_cast<std::size_t>(idx)];
  c.track = tr.id;
  c.tracks.push_back(tr.id);
  tr.car = idx;
  // A car lost while standing keeps its direction: a new track of a standing car has it from its lateral
  // position only (see process()), so the track's state on the car's road is turned round.
  if (c.stopped && tr.road.set && tr.road.value.road == c.road.road && c.road.road != kNoSymbol &&
      tr.road.value.dir != c.road.dir) {
    tr.road.value.dir = c.road.dir;
    tr.road.count = 0;
    tr.f.x = -tr.f.x;
    tr.f.v = -tr.f.v;
    tr.f.p01 = -tr.f.p01;
  }
  take_fixes(c, tr);
  ++stats.relinks;
  emit(kAnchored, now, {c.id, tr.id});
  return c;
}

// The track's positions from before it was linked belong to the car's history (the way into a
// crossing it entered meanwhile, its filtered position).
void TrafficPipeline::Impl::take_fixes(Car& c, Track& tr) {
  for (const auto& fx : tr.fixes) {
    if (!c.fixes.empty() && fx.t <= c.fixes.back().t) continue;
    c.fixes.push_back(fx);
    filter_position(c, tr.id, fx.t, fx.e, fx.n);
  }
  tr.fixes.clear();
}

// How well new track `tr` continues lost car `c` at time t (lower is better; negative: it does not).
double TrafficPipeline::Impl::relink_score(const Track& tr, const Car& c, double t) const {
  if (!tr.road.set || tr.road.value.road == kNoSymbol || !tr.f.init) return -1;
  // A car lost while standing is found on its road in either matched direction (a standing car's
  // matched direction is only its lateral position), compared in the car's own direction.
  const bool same = c.road == tr.road.value;
  const bool turned = !same && c.stopped && c.road.road == tr.road.value.road;
  // A track seen while the car was still seen is another object.
  if (!c.active || !c.have_u || !(same || turned) || tr.first_t <= c.last_t) return -1;
  const double gap = t - c.last_t;
  if (gap < lost_after(c) || gap > config.relink_max_gap_s) return -1;
  const double gate = config.relink_gate_m + config.relink_gate_mps * gap;
  const double sign = turned ? -1.0 : 1.0;
  const double d = std::fabs(sign * tr.f.x - (c.u + c.v * gap));
  const double dv = std::fabs(sign * tr.f.v - c.v);
  // (a standing car's new track has a speed of noise only: no test of its sign)
  if (!c.stopped && sign * tr.f.v < -config.backwards_mps) return -1;  // moving against the car's direction
  if (d > gate || dv > config.relink_speed_gate_mps) return -1;
  return d / gate + dv / config.relink_speed_gate_mps;
}

bool TrafficPipeline::Impl::try_relink(Track& tr, const RoadPosition& p) {
  std::vector<std::pair<double, int>> fits;  // (score, car), best first
  for (std::size_t i = 0; i < cars.size(); ++i) {
    const double score = relink_score(tr, cars[i], p.t_s);
    if (score >= 0) fits.push_back({score, static_cast<int>(i)});
  }
  std::sort(fits.begin(), fits.end());
  // Two cars lost together (side by side, in a queue) and two new tracks: a lost car goes to the new
  // track that continues it best, not to the first one whose probation ends; this one takes the best
  // lost car that no other new track fits better (or none: it is another car).
  for (const auto& [score, idx] : fits) {
    bool taken = false;
    for (const auto& [id, o] : tracks) {
      if (&o == &tr || o.car >= 0 || o.probation_done) continue;
      const double other = relink_score(o, cars[static_cast<std::size_t>(idx)], p.t_s);
      if (other >= 0 && other < score) {
        taken = true;
        break;
      }
    }
    if (taken) continue;
    link_track(tr, idx);
    return true;
  }
  return false;
}

// The arm of `x` closest to a point.
int TrafficPipeline::Impl::nearest_arm(const CrossingFacts& x, double e, double n) {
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
bool TrafficPipeline::Impl::try_relink_crossing(Track& tr, const RoadPosition& p) {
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
std::pair<double, double> TrafficPipeline::Impl::gap_visit_times(const CrossingFacts& x, const Fix& a, const Fix& b) {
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

void TrafficPipeline::Impl::retire(int idx) {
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

void TrafficPipeline::Impl::sweep() {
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

}  // namespace kestrel::traffic
