// Turns at crossings (pipeline_impl.hpp): the arm a car came in and went out on, from its own observed
// positions (or the roads it was matched to), and the turn class from the topology or the arms' angle.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

// The arm of crossing `x` that the car's observed positions in [t0, t1] lie along (mean squared
// distance, each point's capped), moving in (entering) or out (leaving) along it. Points close to the
// centre, where all arms meet, and far from the crossing are not used; -1 when fewer than 2 remain.
// `along`, when given, receives the arm the positions lie closest to regardless of the motion, and
// the motion along it (positive outwards).
int TrafficPipeline::Impl::pick_arm(const Car& c, const CrossingFacts& x, double t0, double t1, bool entering,
                                     std::pair<int, double>* along) const {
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
Symbol TrafficPipeline::Impl::classify(const CrossingArm& in, const CrossingArm& out, bool same_arm) const {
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

void TrafficPipeline::Impl::decide_turn(Car& c) {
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
RoadDir TrafficPipeline::Impl::road_held_longest(const Car& c, double t0, double t1) const {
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

}  // namespace kestrel::traffic
