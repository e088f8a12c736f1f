// Adapter kestrel::gis -> the traffic pipeline (gis_feed.hpp).
#include "kestrel/traffic/gis_feed.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::traffic {
namespace {
TravelDirection to_travel(gis::Direction d) {
  return d == gis::Direction::forward ? TravelDirection::kForward : TravelDirection::kBackward;
}
const char* turn_text(gis::Turn t) {
  switch (t) {
    case gis::Turn::straight: return "straight";
    case gis::Turn::right: return "right";
    case gis::Turn::left: return "left";
    case gis::Turn::u_turn: return "u_turn";
  }
  return "straight";
}
// The ways into and out of a crossing: every routing edge with an end at one of its junction nodes, with
// the road's geometry from that node outwards (sampled up to kArmLength_m). `node_edges[n]`: (edge, end)
// pairs at node n, end 0 = the edge's start.
using NodeEdges = std::vector<std::vector<std::pair<std::uint32_t, int>>>;
void add_arms(const gis::RoadNetwork& net, const gis::Crossing& x, const NodeEdges& node_edges,
              const std::vector<Symbol>& road_sym, CrossingFacts& f) {
  constexpr double kArmLength_m = 80, kStep_m = 10;
  for (std::uint32_t node : x.nodes) {
    for (auto [ei, end] : node_edges[node]) {
      const auto& e = net.edges()[ei];
      const auto& road = net.roads()[e.road];
      // At the edge's start the arm runs towards increasing s (a car arriving there travels backward).
      const double s0 = end == 0 ? e.s_begin_m : e.s_end_m, sign = end == 0 ? 1.0 : -1.0;
      CrossingArm arm;
      arm.road = road_sym[e.road];
      arm.inbound = end == 0 ? TravelDirection::kBackward : TravelDirection::kForward;
      const double reach = std::min(kArmLength_m, end == 0 ? road.length_m - s0 : s0);
      for (double d = 0;; d += kStep_m) {
        const double dd = std::min(d, reach);
        gis::Enu p = net.point_at(e.road, s0 + sign * dd);
        arm.line.push_back({p.e_m, p.n_m});
        if (dd >= reach) break;
      }
      if (arm.line.size() >= 2 && reach > 0) f.arms.push_back(std::move(arm));
    }
  }
}
}  // namespace

RoadContext make_road_context(const gis::RoadNetwork& net, SymbolTable& symbols, const RoadContextOptions& options) {
  RoadContext ctx;
  std::vector<Symbol> road_sym;
  for (const auto& r : net.roads()) {
    Symbol s = symbols.intern(r.id);
    road_sym.push_back(s);
    ctx.roads[s] = RoadFacts{r.lanes_forward, r.lanes_backward, r.speed_limit_mps, r.length_m};
  }
  NodeEdges node_edges(net.nodes().size());
  for (std::uint32_t i = 0; i < net.edges().size(); ++i) {
    node_edges[net.edges()[i].from_node].push_back({i, 0});
    node_edges[net.edges()[i].to_node].push_back({i, 1});
  }
  for (const auto& x : net.crossings()) {
    CrossingFacts f;
    f.id = symbols.intern(x.id);
    f.e_m = x.centre.e_m;
    f.n_m = x.centre.n_m;
    // An area derived from the road lines (no polygon in the input) is the paved square where the roads
    // meet; a junction reaches out to the stop lines, past the kerb corners: grown by the margin.
    const double m = x.explicit_area ? 0.0 : std::max(0.0, options.derived_crossing_margin_m);
    for (const auto& p : x.polygon) {
      const double r = std::hypot(p.e_m - f.e_m, p.n_m - f.n_m);
      const double k = r > 0 ? (r + m) / r : 1.0;
      f.polygon.push_back({f.e_m + k * (p.e_m - f.e_m), f.n_m + k * (p.n_m - f.n_m)});
      f.radius_m = std::max(f.radius_m, r + m);
    }
    add_arms(net, x, node_edges, road_sym, f);
    ctx.crossings.push_back(std::move(f));
  }
  for (const auto& c : net.connections()) {
    auto key = RoadContext::turn_key(road_sym[c.from_road], to_travel(c.from_direction), road_sym[c.to_road],
                                     to_travel(c.to_direction));
    ctx.turns.emplace(key, symbols.intern(turn_text(c.turn)));
  }
  return ctx;
}

