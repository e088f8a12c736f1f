// RoadNetwork: accessors, the spatial grid index and the run-time queries (nearest road/lane,
// point in crossing, projection onto a road, lane estimate).
#include "kestrel/gis/road_network.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spatial_index.hpp"

namespace kestrel::gis {

std::string_view to_string(Direction d) { return d == Direction::forward ? "forward" : "backward"; }

std::string_view to_string(Turn t) {
  switch (t) {
    case Turn::straight: return "straight";
    case Turn::right: return "right";
    case Turn::left: return "left";
    case Turn::u_turn: return "u_turn";
  }
  return "straight";
}

Turn classify_turn(double a) {
  if (std::abs(a) <= 30) return Turn::straight;
  if (a > 30 && a <= 150) return Turn::right;
  if (a < -30 && a >= -150) return Turn::left;
  return Turn::u_turn;
}

double Road::lane_width_m() const {
  int n = lanes_forward + lanes_backward;
  return n > 0 ? width_m / n : width_m;
}

void ImportReport::warn(std::string message) {
  ++warnings;
  if (messages.size() < 100) messages.push_back(std::move(message));
}

double heading_of(double de, double dn) {
  double h = std::atan2(de, dn) * 180.0 / std::numbers::pi;
  if (h < 0) h += 360.0;
  if (h >= 360.0) h -= 360.0;
  return h;
}

double heading_difference(double a, double b) {
  double d = std::fmod(std::abs(a - b), 360.0);
  return d > 180.0 ? 360.0 - d : d;
}

bool point_in_polygon(const std::vector<Enu>& ring, double x, double y) {
  bool inside = false;
  const size_t n = ring.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const double xi = ring[i].e_m, yi = ring[i].n_m, xj = ring[j].e_m, yj = ring[j].n_m;
    if (((yi > y) != (yj > y)) && (x < (xj - xi) * (y - yi) / (yj - yi) + xi)) inside = !inside;
  }
  return inside;
}

// ---------------------------------------------------------------- index

int RoadNetwork::Index::Grid::cx(double x) const {
  return std::clamp(static_cast<int>(std::floor((x - min_x) / cell_m)), 0, nx - 1);
}
int RoadNetwork::Index::Grid::cy(double y) const {
  return std::clamp(static_cast<int>(std::floor((y - min_y) / cell_m)), 0, ny - 1);
}

namespace {

struct Box {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void add(double x, double y) {
    x0 = std::min(x0, x); y0 = std::min(y0, y); x1 = std::max(x1, x); y1 = std::max(y1, y);
  }
};

// Fills a grid from boxes; the cell size is chosen so the grid stays below ~4M cells.
void fill_grid(RoadNetwork::Index::Grid& g, const std::vector<Box>& boxes, double cell_m) {
  Box all;
  for (const auto& b : boxes) { all.add(b.x0, b.y0); all.add(b.x1, b.y1); }
  if (boxes.empty()) all = {0, 0, 1, 1};
  double w = all.x1 - all.x0 + 1, h = all.y1 - all.y0 + 1;
  while ((w / cell_m) * (h / cell_m) > 4.0e6) cell_m *= 2;
  g.min_x = all.x0; g.min_y = all.y0; g.cell_m = cell_m;
  g.nx = std::max(1, static_cast<int>(std::ceil(w / cell_m)));
  g.ny = std::max(1, static_cast<int>(std::ceil(h / cell_m)));
  std::vector<std::uint32_t> counts(static_cast<size_t>(g.nx) * g.ny + 1, 0);
  auto for_cells = [&](const Box& b, auto&& fn) {
    int x0 = g.cx(b.x0), x1 = g.cx(b.x1), y0 = g.cy(b.y0), y1 = g.cy(b.y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) fn(static_cast<size_t>(y) * g.nx + x);
  };
  for (const auto& b : boxes) for_cells(b, [&](size_t c) { ++counts[c]; });
  g.begin.assign(counts.size(), 0);
  std::uint32_t acc = 0;
  for (size_t c = 0; c + 1 < counts.size(); ++c) { g.begin[c] = acc; acc += counts[c]; }
  g.begin.back() = acc;
  g.items.assign(acc, 0);
  std::vector<std::uint32_t> fill(g.begin.begin(), g.begin.end() - 1);
  for (std::uint32_t i = 0; i < boxes.size(); ++i) for_cells(boxes[i], [&](size_t c) { g.items[fill[c]++] = i; });
}

}  // namespace

