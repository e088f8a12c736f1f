// Crossings in the traffic pipeline (pipeline_impl.hpp): which crossing holds a car (its filtered
// position in the area, with hysteresis at the border), which is near, entering one, a stop at the border
// that undoes a visit, when the way out is decided, cars lost inside.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

// The crossing whose area holds the car's filtered position; a car inside stays inside until it is
// crossing_exit_m beyond the border. Crossings without a polygon: the input's own flag.
Symbol TrafficPipeline::Impl::crossing_of(const Car& c, const RoadPosition& p) const {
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

Symbol TrafficPipeline::Impl::nearest_crossing(double e, double n, Symbol current) const {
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

void TrafficPipeline::Impl::enter_crossing(Car& c, Symbol x) {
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
void TrafficPipeline::Impl::stopped_at_the_border(Car& c) {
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
bool TrafficPipeline::Impl::exit_decidable(const Car& c) const {
  const double since = now - c.turn_leave_t;
  if (since >= config.turn_decide_s) return true;
  const CrossingFacts* f = crossing_facts(c.turn_crossing);
  if (!f || f->arms.empty() || c.entry_arm < 0 || std::isnan(c.e_m) || since < config.turn_exit_min_s) return false;
  return std::hypot(c.e_m - f->e_m, c.n_m - f->n_m) >= f->radius_m + config.turn_exit_m;
}

// A car lost inside a crossing has left it by the time it could be re-linked: its visit ends now
// (within crossing_lost_s + 0.25 s of its last position) rather than when it is given up, and its
// turn is decided as usual (from a re-linked track's positions, or when it is given up).
void TrafficPipeline::Impl::close_lost_visits() {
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

}  // namespace kestrel::traffic
