// RoadNetworkBuilder: raw roads -> cleaned roads, junction nodes, routing edges and arcs, crossings
// (explicit polygons, else derived from junctions of three or more road ends, merged across
// roundabouts and close junction clusters), connections with turn classes, lanes, spatial index.
#include "kestrel/gis/road_network_builder.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "spatial_index.hpp"

namespace kestrel::gis {

std::int64_t coordinate_key(const LatLonAlt& p) {
  const auto lat = static_cast<std::int64_t>(std::llround(p.lat_deg * 1e7));
  const auto lon = static_cast<std::int64_t>(std::llround(p.lon_deg * 1e7));
  return lat * 3600000001LL + lon;
}

void RoadNetworkBuilder::add_road(RawRoad road) { roads_.push_back(std::move(road)); }
void RoadNetworkBuilder::add_crossing(RawCrossing crossing) { crossings_.push_back(std::move(crossing)); }

namespace {

struct V2 {
  double x, y;
};
inline V2 sub(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
inline double cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }

bool segments_cross(const Enu& a, const Enu& b, const Enu& c, const Enu& d) {
  V2 p{a.e_m, a.n_m}, q{b.e_m, b.n_m}, r{c.e_m, c.n_m}, s{d.e_m, d.n_m};
  double d1 = cross(sub(q, p), sub(r, p)), d2 = cross(sub(q, p), sub(s, p));
  double d3 = cross(sub(s, r), sub(p, r)), d4 = cross(sub(s, r), sub(q, r));
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

/// Longer than this, a road is most likely a coordinate error (a swapped or mistyped position): it
/// is kept, with a warning. OSM splits real roads into ways far shorter.
constexpr double kLongRoad_m = 1000e3;

bool self_intersects(const std::vector<Enu>& g) {
  const size_t n = g.size();
  if (n < 4 || n > 4000) return false;
  for (size_t i = 0; i + 1 < n; ++i)
    for (size_t j = i + 2; j + 1 < n; ++j) {
      if (i == 0 && j + 2 == n && std::abs(g[0].e_m - g[n - 1].e_m) < 1e-9 &&
          std::abs(g[0].n_m - g[n - 1].n_m) < 1e-9)
        continue;  // closed ring: first and last segments touch by design
      if (segments_cross(g[i], g[i + 1], g[j], g[j + 1])) return true;
    }
  return false;
}

std::vector<Enu> convex_hull(std::vector<Enu> pts) {
  std::sort(pts.begin(), pts.end(), [](const Enu& a, const Enu& b) {
    return a.e_m < b.e_m || (a.e_m == b.e_m && a.n_m < b.n_m);
  });
  if (pts.size() < 3) return pts;
  std::vector<Enu> h(2 * pts.size());
  size_t k = 0;
  auto turn = [](const Enu& o, const Enu& a, const Enu& b) {
    return (a.e_m - o.e_m) * (b.n_m - o.n_m) - (a.n_m - o.n_m) * (b.e_m - o.e_m);
  };
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && turn(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && turn(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Polyline offset to the right of its direction by `offset` metres (vertex normals averaged).
std::vector<Enu> offset_polyline(const std::vector<Enu>& g, double offset) {
  std::vector<Enu> out(g.size());
  const size_t n = g.size();
  for (size_t i = 0; i < n; ++i) {
    double nx = 0, ny = 0;
    auto add_normal = [&](const Enu& a, const Enu& b) {
      double dx = b.e_m - a.e_m, dy = b.n_m - a.n_m, l = std::hypot(dx, dy);
      if (l > 0) { nx += dy / l; ny += -dx / l; }
    };
    if (i > 0) add_normal(g[i - 1], g[i]);
    if (i + 1 < n) add_normal(g[i], g[i + 1]);
    double l = std::hypot(nx, ny);
    if (l > 1e-9) {
      nx /= l; ny /= l;
      // miter: scale by 1/cos(half angle), limited to 2
      double scale = 1.0;
      if (i > 0 && i + 1 < n) {
        double dx = g[i + 1].e_m - g[i].e_m, dy = g[i + 1].n_m - g[i].n_m, ll = std::hypot(dx, dy);
        if (ll > 0) {
          double c = (dy / ll) * nx + (-dx / ll) * ny;
          scale = c > 0.5 ? 1.0 / c : 2.0;
        }
      }
      out[i] = {g[i].e_m + nx * offset * scale, g[i].n_m + ny * offset * scale, 0};
    } else {
      out[i] = g[i];
    }
  }
  return out;
}

struct UnionFind {
  std::vector<std::uint32_t> p;
  explicit UnionFind(size_t n) : p(n) { std::iota(p.begin(), p.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a); b = find(b);
    if (a != b) p[std::max(a, b)] = std::min(a, b);
  }
};

// One road end at a junction node.
struct Leg {
  std::uint32_t edge;
  bool at_start;     // the node is the edge's from_node
  double out_e, out_n;  // unit vector leaving the node along the edge
};

}  // namespace

RoadNetwork RoadNetworkBuilder::build(ImportReport& report) && {
  RoadNetwork net;
  // ---- clean roads
  struct Clean {
    RawRoad raw;
  };
  std::vector<RawRoad> kept;
  kept.reserve(roads_.size());
  double lat0 = 1e9, lat1 = -1e9, lon0 = 1e9, lon1 = -1e9;
  std::unordered_set<std::string> ids;
  for (auto& r : roads_) {
    bool bad = false;
    for (const auto& p : r.points)
      if (!is_valid(p)) bad = true;
    if (bad) {
      report.warn("road " + r.id + ": invalid coordinates, skipped");
      ++report.skipped;
      continue;
    }
    if (r.node_keys.size() != r.points.size()) {
      r.node_keys.clear();
      for (const auto& p : r.points) r.node_keys.push_back(coordinate_key(p));
    }
    // drop consecutive duplicates
    std::vector<LatLonAlt> pts;
    std::vector<std::int64_t> keys;
    for (size_t i = 0; i < r.points.size(); ++i) {
      if (!keys.empty() && (keys.back() == r.node_keys[i] ||
                            (pts.back().lat_deg == r.points[i].lat_deg && pts.back().lon_deg == r.points[i].lon_deg)))
        continue;
      pts.push_back({r.points[i].lat_deg, r.points[i].lon_deg, 0});
      keys.push_back(r.node_keys[i]);
    }
    r.points = std::move(pts);
    r.node_keys = std::move(keys);
    if (r.points.size() < 2) {
      report.warn("road " + r.id + ": fewer than two distinct points (zero length), skipped");
      ++report.skipped;
      continue;
    }
    if (!ids.insert(r.id).second) {
      report.warn("road " + r.id + ": duplicate id, skipped");
      ++report.skipped;
      continue;
    }
    r.lanes_forward = std::clamp(r.lanes_forward, 0, 16);
    r.lanes_backward = std::clamp(r.lanes_backward, 0, 16);
    if (r.lanes_forward + r.lanes_backward == 0) r.lanes_forward = 1;
    if (!(r.width_m > 0.5) || !std::isfinite(r.width_m)) r.width_m = 3.0 * (r.lanes_forward + r.lanes_backward);
    if (!(r.speed_limit_mps > 0) || !std::isfinite(r.speed_limit_mps)) r.speed_limit_mps = 13.9;
    for (const auto& p : r.points) {
      lat0 = std::min(lat0, p.lat_deg); lat1 = std::max(lat1, p.lat_deg);
      lon0 = std::min(lon0, p.lon_deg); lon1 = std::max(lon1, p.lon_deg);
    }
    kept.push_back(std::move(r));
  }
  if (kept.empty() && crossings_.empty()) {
    lat0 = lat1 = lon0 = lon1 = 0;
  } else if (kept.empty()) {
    for (const auto& c : crossings_)
      for (const auto& p : c.polygon) {
        lat0 = std::min(lat0, p.lat_deg); lat1 = std::max(lat1, p.lat_deg);
        lon0 = std::min(lon0, p.lon_deg); lon1 = std::max(lon1, p.lon_deg);
      }
  }
  net.frame_ = std::make_unique<LocalFrame>(LatLonAlt{(lat0 + lat1) / 2, (lon0 + lon1) / 2, 0});
  const LocalFrame& frame = *net.frame_;

  std::vector<std::vector<std::int64_t>> road_keys;
  for (auto& r : kept) {
    Road road;
    road.id = std::move(r.id);
    road.name = std::move(r.name);
    road.road_class = r.road_class.empty() ? "road" : std::move(r.road_class);
    road.lanes_forward = r.lanes_forward;
    road.lanes_backward = r.lanes_backward;
    road.speed_limit_mps = r.speed_limit_mps;
    road.width_m = r.width_m;
    road.roundabout = r.roundabout;
    road.geometry_wgs84 = std::move(r.points);
    road.geometry.reserve(road.geometry_wgs84.size());
    for (const auto& p : road.geometry_wgs84) {
      Enu e = frame.to_enu(p);
      e.u_m = 0;
      road.geometry.push_back(e);
    }
    road.s_m.resize(road.geometry.size());
    road.s_m[0] = 0;
    for (size_t i = 1; i < road.geometry.size(); ++i)
      road.s_m[i] = road.s_m[i - 1] + std::hypot(road.geometry[i].e_m - road.geometry[i - 1].e_m,
                                                 road.geometry[i].n_m - road.geometry[i - 1].n_m);
    road.length_m = road.s_m.back();
    if (!(road.length_m > 0.01)) {
      report.warn("road " + road.id + ": zero length, skipped");
      ++report.skipped;
      continue;
    }
    if (road.length_m > kLongRoad_m) {
      char km[64];
      std::snprintf(km, sizeof km, "%.1f km long (over %.0f km)", road.length_m / 1000, kLongRoad_m / 1000);
      report.warn("road " + road.id + ": " + km + ": check its coordinates (kept)");
    }
    if (self_intersects(road.geometry)) report.warn("road " + road.id + ": self-intersecting geometry (kept)");
    net.roads_.push_back(std::move(road));
    road_keys.push_back(std::move(r.node_keys));
  }
  report.roads = net.roads_.size();

  // ---- junction nodes: road ends and vertices used more than once
  // A vertex shared by several roads is a junction unless they all run through it between the
  // same two neighbours (a two-way street given as two one-way roads with opposite geometry).
  std::unordered_map<std::int64_t, std::uint32_t> uses;
  std::unordered_map<std::int64_t, std::vector<std::int64_t>> neighbours;
  for (const auto& keys : road_keys)
    for (size_t i = 0; i < keys.size(); ++i) {
      ++uses[keys[i]];
      auto& nb = neighbours[keys[i]];
      for (size_t j : {i - 1, i + 1}) {
        if (j >= keys.size()) continue;  // i - 1 wraps for i == 0
        if (std::find(nb.begin(), nb.end(), keys[j]) == nb.end()) nb.push_back(keys[j]);
      }
    }
  auto is_junction_vertex = [&](std::int64_t k) {
    return uses[k] > 1 && neighbours[k].size() != 2;
  };
  std::unordered_map<std::int64_t, std::uint32_t> node_of;
  auto node_for = [&](std::int64_t key, const LatLonAlt& p, const Enu& e) {
    auto [it, fresh] = node_of.emplace(key, static_cast<std::uint32_t>(net.nodes_.size()));
    if (fresh) net.nodes_.push_back(Node{key, p, e, -1});
    return it->second;
  };
  net.road_edge_begin_.push_back(0);
  for (std::uint32_t r = 0; r < net.roads_.size(); ++r) {
    const Road& road = net.roads_[r];
    const auto& keys = road_keys[r];
    std::uint32_t start_v = 0;
    std::uint32_t start_node = node_for(keys[0], road.geometry_wgs84[0], road.geometry[0]);
    for (std::uint32_t v = 1; v < keys.size(); ++v) {
      const bool junction = v + 1 == keys.size() || is_junction_vertex(keys[v]);
      if (!junction) continue;
      std::uint32_t end_node = node_for(keys[v], road.geometry_wgs84[v], road.geometry[v]);
      net.edges_.push_back(Edge{r, start_node, end_node, start_v, v, road.s_m[start_v], road.s_m[v]});
      start_v = v;
      start_node = end_node;
    }
    net.road_edge_begin_.push_back(static_cast<std::uint32_t>(net.edges_.size()));
  }

  // ---- arcs (CSR)
  std::vector<std::vector<Arc>> out(net.nodes_.size());
  std::vector<std::vector<Leg>> legs(net.nodes_.size());
  for (std::uint32_t e = 0; e < net.edges_.size(); ++e) {
    const Edge& ed = net.edges_[e];
    const Road& road = net.roads_[ed.road];
    if (road.allows(Direction::forward)) out[ed.from_node].push_back({e, Direction::forward, ed.to_node, ed.length_m()});
    if (road.allows(Direction::backward)) out[ed.to_node].push_back({e, Direction::backward, ed.from_node, ed.length_m()});
    auto unit = [](const Enu& a, const Enu& b, double& ue, double& un) {
      double dx = b.e_m - a.e_m, dy = b.n_m - a.n_m, l = std::hypot(dx, dy);
      ue = l > 0 ? dx / l : 0; un = l > 0 ? dy / l : 0;
    };
    Leg s{e, true, 0, 0}, t{e, false, 0, 0};
    unit(road.geometry[ed.first_vertex], road.geometry[ed.first_vertex + 1], s.out_e, s.out_n);
    unit(road.geometry[ed.last_vertex], road.geometry[ed.last_vertex - 1], t.out_e, t.out_n);
    legs[ed.from_node].push_back(s);
    legs[ed.to_node].push_back(t);
  }
  net.arc_begin_.push_back(0);
  for (auto& o : out) {
    for (auto& a : o) net.arcs_.push_back(a);
    net.arc_begin_.push_back(static_cast<std::uint32_t>(net.arcs_.size()));
  }

  // ---- crossings: explicit ones first
  for (auto& c : crossings_) {
    Crossing cr;
    cr.id = c.id;
    cr.explicit_area = !c.derived;  // (an exported derived area read back stays derived)
    cr.polygon_wgs84 = c.polygon;
    if (cr.polygon_wgs84.size() > 1 && cr.polygon_wgs84.front().lat_deg == cr.polygon_wgs84.back().lat_deg &&
        cr.polygon_wgs84.front().lon_deg == cr.polygon_wgs84.back().lon_deg)
      cr.polygon_wgs84.pop_back();
    double ce = 0, cn = 0;
    for (auto& p : cr.polygon_wgs84) {
      p.alt_m = 0;
      Enu e = frame.to_enu(p);
      e.u_m = 0;
      cr.polygon.push_back(e);
      ce += e.e_m; cn += e.n_m;
    }
    if (cr.polygon.size() < 3) {
      report.warn("crossing " + c.id + ": polygon with fewer than three points, skipped");
      ++report.skipped;
      continue;
    }
    cr.centre = {ce / cr.polygon.size(), cn / cr.polygon.size(), 0};
    net.crossings_.push_back(std::move(cr));
  }
  for (std::uint32_t n = 0; n < net.nodes_.size(); ++n)
    for (std::uint32_t c = 0; c < net.crossings_.size(); ++c)
      if (legs[n].size() >= 2 && point_in_polygon(net.crossings_[c].polygon, net.nodes_[n].local.e_m, net.nodes_[n].local.n_m)) {
        net.nodes_[n].crossing = static_cast<int>(c);
        net.crossings_[c].nodes.push_back(n);
        break;
      }

  // ---- derived crossings: junctions of >= 3 road ends, merged over roundabouts and close clusters
  auto half_width = [&](std::uint32_t n) {
    double w = 0;
    for (const auto& l : legs[n]) w = std::max(w, net.roads_[net.edges_[l.edge].road].width_m / 2);
    return w;
  };
  // road ends meeting at a node, counting roads that leave towards the same neighbour once
  std::vector<std::uint32_t> ends(net.nodes_.size(), 0);
  for (std::uint32_t n = 0; n < net.nodes_.size(); ++n) {
    std::vector<std::int64_t> seen;
    for (const auto& l : legs[n]) {
      const Edge& ed = net.edges_[l.edge];
      const auto& keys = road_keys[ed.road];
      const std::int64_t nb = l.at_start ? keys[ed.first_vertex + 1] : keys[ed.last_vertex - 1];
      if (std::find(seen.begin(), seen.end(), nb) == seen.end()) seen.push_back(nb);
    }
    ends[n] = static_cast<std::uint32_t>(seen.size());
  }
  std::vector<std::uint32_t> junctions;
  for (std::uint32_t n = 0; n < net.nodes_.size(); ++n)
    if (ends[n] >= 3 && net.nodes_[n].crossing < 0) junctions.push_back(n);
  UnionFind uf(net.nodes_.size());
  std::vector<char> is_junction(net.nodes_.size(), 0);
  for (auto n : junctions) is_junction[n] = 1;
  for (std::uint32_t e = 0; e < net.edges_.size(); ++e) {
    const Edge& ed = net.edges_[e];
    const Road& road = net.roads_[ed.road];
    // a small roundabout is one crossing; so is a very short piece between two junctions
    const bool merge = (road.roundabout && road.length_m <= 250) || ed.length_m() < 2 * road.width_m / 2 + 2;
    if (!merge) continue;
    const std::uint32_t a = ed.from_node, b = ed.to_node;
    if ((is_junction[a] || road.roundabout) && (is_junction[b] || road.roundabout) && net.nodes_[a].crossing < 0 &&
        net.nodes_[b].crossing < 0) {
      if (road.roundabout) { is_junction[a] = is_junction[b] = 1; }
      if (is_junction[a] && is_junction[b]) uf.unite(a, b);
    }
  }
  {
    std::vector<std::uint32_t> sorted = junctions;
    std::sort(sorted.begin(), sorted.end(), [&](auto a, auto b) { return net.nodes_[a].local.e_m < net.nodes_[b].local.e_m; });
    for (size_t i = 0; i < sorted.size(); ++i) {
      const Enu& pi = net.nodes_[sorted[i]].local;
      const double ri = half_width(sorted[i]);
      for (size_t j = i + 1; j < sorted.size(); ++j) {
        const Enu& pj = net.nodes_[sorted[j]].local;
        if (pj.e_m - pi.e_m > 25) break;
        const double d = std::hypot(pj.e_m - pi.e_m, pj.n_m - pi.n_m);
        if (d < std::min(25.0, ri + half_width(sorted[j]))) uf.unite(sorted[i], sorted[j]);
      }
    }
  }
  std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> groups;
  std::vector<std::uint32_t> roots;
  for (std::uint32_t n = 0; n < net.nodes_.size(); ++n) {
    if (!is_junction[n] || net.nodes_[n].crossing >= 0) continue;
    auto root = uf.find(n);
    auto& g = groups[root];
    if (g.empty()) roots.push_back(root);
    g.push_back(n);
  }
  std::unordered_set<std::uint32_t> roundabout_done;
  for (auto root : roots) {
    const auto& g = groups[root];
    // a group must contain a real junction (>= 3 ends); plain roundabout vertices alone are not
    bool real = false;
    for (auto n : g) real = real || ends[n] >= 3;
    if (!real) continue;
    std::vector<Enu> pts;
    for (auto n : g) {
      const double R = half_width(n) + 1.0;
      for (const auto& l : legs[n]) {
        const Edge& ed = net.edges_[l.edge];
        const Road& road = net.roads_[ed.road];
        const double d = std::min(R, ed.length_m());
        const double s = l.at_start ? ed.s_begin_m + d : ed.s_end_m - d;
        Enu c = net.point_at(ed.road, s);
        const double hw = road.width_m / 2;
        pts.push_back({c.e_m + l.out_n * hw, c.n_m - l.out_e * hw, 0});
        pts.push_back({c.e_m - l.out_n * hw, c.n_m + l.out_e * hw, 0});
      }
      pts.push_back(net.nodes_[n].local);
    }
    Crossing cr;
    cr.explicit_area = false;
    cr.polygon = convex_hull(pts);
    if (cr.polygon.size() < 3) continue;
    double ce = 0, cn = 0;
    for (const auto& p : cr.polygon) {
      ce += p.e_m; cn += p.n_m;
      cr.polygon_wgs84.push_back(frame.to_geodetic(p));
      cr.polygon_wgs84.back().alt_m = 0;
    }
    cr.centre = {ce / cr.polygon.size(), cn / cr.polygon.size(), 0};
    cr.nodes = g;
    const int idx = static_cast<int>(net.crossings_.size());
    for (auto n : g) net.nodes_[n].crossing = idx;
    cr.id = "x" + std::to_string(idx);
    net.crossings_.push_back(std::move(cr));
  }
  (void)roundabout_done;

  // ---- connections with turn classes
  for (std::uint32_t n = 0; n < net.nodes_.size(); ++n) {
    const auto& L = legs[n];
    for (size_t i = 0; i < L.size(); ++i) {
      const Edge& ei = net.edges_[L[i].edge];
      const Road& ri = net.roads_[ei.road];
      const Direction in_dir = L[i].at_start ? Direction::backward : Direction::forward;  // arriving
      if (!ri.allows(in_dir)) continue;
      const double in_heading = heading_of(-L[i].out_e, -L[i].out_n);
      for (size_t j = 0; j < L.size(); ++j) {
        if (i == j && L.size() > 1) continue;
        const Edge& ej = net.edges_[L[j].edge];
        const Road& rj = net.roads_[ej.road];
        const Direction out_dir = L[j].at_start ? Direction::forward : Direction::backward;  // leaving
        if (!rj.allows(out_dir)) continue;
        double a = heading_of(L[j].out_e, L[j].out_n) - in_heading;
        while (a > 180) a -= 360;
        while (a <= -180) a += 360;
        net.connections_.push_back(Connection{ei.road, in_dir, ej.road, out_dir, n, a, classify_turn(a)});
      }
    }
  }

  // ---- lanes
  net.road_lane_begin_.reserve(3 * net.roads_.size());
  for (std::uint32_t r = 0; r < net.roads_.size(); ++r) {
    const Road& road = net.roads_[r];
    const double lw = road.lane_width_m();
    for (Direction d : {Direction::forward, Direction::backward}) {
      net.road_lane_begin_.push_back(static_cast<std::uint32_t>(net.road_lanes_.size()));
      std::vector<Enu> g = road.geometry;
      if (d == Direction::backward) std::reverse(g.begin(), g.end());
      for (int i = 0; i < road.lanes(d); ++i) {
        Lane lane;
        lane.road = r;
        lane.direction = d;
        lane.index = i;
        lane.width_m = lw;
        lane.offset_m = road.width_m / 2 - (i + 0.5) * lw;
        lane.geometry = offset_polyline(g, lane.offset_m);
        net.road_lanes_.push_back(static_cast<std::uint32_t>(net.lanes_.size()));
        net.lanes_.push_back(std::move(lane));
      }
    }
    net.road_lane_begin_.push_back(static_cast<std::uint32_t>(net.road_lanes_.size()));
    // layout per road: [fwd begin, bwd begin, end]; end of road r == fwd begin of road r+1
  }
  // Normalise to 3 entries per road: fwd begin, bwd begin, end.
  {
    std::vector<std::uint32_t> b;
    b.reserve(3 * net.roads_.size());
    for (size_t r = 0; r < net.roads_.size(); ++r) {
      b.push_back(net.road_lane_begin_[3 * r]);
      b.push_back(net.road_lane_begin_[3 * r + 1]);
      b.push_back(net.road_lane_begin_[3 * r + 2]);
    }
    net.road_lane_begin_ = std::move(b);
  }

  net.index_ = RoadNetwork::Index::build(net);
  return net;
}

}  // namespace kestrel::gis