std::unique_ptr<RoadNetwork::Index> RoadNetwork::Index::build(const RoadNetwork& net) {
  auto ix = std::make_unique<Index>();
  std::vector<Box> boxes;
  for (std::uint32_t r = 0; r < net.roads_.size(); ++r) {
    const Road& road = net.roads_[r];
    ix->road_by_id.emplace(road.id, r);
    std::uint32_t e = net.road_edge_begin_[r];
    for (size_t k = 0; k + 1 < road.geometry.size(); ++k) {
      while (e + 1 < net.road_edge_begin_[r + 1] && net.edges_[e].last_vertex <= k) ++e;
      const Enu& a = road.geometry[k];
      const Enu& b = road.geometry[k + 1];
      Segment s{};
      s.ax = a.e_m; s.ay = a.n_m; s.dx = b.e_m - a.e_m; s.dy = b.n_m - a.n_m;
      double l2 = s.dx * s.dx + s.dy * s.dy;
      s.len = std::sqrt(l2);
      s.inv_len2 = l2 > 0 ? 1.0 / l2 : 0.0;
      s.s0 = road.s_m[k];
      s.road = r;
      s.edge = e;
      s.heading_deg = heading_of(s.dx, s.dy);
      ix->segments.push_back(s);
      Box bx;
      bx.add(a.e_m, a.n_m);
      bx.add(b.e_m, b.n_m);
      boxes.push_back(bx);
    }
  }
  fill_grid(ix->segment_grid, boxes, 25.0);
  std::vector<Box> cboxes;
  for (const auto& c : net.crossings_) {
    Box bx;
    for (const auto& p : c.polygon) bx.add(p.e_m, p.n_m);
    if (c.polygon.empty()) bx.add(c.centre.e_m, c.centre.n_m);
    cboxes.push_back(bx);
  }
  fill_grid(ix->crossing_grid, cboxes, 25.0);
  return ix;
}

// ---------------------------------------------------------------- network

RoadNetwork::RoadNetwork() : frame_(std::make_unique<LocalFrame>(LatLonAlt{})) {}
RoadNetwork::~RoadNetwork() = default;
RoadNetwork::RoadNetwork(RoadNetwork&&) noexcept = default;
RoadNetwork& RoadNetwork::operator=(RoadNetwork&&) noexcept = default;

const LocalFrame& RoadNetwork::frame() const { return *frame_; }

std::span<const Arc> RoadNetwork::arcs_from(std::uint32_t node) const {
  if (node + 1 >= arc_begin_.size()) return {};
  return {arcs_.data() + arc_begin_[node], arcs_.data() + arc_begin_[node + 1]};
}

std::optional<std::uint32_t> RoadNetwork::find_road(std::string_view id) const {
  if (!index_) return std::nullopt;
  auto it = index_->road_by_id.find(std::string(id));
  if (it == index_->road_by_id.end()) return std::nullopt;
  return it->second;
}

double RoadNetwork::length_km() const {
  double m = 0;
  for (const auto& r : roads_) m += r.length_m;
  return m / 1000.0;
}

std::span<const std::uint32_t> RoadNetwork::lanes_of(std::uint32_t road, Direction d) const {
  if (road >= roads_.size()) return {};
  const std::uint32_t* base = road_lanes_.data();
  size_t b = road_lane_begin_[3 * road + (d == Direction::forward ? 0 : 1)];
  size_t e = road_lane_begin_[3 * road + (d == Direction::forward ? 1 : 2)];
  return {base + b, base + e};
}

