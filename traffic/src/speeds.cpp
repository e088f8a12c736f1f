// Speed states of a car (pipeline_impl.hpp): the observed position filtered per axis, the least-squares
// lines through its recent positions, and from them the stopped and over-limit episodes.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

void TrafficPipeline::Impl::update_speed_states(Car& c) {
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
}

// The observed position filtered per axis (constant velocity): the single samples scatter by the
// geolocation's spread, which is as large as a small junction's area.
void TrafficPipeline::Impl::filter_position(Car& c, Symbol track, double t_s, double e, double n) {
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
void TrafficPipeline::Impl::keep_fix(Car& c, Symbol track, double t_s, double e, double n) {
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

}  // namespace kestrel::traffic
