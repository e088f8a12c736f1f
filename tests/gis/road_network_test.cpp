// Road network model and queries on small GeoJSON fixtures: topology, crossings, turn classes,
// lanes, nearest road with heading filter, point in crossing, projection, lane estimate.
#include "kestrel/gis/road_network.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

using test::geojson_network;

class TJunction : public ::testing::Test {
 protected:
  void SetUp() override { net = geojson_network("tjunction.geojson", rep); }
  std::uint32_t road(const std::string& id) const { return *net.find_road(id); }
  Enu at(double lat, double lon) const { return net.to_local({lat, lon, 0}); }
  ImportReport rep;
  RoadNetwork net;
};

TEST_F(TJunction, ImportsRoadsWithTheirProperties) {
  ASSERT_EQ(net.roads().size(), 3u);  // "dot" is zero-length, "pt" is a Point
  EXPECT_EQ(rep.skipped, 2u);
  const Road& main = net.roads()[road("main")];
  EXPECT_EQ(main.name, "Main Street");
  EXPECT_EQ(main.road_class, "primary");
  EXPECT_EQ(main.lanes_forward, 1);
  EXPECT_EQ(main.lanes_backward, 1);
  EXPECT_NEAR(main.speed_limit_mps, 50 / 3.6, 1e-9);
  EXPECT_NEAR(main.length_m, 0.004 * 111320 * std::cos(58.4 * M_PI / 180), 1.0);
  const Road& side = net.roads()[road("side")];
  EXPECT_TRUE(side.oneway());
  EXPECT_EQ(side.lanes_backward, 0);
  const Road& stub = net.roads()[road("stub")];
  EXPECT_EQ(stub.lanes_forward, 2);
  EXPECT_EQ(stub.lanes_backward, 1);
  EXPECT_EQ(stub.geometry.size(), 2u);  // the repeated last vertex is dropped
  EXPECT_EQ(net.lanes().size(), 2u + 1u + 3u);
  EXPECT_NEAR(net.length_km(), (main.length_m + side.length_m + stub.length_m) / 1000, 1e-9);
}

TEST_F(TJunction, WarnsAboutSkippedFeaturesByName) {
  auto has = [&](const std::string& s) {
    return std::any_of(rep.messages.begin(), rep.messages.end(), [&](const std::string& m) { return m.find(s) != std::string::npos; });
  };
  EXPECT_TRUE(has("road dot: fewer than two distinct points"));
  EXPECT_TRUE(has("geometry Point not supported"));
}

TEST_F(TJunction, SplitsMainAtTheJunctionAndDerivesOneCrossing) {
  EXPECT_EQ(net.edges().size(), 4u);  // main twice, side, stub
  ASSERT_EQ(net.crossings().size(), 1u);
  const Crossing& c = net.crossings()[0];
  EXPECT_FALSE(c.explicit_area);
  EXPECT_EQ(c.id, "x0");
  Enu j = at(58.4, 15.602);
  EXPECT_NEAR(c.centre.e_m, j.e_m, 3.0);
  EXPECT_NEAR(c.centre.n_m, j.n_m, 3.0);
  EXPECT_EQ(net.crossing_at(j), 0);
  EXPECT_EQ(net.crossing_at({j.e_m + 2, j.n_m + 2, 0}), 0);
  EXPECT_EQ(net.crossing_at({j.e_m + 30, j.n_m, 0}), -1);
  EXPECT_EQ(net.crossing_at({j.e_m, j.n_m - 20, 0}), -1);
  // the end where main meets stub has only two road ends: no crossing
  EXPECT_EQ(net.crossing_at(at(58.4, 15.604)), -1);
}

TEST_F(TJunction, ConnectionsHaveTurnClasses) {
  const auto m = road("main"), s = road("side"), st = road("stub");
  auto find = [&](std::uint32_t from, Direction fd, std::uint32_t to, Direction td) -> const Connection* {
    for (const auto& c : net.connections())
      if (c.from_road == from && c.from_direction == fd && c.to_road == to && c.to_direction == td &&
          net.nodes()[c.node].crossing == 0)
        return &c;
    return nullptr;
  };
  auto east_north = find(m, Direction::forward, s, Direction::forward);
  ASSERT_NE(east_north, nullptr);
  EXPECT_EQ(east_north->turn, Turn::left);
  EXPECT_NEAR(east_north->turn_deg, -90, 1);
  auto west_north = find(m, Direction::backward, s, Direction::forward);
  ASSERT_NE(west_north, nullptr);
  EXPECT_EQ(west_north->turn, Turn::right);
  auto straight = find(m, Direction::forward, m, Direction::forward);
  ASSERT_NE(straight, nullptr);
  EXPECT_EQ(straight->turn, Turn::straight);
  // side is one-way away from the junction: nothing arrives from it
  EXPECT_EQ(find(s, Direction::backward, m, Direction::forward), nullptr);
  EXPECT_EQ(classify_turn(175), Turn::u_turn);
  EXPECT_EQ(classify_turn(-151), Turn::u_turn);
  (void)st;
}

