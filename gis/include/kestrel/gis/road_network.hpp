// The road network model and its run-time queries. A `RoadNetwork` is immutable once built: roads
// (name, class, lanes per direction, speed limit, width) with geometry in WGS84 and in local metres
// around the network's own origin, directed lanes, crossings (junction areas), the routing graph
// (junction nodes and the road pieces between them) and topology (which road continues into which,
// with its turn class). An in-memory grid index answers nearest-road/lane, point-in-crossing and
// along-road queries in about a microsecond. Load one from `.sqlite`, `.osm`, `.osm.pbf`/`.pbf`
// or `.geojson` with `load_road_network`; build one from raw roads with `RoadNetworkBuilder`
// (road_network_builder.hpp). Traffic is right-hand: forward lanes lie right of the geometry.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/geodesy.hpp"

namespace kestrel::gis {

/// Loading error: bad file, bad content, unsupported schema. The message names the file, the line or
/// feature (id and index) and what was expected. An InputError: the CLI's one catch (exit 2).
struct GisError : core::InputError {
  explicit GisError(const std::string& message) : core::InputError("", message) {}
  const char* what() const noexcept override { return expected.c_str(); }  // the message as given
};

/// Direction of travel relative to the order of a road's coordinates.
enum class Direction : std::uint8_t { forward, backward };
std::string_view to_string(Direction d);
inline Direction opposite(Direction d) {
  return d == Direction::forward ? Direction::backward : Direction::forward;
}

/// Turn class of a connection, from its signed turn angle (see `Connection::turn_deg`).
enum class Turn : std::uint8_t { straight, right, left, u_turn };
std::string_view to_string(Turn t);
/// |a| <= 30 straight, 30 < a <= 150 right, -150 <= a < -30 left, otherwise u_turn.
Turn classify_turn(double turn_deg);

/// A road as imported: one OSM way or one GeoJSON LineString feature.
struct Road {
  std::string id;          ///< GeoJSON `id` or the OSM way id in decimal
  std::string name;        ///< may be empty
  std::string road_class;  ///< OSM `highway` value ("primary", "residential", ...), "road" if unknown
  int lanes_forward = 1;   ///< lanes in the direction of the coordinates (0: one-way backward)
  int lanes_backward = 1;  ///< lanes against it (0: one-way forward)
  double speed_limit_mps = 13.9;
  double width_m = 7.0;   ///< carriageway width, both directions
  bool roundabout = false;
  std::vector<LatLonAlt> geometry_wgs84;
  std::vector<Enu> geometry;    ///< local metres (u = 0), same vertices as geometry_wgs84
  std::vector<double> s_m;      ///< along-road distance at each vertex; s_m.front() == 0
  double length_m = 0;

