// Internal: bounded shortest-path distances between junction nodes for the map matcher's
// transitions. One Dijkstra per source node up to a distance bound; results are kept in a small
// direct-mapped cache, since consecutive observations on one road piece ask from the same node.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

class RouteCache {
 public:
  explicit RouteCache(const RoadNetwork& net);
  /// Shortest route length from node `from` to node `to` over allowed arcs, or a negative number
  /// when it is longer than `bound_m` (or there is none).
  double distance(std::uint32_t from, std::uint32_t to, double bound_m);

 private:
  struct Entry {
    std::uint32_t source = UINT32_MAX;
    double bound_m = -1;
    std::vector<std::pair<std::uint32_t, double>> settled;  // sorted by node
  };
  void run(Entry& e, std::uint32_t source, double bound_m);

  const RoadNetwork& net_;
  std::vector<Entry> cache_;
  std::vector<double> dist_;
  std::vector<std::uint32_t> touched_;
  std::vector<std::pair<double, std::uint32_t>> heap_;
};

}  // namespace kestrel::gis
