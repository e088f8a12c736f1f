// Importers: GeoJSON errors name the feature; OSM tags and defaults; the Monaco extracts import with
// the same counts as an independent libosmium pass over the same tags; malformed OSM is an error.
#include "kestrel/gis/import.hpp"

#include <gtest/gtest.h>

#include <osmium/handler.hpp>
#include <osmium/io/any_input.hpp>
#include <osmium/visitor.hpp>

#include <cstdlib>
#include <unordered_map>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

using test::fixture;
using test::shared;

std::string geojson_error(const std::string& text) {
  RoadNetworkBuilder b;
  ImportReport rep;
  try {
    read_geojson_text(text, "in.geojson", b, rep);
  } catch (const GisError& e) {
    return e.what();
  }
  return "";
}

TEST(GeoJson, ErrorsNameTheFeatureAndTheProblem) {
  EXPECT_NE(geojson_error("{\"type\":\"FeatureCollection\"}").find("without a \"features\" array"), std::string::npos);
  EXPECT_NE(geojson_error("[1,2]").find("expected a GeoJSON object"), std::string::npos);
  EXPECT_NE(geojson_error("{\"type\":\"Topology\"}").find("expected a FeatureCollection"), std::string::npos);
  const std::string nan_like = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"q"},
     "geometry":{"type":"LineString","coordinates":[[1,2],["x",3]]}}]})";
  EXPECT_NE(geojson_error(nan_like).find("feature #0 (id q): coordinate 1: expected a position"), std::string::npos);
  const std::string huge = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"h"},
     "geometry":{"type":"LineString","coordinates":[[1,2],[1e400,3]]}}]})";
  EXPECT_NE(geojson_error(huge), "");
  const std::string lanes = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"L","lanes":"many"},
     "geometry":{"type":"LineString","coordinates":[[1,2],[1.1,2]]}}]})";
  EXPECT_NE(geojson_error(lanes).find("(id L): property lanes: expected an integer"), std::string::npos);
  const std::string oneway = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"o","oneway":[1]},
     "geometry":{"type":"LineString","coordinates":[[1,2],[1.1,2]]}}]})";
  EXPECT_NE(geojson_error(oneway).find("property oneway: expected a boolean"), std::string::npos);
  const std::string bad_ring = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"c","kind":"crossing"},
     "geometry":{"type":"Polygon","coordinates":[[[1,2],[1.1,2],[1,2]]]}}]})";
  EXPECT_NE(geojson_error(bad_ring).find("(id c): crossing polygon needs"), std::string::npos);
}