Enu RoadNetwork::to_local(const LatLonAlt& p) const {
  Enu v = frame_->to_enu(p);
  return v;
}
LatLonAlt RoadNetwork::to_wgs84(const Enu& p) const { return frame_->to_geodetic(p); }

namespace {

// Closest point of one segment to (x, y): fills a forward-direction hit.
inline void segment_hit(const RoadNetwork::Index::Segment& s, double x, double y, double& dist2,
                        double& s_m, double& offset) {
  const double vx = x - s.ax, vy = y - s.ay;
  double t = (vx * s.dx + vy * s.dy) * s.inv_len2;
  t = std::clamp(t, 0.0, 1.0);
  const double px = s.ax + t * s.dx - x, py = s.ay + t * s.dy - y;
  dist2 = px * px + py * py;
  s_m = s.s0 + t * s.len;
  offset = s.len > 0 ? (s.dy * vx - s.dx * vy) / s.len : 0.0;  // right of the forward direction
}

// Calls f(segment, dist2, s_m, offset) for every indexed segment in the grid cells that a circle of
// radius_m around (x, y) touches (f filters by distance).
template <class F>
void scan_segments(const RoadNetwork::Index& index, double x, double y, double radius_m, F&& f) {
  const auto& g = index.segment_grid;
  if (x + radius_m < g.min_x || y + radius_m < g.min_y || x - radius_m > g.min_x + g.nx * g.cell_m ||
      y - radius_m > g.min_y + g.ny * g.cell_m)
    return;
  const int x0 = g.cx(x - radius_m), x1 = g.cx(x + radius_m);
  const int y0 = g.cy(y - radius_m), y1 = g.cy(y + radius_m);
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      const size_t c = static_cast<size_t>(cy) * g.nx + cx;
      for (std::uint32_t k = g.begin[c]; k < g.begin[c + 1]; ++k) {
        const auto& seg = index.segments[g.items[k]];
        double d2, sm, off;
        segment_hit(seg, x, y, d2, sm, off);
        f(seg, d2, sm, off);
      }
    }
  }
}

}  // namespace

void RoadNetwork::hits_within(const Enu& p, double radius_m, std::vector<RoadHit>& out,
                              std::optional<HeadingFilter> filter, bool per_edge) const {
  out.clear();
  if (!index_ || !(radius_m > 0) || !std::isfinite(p.e_m) || !std::isfinite(p.n_m)) return;
  const double r2 = radius_m * radius_m;
  // Best point per road: kept in `out` (forward direction) during the scan, distance^2 in distance_m.
  scan_segments(*index_, p.e_m, p.n_m, radius_m, [&](const Index::Segment& s, double d2, double sm, double off) {
    if (d2 > r2) return;
    auto it = per_edge ? std::find_if(out.begin(), out.end(), [&](const RoadHit& h) { return h.edge == s.edge; })
                       : std::find_if(out.begin(), out.end(), [&](const RoadHit& h) { return h.road == s.road; });
    if (it == out.end()) {
      out.push_back(RoadHit{s.road, s.edge, Direction::forward, sm, off, d2, s.heading_deg});
    } else if (d2 < it->distance_m) {
      *it = RoadHit{s.road, s.edge, Direction::forward, sm, off, d2, s.heading_deg};
    }
  });
  // Expand into allowed directions, apply the heading filter.
  const size_t n = out.size();
  out.reserve(2 * n);  // push_back below must not move the hit `h` refers to
  for (size_t i = 0; i < n; ++i) {
    RoadHit& h = out[i];
    h.distance_m = std::sqrt(h.distance_m);
    const Road& road = roads_[h.road];
    RoadHit back = h;
    back.direction = Direction::backward;
    back.offset_m = -h.offset_m;
    back.s_m = h.s_m;
    back.heading_deg = std::fmod(h.heading_deg + 180.0, 360.0);
    bool keep_fwd = road.allows(Direction::forward) &&
                    (!filter || heading_difference(h.heading_deg, filter->heading_deg) <= filter->tolerance_deg);
    bool keep_bwd = road.allows(Direction::backward) &&
                    (!filter || heading_difference(back.heading_deg, filter->heading_deg) <= filter->tolerance_deg);
    if (!keep_fwd) h.distance_m = -1;  // marked for removal
    if (keep_bwd) out.push_back(back);
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const RoadHit& h) { return h.distance_m < 0; }), out.end());
  std::sort(out.begin(), out.end(), [](const RoadHit& a, const RoadHit& b) {
    if (a.distance_m != b.distance_m) return a.distance_m < b.distance_m;
    if (a.edge != b.edge) return a.edge < b.edge;
    return a.direction < b.direction;
  });
}

