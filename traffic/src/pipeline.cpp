// The traffic pipeline (pipeline.hpp): the reorder buffer, the per-position flow (direction correction,
// the along-road filter of a track, anchoring with MTL monitors) and the public class over Impl.
#include <algorithm>
#include <cmath>

#include "pipeline_impl.hpp"

namespace kestrel::traffic {

TrafficPipeline::Impl::Impl(const RoadContext& c, SymbolTable& s, const ChronicleSet& cs, TrafficConfig cfg)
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

void TrafficPipeline::Impl::process(const RoadPosition& raw) {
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
  // A car's direction on its road changes only when it moves the other way: without motion (a car
  // standing in a queue) the matcher's direction comes from the lateral position alone, which a ~2 m
  // bias puts on the other side of a two-way road — the car would turn round, and the oncoming cars
  // passing it would overtake it. So a position matched to the other direction of the car's road is
  // taken in the car's direction unless the track moves backwards in it (then the matcher is right).
  if (tr.car >= 0 && p.road != kNoSymbol && p.direction != TravelDirection::kNone) {
    const Car& hc = cars[static_cast<std::size_t>(tr.car)];
    const bool moving_back = !(tr.road.set && tr.road.value == hc.road && tr.f.init) || tr.f.v < -config.moving_mps;
    if (hc.track == tr.id && hc.road.road == p.road && hc.road.dir != p.direction && (hc.stopped || !moving_back)) {
      p.direction = hc.road.dir;
      p.offset_m = -p.offset_m;
      p.lane = -1;
    }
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
    // ... and has gone back by more than the noise of its position: a car that starts from standing
    // (SUMO inserts it at rest, a queue moves off) has a filtered speed of noise at first.
    if (tr.f.v < -config.wrong_direction_mps) {
      if (tr.backwards_since < 0) {
        tr.backwards_since = p.t_s;
        tr.backwards_from = tr.f.x;
      }
      if (p.t_s - tr.backwards_since >= config.wrong_direction_s && tr.f.x < tr.backwards_from - config.wrong_direction_m) {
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

bool TrafficPipeline::position_at(Symbol car, double t, double& e_m, double& n_m) const {
  auto it = impl_->by_symbol.find(car);
  if (it == impl_->by_symbol.end()) return false;
  const Impl::Car& c = impl_->cars[static_cast<std::size_t>(it->second)];
  if (c.id != car || std::isnan(c.e_m)) return false;
  e_m = c.e_m;
  n_m = c.n_m;
  double best = 1e300;
  for (const auto& f : c.fixes) {
    if (std::fabs(f.t - t) < best) {
      best = std::fabs(f.t - t);
      e_m = f.e;
      n_m = f.n;
    }
  }
  return true;
}

bool TrafficPipeline::road_position_of(Symbol car, Symbol& road, double& s_m) const {
  auto it = impl_->by_symbol.find(car);
  if (it == impl_->by_symbol.end()) return false;
  const Impl::Car& c = impl_->cars[static_cast<std::size_t>(it->second)];
  // (a retired car has left its road; its last one is the newest of its road history)
  RoadDir rd = c.road;
  for (auto h = c.road_hist.rbegin(); rd.road == kNoSymbol && h != c.road_hist.rend(); ++h) rd = h->second;
  if (c.id != car || rd.road == kNoSymbol || !std::isfinite(c.u)) return false;
  road = rd.road;
  s_m = rd.dir == TravelDirection::kBackward ? -c.u : c.u;
  return true;
}

const TrafficStats& TrafficPipeline::stats() const {
  impl_->stats.late = impl_->buffer.stats().late;
  return impl_->stats;
}
const EngineStats& TrafficPipeline::engine_stats() const { return impl_->engine.stats(); }
std::size_t TrafficPipeline::live_cars() const { return impl_->live; }


}  // namespace kestrel::traffic