double gis_feed_delay_s(const gis::MatcherConfig& config, double fix_interval_s, double silent_flush_s) {
  return config.output_delay_s(fix_interval_s) + std::max(silent_flush_s, 2.5 * fix_interval_s) + 0.25;
}

GisMatchFeed::GisMatchFeed(const gis::RoadNetwork& net, SymbolTable& symbols, gis::MatcherConfig config)
    : net_(net), sym_(symbols), matcher_(net, config) {
  for (const auto& r : net.roads()) road_symbols_.push_back(symbols.intern(r.id));
}

void GisMatchFeed::push(double t_s, Symbol track, double lat_deg, double lon_deg, std::vector<RoadPosition>& out) {
  gis::Enu e = net_.to_local({lat_deg, lon_deg, 0});
  positions_[track].push_back({t_s, e.e_m, e.n_m});
  results_.clear();
  auto [seen, fresh] = last_seen_.try_emplace(track, Seen{t_s, 0, false});
  if (!fresh) {
    seen->second.interval_s = next_sample_interval(seen->second.interval_s, t_s - seen->second.t_s);
    seen->second.t_s = t_s;
    seen->second.flushed = false;
  }
  if (t_s >= next_flush_s_) {
    next_flush_s_ = t_s + 0.25;
    for (auto it = last_seen_.begin(); it != last_seen_.end();) {
      Seen& s = it->second;
      if (!s.flushed && s.t_s < t_s - std::max(silent_flush_s, 2.5 * s.interval_s)) {
        matcher_.flush(sym_.text(it->first), results_);
        s.flushed = true;  // its interval is kept: a 1 Hz track flushed after its first fix comes back
      }
      if (s.flushed && s.t_s < t_s - 60) {
        it = last_seen_.erase(it);
      } else {
        ++it;
      }
    }
  }
  matcher_.push(gis::Observation{t_s, sym_.text(track), lat_deg, lon_deg}, results_);
  convert(out);
}

void GisMatchFeed::flush(std::vector<RoadPosition>& out) {
  results_.clear();
  matcher_.flush(results_);
  convert(out);
}

void GisMatchFeed::convert(std::vector<RoadPosition>& out) {
  for (const auto& m : results_) {
    RoadPosition p;
    p.t_s = m.t_s;
    p.track = sym_.intern(m.track_id);
    if (m.road_index >= 0 && static_cast<std::size_t>(m.road_index) < road_symbols_.size()) {
      p.road = road_symbols_[static_cast<std::size_t>(m.road_index)];
      p.direction = to_travel(m.direction);
    }
    p.s_m = m.s_m;
    p.offset_m = m.offset_m;
    p.lane = m.lane;
    p.p = m.p;
    auto& q = positions_[p.track];
    while (!q.empty() && q.front().t_s < m.t_s) q.pop_front();
    if (!q.empty() && q.front().t_s == m.t_s) {
      p.e_m = q.front().e_m;
      p.n_m = q.front().n_m;
      q.pop_front();
    }
    // In a crossing: the observed position inside the crossing's area (the GIS point-in-crossing query).
    // The matcher's own flag refers to its snapped position, which lags behind on the way out.
    std::string crossing_id;
    if (!std::isnan(p.e_m)) {
      int x = net_.crossing_at(gis::Enu{p.e_m, p.n_m, 0});
      if (x >= 0) crossing_id = net_.crossings()[static_cast<std::size_t>(x)].id;
    } else if (m.in_crossing) {
      crossing_id = m.crossing_id;
    }
    if (!crossing_id.empty()) {
      auto it = crossing_symbols_.find(crossing_id);
      if (it == crossing_symbols_.end()) it = crossing_symbols_.emplace(crossing_id, sym_.intern(crossing_id)).first;
      p.crossing = it->second;
    }
    out.push_back(p);
  }
}

}  // namespace kestrel::traffic