void RoadNetwork::roads_within(const Enu& p, double radius_m, std::vector<RoadHit>& out,
                               std::optional<HeadingFilter> filter) const {
  hits_within(p, radius_m, out, filter, false);
}

void RoadNetwork::edges_within(const Enu& p, double radius_m, std::vector<RoadHit>& out,
                               std::optional<HeadingFilter> filter) const {
  hits_within(p, radius_m, out, filter, true);
}

std::optional<RoadHit> RoadNetwork::nearest_road(const Enu& p, double radius_m,
                                                 std::optional<HeadingFilter> filter) const {
  if (!index_ || !(radius_m > 0) || !std::isfinite(p.e_m) || !std::isfinite(p.n_m)) return std::nullopt;
  double best2 = radius_m * radius_m;
  std::optional<RoadHit> best;
  scan_segments(*index_, p.e_m, p.n_m, radius_m, [&](const Index::Segment& s, double d2, double sm, double off) {
    if (d2 > best2) return;
    const Road& road = roads_[s.road];
    Direction dir;
    double heading = s.heading_deg;
    if (filter) {
      const bool f = road.allows(Direction::forward) &&
                     heading_difference(s.heading_deg, filter->heading_deg) <= filter->tolerance_deg;
      const double hb = std::fmod(s.heading_deg + 180.0, 360.0);
      const bool b = road.allows(Direction::backward) &&
                     heading_difference(hb, filter->heading_deg) <= filter->tolerance_deg;
      if (!f && !b) return;
      dir = f ? Direction::forward : Direction::backward;
      if (!f) heading = hb;
    } else if (road.oneway()) {
      dir = road.allows(Direction::forward) ? Direction::forward : Direction::backward;
      if (dir == Direction::backward) heading = std::fmod(s.heading_deg + 180.0, 360.0);
    } else {
      dir = off >= 0 ? Direction::forward : Direction::backward;
      if (dir == Direction::backward) heading = std::fmod(s.heading_deg + 180.0, 360.0);
    }
    best2 = d2;
    best = RoadHit{s.road, s.edge, dir, sm, dir == Direction::forward ? off : -off, 0, heading};
  });
  if (best) best->distance_m = std::sqrt(best2);
  return best;
}

std::optional<LaneHit> RoadNetwork::nearest_lane(const Enu& p, double radius_m,
                                                 std::optional<HeadingFilter> filter) const {
  auto hit = nearest_road(p, radius_m, filter);
  if (!hit) return std::nullopt;
  LaneHit lh;
  lh.road = *hit;
  lh.lane = lane_estimate(hit->road, hit->direction, hit->offset_m);
  auto lanes = lanes_of(hit->road, hit->direction);
  if (lh.lane >= 0 && static_cast<size_t>(lh.lane) < lanes.size()) lh.lane_index = lanes[lh.lane];
  return lh;
}

