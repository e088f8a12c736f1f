// Bounded Dijkstra with a direct-mapped cache of settled sets (see route_cache.hpp).
#include "route_cache.hpp"

#include <algorithm>
#include <limits>

namespace kestrel::gis {

namespace {
constexpr size_t kCacheSize = 4096;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

RouteCache::RouteCache(const RoadNetwork& net)
    : net_(net), cache_(kCacheSize), dist_(net.nodes().size(), kInf) {}

void RouteCache::run(Entry& e, std::uint32_t source, double bound_m) {
  e.source = source;
  e.bound_m = bound_m;
  e.settled.clear();
  auto cmp = [](const auto& a, const auto& b) { return a.first > b.first; };
  heap_.clear();
  dist_[source] = 0;
  touched_.push_back(source);
  heap_.push_back({0.0, source});
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), cmp);
    auto [d, n] = heap_.back();
    heap_.pop_back();
    if (d > dist_[n]) continue;
    e.settled.emplace_back(n, d);
    for (const Arc& a : net_.arcs_from(n)) {
      const double nd = d + a.length_m;
      if (nd > bound_m || nd >= dist_[a.to_node]) continue;
      if (dist_[a.to_node] == kInf) touched_.push_back(a.to_node);
      dist_[a.to_node] = nd;
      heap_.push_back({nd, a.to_node});
      std::push_heap(heap_.begin(), heap_.end(), cmp);
    }
  }
  for (auto t : touched_) dist_[t] = kInf;
  touched_.clear();
  std::sort(e.settled.begin(), e.settled.end());
}

double RouteCache::distance(std::uint32_t from, std::uint32_t to, double bound_m) {
  if (from == to) return 0;
  if (from >= dist_.size() || to >= dist_.size()) return -1;
  Entry& e = cache_[(from * 2654435761u) % kCacheSize];
  if (e.source != from || e.bound_m < bound_m) run(e, from, std::max(bound_m, e.source == from ? 2 * e.bound_m : bound_m));
  auto it = std::lower_bound(e.settled.begin(), e.settled.end(), std::make_pair(to, -kInf));
  if (it == e.settled.end() || it->first != to || it->second > bound_m) return -1;
  return it->second;
}

}  // namespace kestrel::gis