TEST_F(TJunction, NearestRoadGivesDirectionOffsetAndLane) {
  // 3 m south of main, 30 m from its west end: right of eastward travel
  Enu w = at(58.4, 15.6);
  Enu p{w.e_m + 30, w.n_m - 3, 0};
  auto hit = net.nearest_road(p, 20);
  ASSERT_TRUE(hit);
  EXPECT_EQ(net.roads()[hit->road].id, "main");
  EXPECT_EQ(hit->direction, Direction::forward);
  EXPECT_NEAR(hit->offset_m, 3, 0.05);
  EXPECT_NEAR(hit->s_m, 30, 0.1);
  EXPECT_NEAR(hit->heading_deg, 90, 0.5);
  EXPECT_EQ(net.lane_estimate(hit->road, hit->direction, hit->offset_m), 0);
  // heading west: the same point is left of travel on the backward direction
  auto west = net.nearest_road(p, 20, HeadingFilter{270, 30});
  ASSERT_TRUE(west);
  EXPECT_EQ(west->direction, Direction::backward);
  EXPECT_NEAR(west->offset_m, -3, 0.05);
  // heading north matches nothing near main except... nothing within 20 m
  EXPECT_FALSE(net.nearest_road(p, 20, HeadingFilter{0, 30}));
  EXPECT_FALSE(net.nearest_road(p, 2.5));
  EXPECT_FALSE(net.nearest_road({1e6, 1e6, 0}, 50));
  EXPECT_FALSE(net.nearest_road({std::nan(""), 0, 0}, 50));
}

TEST_F(TJunction, OneWayRoadOnlyMatchesItsDirection) {
  Enu j = at(58.401, 15.602);
  auto north = net.nearest_road({j.e_m + 1, j.n_m, 0}, 10, HeadingFilter{0, 20});
  ASSERT_TRUE(north);
  EXPECT_EQ(net.roads()[north->road].id, "side");
  EXPECT_FALSE(net.nearest_road({j.e_m + 1, j.n_m, 0}, 10, HeadingFilter{180, 20}));
  std::vector<RoadHit> hits;
  net.roads_within({j.e_m + 1, j.n_m, 0}, 10, hits);
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].direction, Direction::forward);
}

// A road one-way against its geometry (lanes_forward 0) is a hit only backward, also into a fresh
// vector, which grows while the directions are expanded (found by the GeoJSON fuzzer under ASan: the
// forward hit was marked for removal through a reference the growth had left dangling, so it stayed).
TEST(RoadQueries, BackwardOnlyRoadIsHitOnlyBackward) {
  const char* text = R"({"type":"FeatureCollection","features":[
    {"type":"Feature","properties":{"id":"back","lanes_forward":0,"lanes_backward":1},
     "geometry":{"type":"LineString","coordinates":[[15.6,58.4],[15.602,58.4]]}}]})";
  ImportReport rep;
  RoadNetworkBuilder b;
  read_geojson_text(text, "back.geojson", b, rep);
  const RoadNetwork net = std::move(b).build(rep);
  const Enu p = net.to_local({58.40002, 15.601, 0});
  std::vector<RoadHit> hits;
  net.roads_within(p, 10, hits);
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].direction, Direction::backward);
  std::vector<RoadHit> edges;
  net.edges_within(p, 10, edges);
  ASSERT_EQ(edges.size(), 1u);
  EXPECT_EQ(edges[0].direction, Direction::backward);
}

TEST_F(TJunction, RoadsWithinListsBothDirectionsSortedByDistance) {
  Enu j = at(58.4, 15.602);
  std::vector<RoadHit> hits;
  net.roads_within({j.e_m + 10, j.n_m + 4, 0}, 30, hits);
  ASSERT_GE(hits.size(), 3u);
  for (size_t i = 1; i < hits.size(); ++i) EXPECT_LE(hits[i - 1].distance_m, hits[i].distance_m);
  EXPECT_EQ(net.roads()[hits[0].road].id, "main");
  std::vector<RoadHit> edges;
  net.edges_within({j.e_m + 1, j.n_m + 4, 0}, 30, edges);
  // main's two pieces around the junction, both directions, and side
  EXPECT_EQ(std::count_if(edges.begin(), edges.end(), [&](const RoadHit& h) { return h.road == road("main"); }), 4);
}