  bool oneway() const { return lanes_forward == 0 || lanes_backward == 0; }
  bool allows(Direction d) const { return lanes(d) > 0; }
  int lanes(Direction d) const { return d == Direction::forward ? lanes_forward : lanes_backward; }
  /// Width of one lane: width_m / total lanes.
  double lane_width_m() const;
};

/// A directed lane. `index` 0 is the rightmost (kerb-side) lane in the direction of travel.
struct Lane {
  std::uint32_t road = 0;
  Direction direction = Direction::forward;
  int index = 0;
  double offset_m = 0;  ///< centre of the lane from the road's geometry, positive right of travel
  double width_m = 0;
  std::vector<Enu> geometry;  ///< centre line in the direction of travel, local metres
};

/// A junction area where three or more road ends meet (or given explicitly as a polygon).
struct Crossing {
  std::string id;              ///< explicit feature id, or "x<N>" for crossings derived from topology
  bool explicit_area = false;  ///< true when given as a polygon by the input
  std::vector<LatLonAlt> polygon_wgs84;  ///< closed ring is implied (last != first)
  std::vector<Enu> polygon;              ///< the same ring in local metres
  std::vector<std::uint32_t> nodes;      ///< junction nodes inside
  Enu centre;
};

/// A junction node of the routing graph: a road end, or a vertex shared by several roads.
struct Node {
  std::int64_t key = 0;  ///< OSM node id, or a key derived from the coordinates (GeoJSON)
  LatLonAlt position;
  Enu local;
  int crossing = -1;  ///< index into crossings(), -1 when none
};

/// A piece of a road between two consecutive junction nodes, the unit of routing.
struct Edge {
  std::uint32_t road = 0;
  std::uint32_t from_node = 0;  ///< node at s_begin_m
  std::uint32_t to_node = 0;    ///< node at s_end_m
  std::uint32_t first_vertex = 0, last_vertex = 0;  ///< vertex range in the road's geometry
  double s_begin_m = 0, s_end_m = 0;
  double length_m() const { return s_end_m - s_begin_m; }
};

/// A directed way out of a node: travel edge `edge` in direction `direction` to `to_node`.
struct Arc {
  std::uint32_t edge = 0;
  Direction direction = Direction::forward;
  std::uint32_t to_node = 0;
  double length_m = 0;
};

/// Topology: at `node`, traffic on `from_road` travelling `from_direction` may continue onto
/// `to_road` travelling `to_direction`. turn_deg is signed, positive to the right, in (-180, 180].
struct Connection {
  std::uint32_t from_road = 0;
  Direction from_direction = Direction::forward;
  std::uint32_t to_road = 0;
  Direction to_direction = Direction::forward;
  std::uint32_t node = 0;
  double turn_deg = 0;
  Turn turn = Turn::straight;
};

/// Where a point lies relative to a road.
struct RoadHit {
  std::uint32_t road = 0;
  std::uint32_t edge = 0;
  Direction direction = Direction::forward;  ///< travel direction assumed (see nearest_road)
  double s_m = 0;         ///< along-road position of the closest point (from the first vertex)
  double offset_m = 0;    ///< signed lateral offset, positive right of `direction`
  double distance_m = 0;  ///< |offset| for interior points; distance to the end beyond the ends
  double heading_deg = 0; ///< road heading at s_m in `direction`, clockwise from north, [0, 360)
};

/// A heading filter: keep road directions within `tolerance_deg` of `heading_deg`.
struct HeadingFilter {
  double heading_deg = 0;
  double tolerance_deg = 45;
};

/// Which lane a point is in.
struct LaneHit {
  RoadHit road;
  int lane = -1;                 ///< index into the direction's lanes, 0 = rightmost; -1 if none
  std::uint32_t lane_index = 0;  ///< index into RoadNetwork::lanes()
};

/// Counts from building or loading a network, with the first warnings in words.
struct ImportReport {
  std::size_t roads = 0;
  std::size_t skipped = 0;   ///< features/ways not imported (each one counted warning)
  std::size_t warnings = 0;  ///< all warnings, including skipped ones
  std::vector<std::string> messages;  ///< at most the first 100 warnings
  void warn(std::string message);
};

class RoadNetwork {
 public:
  RoadNetwork();
  ~RoadNetwork();
  RoadNetwork(RoadNetwork&&) noexcept;
  RoadNetwork& operator=(RoadNetwork&&) noexcept;
  RoadNetwork(const RoadNetwork&) = delete;
  RoadNetwork& operator=(const RoadNetwork&) = delete;

  const LocalFrame& frame() const;
  std::span<const Road> roads() const { return roads_; }
  std::span<const Lane> lanes() const { return lanes_; }
  std::span<const Crossing> crossings() const { return crossings_; }
  std::span<const Node> nodes() const { return nodes_; }
  std::span<const Edge> edges() const { return edges_; }
  std::span<const Connection> connections() const { return connections_; }
  /// Arcs out of a node (respecting one-way roads).
  std::span<const Arc> arcs_from(std::uint32_t node) const;
  /// Index of the road with this id, or nullopt.
  std::optional<std::uint32_t> find_road(std::string_view id) const;
  /// Total length of all roads in kilometres.
  double length_km() const;
  /// Lanes of one road direction, rightmost first (indices into lanes()).
  std::span<const std::uint32_t> lanes_of(std::uint32_t road, Direction d) const;

