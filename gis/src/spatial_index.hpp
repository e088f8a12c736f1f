// Internal: the in-memory grid index behind RoadNetwork's queries. Road segments and crossing
// bounding boxes are bucketed in a uniform grid over the network's local metres (CSR layout: one
// offsets array, one payload array), so a query touches a few cache lines per cell.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

struct RoadNetwork::Index {
  struct Segment {
    double ax, ay;     // start, local metres
    double dx, dy;     // end - start
    double inv_len2;   // 1 / |d|^2
    double len;
    double s0;         // along-road position of the start
    std::uint32_t road;
    std::uint32_t edge;
    double heading_deg;  // forward heading, clockwise from north
  };
  struct Grid {
    double min_x = 0, min_y = 0, cell_m = 1;
    int nx = 0, ny = 0;
    std::vector<std::uint32_t> begin;  // nx*ny + 1
    std::vector<std::uint32_t> items;
    int cx(double x) const;
    int cy(double y) const;
  };
  std::vector<Segment> segments;
  Grid segment_grid;
  Grid crossing_grid;
  std::unordered_map<std::string, std::uint32_t> road_by_id;

  static std::unique_ptr<Index> build(const RoadNetwork& net);
};

/// Heading in degrees clockwise from north of an ENU vector, in [0, 360).
double heading_of(double de, double dn);
/// Smallest absolute difference of two headings, [0, 180].
double heading_difference(double a_deg, double b_deg);
/// Point-in-polygon (even-odd) in local metres.
bool point_in_polygon(const std::vector<Enu>& ring, double x, double y);

}  // namespace kestrel::gis