TEST_F(TJunction, LaneEstimateOnAMultiLaneRoad) {
  const auto st = road("stub");
  const Road& r = net.roads()[st];
  const double lw = r.lane_width_m();  // 9 m / 3 lanes
  EXPECT_NEAR(lw, 3.0, 1e-9);
  // forward lanes occupy the right 2 * lw: lane 0 at offset w/2 - lw/2 = 3, lane 1 at 0
  EXPECT_EQ(net.lane_estimate(st, Direction::forward, 3.0), 0);
  EXPECT_EQ(net.lane_estimate(st, Direction::forward, 0.2), 1);
  EXPECT_EQ(net.lane_estimate(st, Direction::forward, -9), 1);  // clamped
  EXPECT_EQ(net.lane_estimate(st, Direction::backward, 3.0), 0);
  auto lanes = net.lanes_of(st, Direction::forward);
  ASSERT_EQ(lanes.size(), 2u);
  EXPECT_NEAR(net.lanes()[lanes[0]].offset_m, 3.0, 1e-9);
  EXPECT_NEAR(net.lanes()[lanes[1]].offset_m, 0.0, 1e-9);
  // lane 0 forward lies 3 m right (south) of the eastward geometry
  const Lane& l0 = net.lanes()[lanes[0]];
  EXPECT_NEAR(l0.geometry[0].n_m, r.geometry[0].n_m - 3, 0.01);
  auto lh = net.nearest_lane({r.geometry[0].e_m + 20, r.geometry[0].n_m - 2.8, 0}, 10);
  ASSERT_TRUE(lh);
  EXPECT_EQ(lh->lane, 0);
}

TEST_F(TJunction, ProjectAndPointAt) {
  const auto m = road("main");
  Enu w = at(58.4, 15.6);
  auto pr = net.project(m, {w.e_m + 50, w.n_m + 2, 0}, Direction::backward);
  EXPECT_NEAR(pr.s_m, 50, 0.1);
  EXPECT_NEAR(pr.offset_m, 2, 0.05);  // north is right of westward travel
  Enu q = net.point_at(m, 50);
  EXPECT_NEAR(q.e_m, w.e_m + 50, 0.1);
  EXPECT_LT(net.edges()[net.edge_at(m, 50)].s_end_m, 120);
  EXPECT_GT(net.edges()[net.edge_at(m, 150)].s_begin_m, 100);
}

TEST(ExplicitCrossing, PolygonReplacesTheDerivedOne) {
  ImportReport rep;
  auto net = geojson_network("explicit_crossing.geojson", rep);
  ASSERT_EQ(net.crossings().size(), 1u);
  EXPECT_EQ(net.crossings()[0].id, "plaza");
  EXPECT_TRUE(net.crossings()[0].explicit_area);
  EXPECT_EQ(net.crossings()[0].nodes.size(), 1u);
  EXPECT_EQ(net.crossing_at(net.to_local({58.4, 15.602, 0})), 0);
  EXPECT_EQ(net.crossing_at(net.to_local({58.4, 15.6025, 0})), -1);
}

TEST(TwinRoads, OppositeOneWaysDoNotMakeEveryVertexAJunction) {
  // a two-way street given as two one-way roads with opposite geometry (as OSMnx/FMM networks are)
  const char* text = R"({"type":"FeatureCollection","features":[
    {"type":"Feature","properties":{"id":"e1","oneway":true},"geometry":{"type":"LineString","coordinates":[[18.0,59.0],[18.001,59.0],[18.002,59.0]]}},
    {"type":"Feature","properties":{"id":"e2","oneway":true},"geometry":{"type":"LineString","coordinates":[[18.002,59.0],[18.001,59.0],[18.0,59.0]]}}]})";
  RoadNetworkBuilder b;
  ImportReport rep;
  read_geojson_text(text, "twin", b, rep);
  auto net = std::move(b).build(rep);
  EXPECT_EQ(net.edges().size(), 2u);
  EXPECT_EQ(net.nodes().size(), 2u);
  EXPECT_TRUE(net.crossings().empty());
}

}  // namespace
}  // namespace kestrel::gis
