// Roads and pairwise relations (pipeline_impl.hpp): on_road/lane episodes, behind/beside/in_front
// between cars on the same road and direction (with hysteresis, each change timed at its border
// crossing), oncoming cars on roads with one lane per direction.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

void TrafficPipeline::Impl::change_road(int idx, RoadDir rd) {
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

void TrafficPipeline::Impl::rel_events(int low, int high, int rel, bool start, Symbol road, double t_change) {
  static constexpr int kStart[3] = {kBehindS, kBesideS, kFrontS};
  static constexpr int kEnd[3] = {kBehindE, kBesideE, kFrontE};
  const Symbol a = cars[static_cast<std::size_t>(low)].id, b = cars[static_cast<std::size_t>(high)].id;
  const int* k = start ? kStart : kEnd;
  emit(k[rel + 1], now, {a, b, road}, t_change);
  emit(k[-rel + 1], now, {b, a, road}, t_change);
}

// Steps the relation to `target` through beside; each change is stamped (t_change) with the estimated
// time its border was crossed, never before the previous change.
void TrafficPipeline::Impl::set_rel(int low, int high, Pair& pr, int target) {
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

void TrafficPipeline::Impl::relate(int idx) {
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

void TrafficPipeline::Impl::dissolve_all(int idx) {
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

}  // namespace kestrel::traffic