  Enu to_local(const LatLonAlt& p) const;
  LatLonAlt to_wgs84(const Enu& p) const;

  // ---- queries; all are thread-safe and allocation-free unless they fill a vector ----

  /// The closest road within radius_m of p (local metres). With a filter, only road directions whose
  /// heading is within tolerance count, and `direction` is the matching one; without it, a one-way
  /// road gets its allowed direction and a two-way road the direction whose right side p is on.
  std::optional<RoadHit> nearest_road(const Enu& p, double radius_m,
                                      std::optional<HeadingFilter> filter = std::nullopt) const;
  /// All roads within radius_m (one hit per road and allowed direction; the closest point of each),
  /// sorted by distance. `out` is cleared first.
  void roads_within(const Enu& p, double radius_m, std::vector<RoadHit>& out,
                    std::optional<HeadingFilter> filter = std::nullopt) const;
  /// The same with one hit per routing edge (road piece between junctions) and allowed direction:
  /// a road passing a junction gives a hit on each side of it.
  void edges_within(const Enu& p, double radius_m, std::vector<RoadHit>& out,
                    std::optional<HeadingFilter> filter = std::nullopt) const;
  /// The nearest road with a lane estimate (see lane_estimate).
  std::optional<LaneHit> nearest_lane(const Enu& p, double radius_m,
                                      std::optional<HeadingFilter> filter = std::nullopt) const;
  /// Index of the crossing containing p, or -1.
  int crossing_at(const Enu& p) const;
  /// Along-road position and lateral offset (positive right of `d`) of p on one road.
  RoadHit project(std::uint32_t road, const Enu& p, Direction d = Direction::forward) const;
  /// Lane index (0 = rightmost) for a lateral offset from the road geometry, positive right of `d`;
  /// clamped to the direction's lanes; -1 when the road has no lane in `d`.
  int lane_estimate(std::uint32_t road, Direction d, double offset_m) const;
  /// Point at along-road position s_m (clamped to [0, length]) in local metres.
  Enu point_at(std::uint32_t road, double s_m) const;
  /// Edge of `road` that contains along-road position s_m.
  std::uint32_t edge_at(std::uint32_t road, double s_m) const;

  struct Index;  ///< internal (gis/src/spatial_index.hpp)

 private:
  friend class RoadNetworkBuilder;
  void hits_within(const Enu& p, double radius_m, std::vector<RoadHit>& out, std::optional<HeadingFilter> filter,
                   bool per_edge) const;
  std::unique_ptr<LocalFrame> frame_;
  std::vector<Road> roads_;
  std::vector<Lane> lanes_;
  std::vector<Crossing> crossings_;
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::vector<Connection> connections_;
  std::vector<std::uint32_t> arc_begin_;  // CSR over nodes
  std::vector<Arc> arcs_;
  std::vector<std::uint32_t> road_edge_begin_;  // CSR: edges of road r are [begin[r], begin[r+1])
  std::vector<std::uint32_t> road_lanes_;       // CSR payload: lanes per road, forward then backward
  std::vector<std::uint32_t> road_lane_begin_;  // 3 entries per road: fwd begin, bwd begin, end
  std::unique_ptr<Index> index_;
};

/// Load a network by file extension: `.sqlite`/`.db` (Kestrel store), `.osm` (OSM XML), `.osm.pbf`/
/// `.pbf`, `.geojson`/`.json`. Throws GisError naming the file and what is wrong. `report`, when
/// given, receives the import counts and warnings.
RoadNetwork load_road_network(const std::string& path, ImportReport* report = nullptr);

}  // namespace kestrel::gis
