// One car's update from its track's position (pipeline_impl.hpp): observed position, road, crossing
// visits, lane and opposite lane, nearness to a crossing, then the speed states and the relations.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

void TrafficPipeline::Impl::update_car(int idx, const Track& tr, const RoadPosition& p) {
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
  update_speed_states(c);
  if (c.road.road != kNoSymbol && c.have_u) relate(idx);
}

}  // namespace kestrel::traffic