TEST(GeoJson, FileErrorsNameFileAndLine) {
  RoadNetworkBuilder b;
  ImportReport rep;
  try {
    read_geojson_file(fixture("bad_syntax.geojson"), b, rep);
    FAIL() << "expected an error";
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_syntax.geojson:3: malformed JSON"), std::string::npos) << e.what();
  }
  try {
    read_geojson_file(fixture("bad_coordinate.geojson"), b, rep);
    FAIL() << "expected an error";
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("feature #1 (id r7): coordinate 1: coordinate out of range"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_geojson_file(fixture("missing.geojson"), b, rep), GisError);
}

TEST(GeoJson, ExportReadsBackToTheSameNetwork) {
  ImportReport rep;
  auto net = test::geojson_network("tjunction.geojson", rep);
  const std::string text = to_geojson(net);
  RoadNetworkBuilder b;
  ImportReport rep2;
  read_geojson_text(text, "export", b, rep2);
  auto again = std::move(b).build(rep2);
  ASSERT_EQ(again.roads().size(), net.roads().size());
  for (size_t i = 0; i < net.roads().size(); ++i) {
    EXPECT_EQ(again.roads()[i].id, net.roads()[i].id);
    EXPECT_EQ(again.roads()[i].lanes_forward, net.roads()[i].lanes_forward);
    EXPECT_EQ(again.roads()[i].lanes_backward, net.roads()[i].lanes_backward);
    EXPECT_NEAR(again.roads()[i].length_m, net.roads()[i].length_m, 1e-3);
    EXPECT_NEAR(again.roads()[i].width_m, net.roads()[i].width_m, 1e-9);
  }
  EXPECT_EQ(again.crossings().size(), net.crossings().size());
  EXPECT_EQ(rep2.warnings, 0u);
}

TEST(Osm, TagsAndDefaults) {
  RoadNetworkBuilder b;
  ImportReport rep;
  read_osm(fixture("tags.osm"), b, rep);
  auto net = std::move(b).build(rep);
  ASSERT_EQ(net.roads().size(), 5u);  // footway not a road, way 15 references a missing node
  EXPECT_EQ(rep.skipped, 1u);
  auto road = [&](const char* id) -> const Road& { return net.roads()[*net.find_road(id)]; };
  EXPECT_EQ(road("10").name, "Boulevard");
  EXPECT_EQ(road("10").lanes_forward, 2);
  EXPECT_EQ(road("10").lanes_backward, 2);
  EXPECT_NEAR(road("10").speed_limit_mps, 30 * 1.609344 / 3.6, 1e-9);
  EXPECT_NEAR(road("10").width_m, 4 * 3.5, 1e-9);
  EXPECT_EQ(road("11").lanes_forward, 0);  // oneway=-1
  EXPECT_EQ(road("11").lanes_backward, 1);
  EXPECT_EQ(road("12").lanes_forward, 2);
  EXPECT_EQ(road("12").lanes_backward, 0);
  EXPECT_NEAR(road("12").width_m, 8.5, 1e-9);
  EXPECT_EQ(road("13").lanes_backward, 0);  // motorway implies oneway
  EXPECT_EQ(road("13").lanes_forward, 2);
  EXPECT_NEAR(road("13").speed_limit_mps, 130 / 3.6, 1e-9);
  EXPECT_EQ(road("16").lanes_forward, 2);
  EXPECT_EQ(road("16").lanes_backward, 1);
  EXPECT_NEAR(road("16").speed_limit_mps, 50 / 3.6, 1e-9);  // "fast" -> default, with a warning
  EXPECT_GE(rep.warnings, 2u);
  // node 2 joins ways 10 (through), 11 and 12; node 5 the ends of 12, 13 and 16
  EXPECT_EQ(net.crossings().size(), 2u);
  EXPECT_GE(net.nodes()[net.crossings()[0].nodes[0]].crossing, 0);
}

TEST(Osm, MalformedXmlNamesFileAndLine) {
  RoadNetworkBuilder b;
  ImportReport rep;
  try {
    read_osm(fixture("malformed.osm"), b, rep);
    FAIL() << "expected an error";
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("malformed.osm:5:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("malformed OSM XML"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_osm(fixture("no-such-file.osm"), b, rep), GisError);
}

// Independent pass with libosmium over the same tags: vehicle highway ways (not area=yes), their
// lanes/oneway tags, and the nodes where three or more way ends meet.
struct Counts : osmium::handler::Handler {
  struct Tags {
    int lanes = -1;
    bool oneway_yes = false;
  };
  std::size_t ways = 0, short_ways = 0;
  std::unordered_map<std::string, Tags> tags;
  std::unordered_map<osmium::object_id_type, int> ends;
  void way(const osmium::Way& w) {
    const char* hw = w.tags()["highway"];
    if (!hw || !is_vehicle_highway(hw)) return;
    if (w.tags().has_tag("area", "yes")) return;
    if (w.nodes().size() < 2) { ++short_ways; return; }
    ++ways;
    Tags t;
    if (const char* l = w.tags()["lanes"]) t.lanes = std::atoi(l);
    t.oneway_yes = w.tags().has_tag("oneway", "yes");
    tags[std::to_string(w.id())] = t;
    const auto& nodes = w.nodes();
    for (size_t i = 0; i < nodes.size(); ++i) ends[nodes[i].ref()] += (i == 0 || i + 1 == nodes.size()) ? 1 : 2;
  }
};

void check_import_counts(const std::string& path) {
  Counts c;
  osmium::io::Reader reader(path, osmium::osm_entity_bits::way);
  osmium::apply(reader, c);
  reader.close();
  RoadNetworkBuilder b;
  ImportReport rep;
  read_osm(path, b, rep);
  auto net = std::move(b).build(rep);
  EXPECT_EQ(net.roads().size(), c.ways);
  EXPECT_EQ(rep.skipped, c.short_ways);
  std::size_t checked_lanes = 0;
  for (const auto& r : net.roads()) {
    auto it = c.tags.find(r.id);
    ASSERT_NE(it, c.tags.end()) << r.id;
    if (it->second.oneway_yes) {
      EXPECT_EQ(r.lanes_backward, 0) << "way " << r.id;
    }
    if (it->second.lanes >= 2 && !r.oneway()) {
      EXPECT_EQ(r.lanes_forward + r.lanes_backward, it->second.lanes) << "way " << r.id;
      ++checked_lanes;
    }
    if (it->second.lanes >= 1 && r.oneway()) {
      EXPECT_EQ(r.lanes_forward + r.lanes_backward, it->second.lanes) << "way " << r.id;
    }
  }
  EXPECT_GT(checked_lanes, 0u);
  // every node where >= 3 way ends meet lies in a crossing
  std::unordered_map<std::int64_t, std::uint32_t> node_of;
  for (std::uint32_t i = 0; i < net.nodes().size(); ++i) node_of[net.nodes()[i].key] = i;
  std::size_t junctions = 0;
  for (const auto& [id, n] : c.ends) {
    if (n < 3) continue;
    auto it = node_of.find(id);
    if (it == node_of.end()) continue;  // a node missing from the extract
    ++junctions;
    EXPECT_GE(net.nodes()[it->second].crossing, 0) << "node " << id;
  }
  EXPECT_GT(junctions, 0u);
  EXPECT_LE(net.crossings().size(), junctions);
}

TEST(Osm, CondamineXmlMatchesLibosmiumCounts) {
  const auto path = shared("osm/monaco-condamine-roads.osm");
  check_import_counts(path);
  RoadNetworkBuilder b;
  ImportReport rep;
  read_osm(path, b, rep);
  auto net = std::move(b).build(rep);
  // figures in docs/GIS.md
  EXPECT_EQ(net.roads().size(), 294u);
  EXPECT_EQ(net.crossings().size(), 137u);
  EXPECT_EQ(net.lanes().size(), 478u);
}

TEST(Osm, MonacoPbfMatchesLibosmiumCounts) {
  const auto path = shared("osm/monaco.osm.pbf");
  check_import_counts(path);
  RoadNetworkBuilder b;
  ImportReport rep;
  read_osm(path, b, rep);
  auto net = std::move(b).build(rep);
  EXPECT_EQ(net.roads().size(), 1823u);
  EXPECT_EQ(rep.skipped, 3u);
  EXPECT_EQ(net.crossings().size(), 1242u);
  EXPECT_EQ(net.lanes().size(), 3214u);
}

}  // namespace
}  // namespace kestrel::gis