int RoadNetwork::crossing_at(const Enu& p) const {
  if (!index_ || crossings_.empty() || !std::isfinite(p.e_m) || !std::isfinite(p.n_m)) return -1;
  const auto& g = index_->crossing_grid;
  if (p.e_m < g.min_x || p.n_m < g.min_y || p.e_m > g.min_x + g.nx * g.cell_m ||
      p.n_m > g.min_y + g.ny * g.cell_m)
    return -1;
  const size_t c = static_cast<size_t>(g.cy(p.n_m)) * g.nx + g.cx(p.e_m);
  for (std::uint32_t k = g.begin[c]; k < g.begin[c + 1]; ++k) {
    const auto& cr = crossings_[g.items[k]];
    if (cr.polygon.size() >= 3 && point_in_polygon(cr.polygon, p.e_m, p.n_m)) return static_cast<int>(g.items[k]);
  }
  return -1;
}

RoadHit RoadNetwork::project(std::uint32_t road, const Enu& p, Direction d) const {
  RoadHit best;
  best.road = road;
  best.direction = d;
  if (road >= roads_.size()) return best;
  const Road& r = roads_[road];
  double best2 = 1e300;
  for (size_t k = 0; k + 1 < r.geometry.size(); ++k) {
    Index::Segment s{};
    s.ax = r.geometry[k].e_m; s.ay = r.geometry[k].n_m;
    s.dx = r.geometry[k + 1].e_m - s.ax; s.dy = r.geometry[k + 1].n_m - s.ay;
    double l2 = s.dx * s.dx + s.dy * s.dy;
    s.len = std::sqrt(l2);
    s.inv_len2 = l2 > 0 ? 1 / l2 : 0;
    s.s0 = r.s_m[k];
    double d2, sm, off;
    segment_hit(s, p.e_m, p.n_m, d2, sm, off);
    if (d2 < best2) {
      best2 = d2;
      best.s_m = sm;
      best.offset_m = d == Direction::forward ? off : -off;
      best.heading_deg = heading_of(s.dx, s.dy);
      if (d == Direction::backward) best.heading_deg = std::fmod(best.heading_deg + 180, 360);
    }
  }
  best.distance_m = std::sqrt(best2);
  best.edge = edge_at(road, best.s_m);
  return best;
}

int RoadNetwork::lane_estimate(std::uint32_t road, Direction d, double offset_m) const {
  if (road >= roads_.size()) return -1;
  const Road& r = roads_[road];
  const int n = r.lanes(d);
  if (n <= 0) return -1;
  if (!std::isfinite(offset_m)) return 0;
  const double lw = r.lane_width_m();
  const int i = static_cast<int>(std::floor((r.width_m / 2 - offset_m) / lw));
  return std::clamp(i, 0, n - 1);
}

Enu RoadNetwork::point_at(std::uint32_t road, double s_m) const {
  if (road >= roads_.size() || roads_[road].geometry.empty()) return {};
  const Road& r = roads_[road];
  s_m = std::clamp(s_m, 0.0, r.length_m);
  auto it = std::upper_bound(r.s_m.begin(), r.s_m.end(), s_m);
  size_t k = it == r.s_m.begin() ? 0 : static_cast<size_t>(it - r.s_m.begin()) - 1;
  if (k + 1 >= r.geometry.size()) return r.geometry.back();
  const double seg = r.s_m[k + 1] - r.s_m[k];
  const double t = seg > 0 ? (s_m - r.s_m[k]) / seg : 0;
  return {r.geometry[k].e_m + t * (r.geometry[k + 1].e_m - r.geometry[k].e_m),
          r.geometry[k].n_m + t * (r.geometry[k + 1].n_m - r.geometry[k].n_m), 0};
}

std::uint32_t RoadNetwork::edge_at(std::uint32_t road, double s_m) const {
  if (road + 1 >= road_edge_begin_.size()) return 0;
  std::uint32_t b = road_edge_begin_[road], e = road_edge_begin_[road + 1];
  for (std::uint32_t i = b; i < e; ++i)
    if (s_m <= edges_[i].s_end_m) return i;
  return e > b ? e - 1 : b;
}

}  // namespace kestrel::gis
