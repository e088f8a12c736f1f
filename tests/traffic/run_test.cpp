// traffic::run, the one call from files to events (the CLI's, the benchmarks'): on the overtake fixture
// it reports the overtake with the car's two tracks, as the golden CLI test does, events reach the sink
// as they are recognised, and a bad input throws core::InputError before any event.
#include "kestrel/traffic/run.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "kestrel/traffic/event_json.hpp"

namespace kestrel::traffic {
namespace {

std::string fixture(const std::string& name) { return std::string(KESTREL_SOURCE_DIR) + "/tests/traffic/data/" + name; }

TEST(TrafficRun, OvertakeFixtureFromFiles) {
  TrafficRunOptions o;
  o.roads = fixture("road.geojson");
  o.tracks = fixture("overtake_tracks.csv");
  std::vector<nlohmann::json> events;
  bool ready = false;
  TrafficSinks sinks;
  sinks.ready = [&] { ready = true; };
  sinks.event = [&](const std::string& j) {
    EXPECT_TRUE(ready);
    events.push_back(nlohmann::json::parse(j));
  };
  const TrafficRunReport r = run(o, sinks);
  int overtakes = 0;
  for (const auto& e : events) {
    if (e["type"] != "overtake") continue;
    ++overtakes;
    EXPECT_EQ(e["overtaker"]["car"], "2");
    EXPECT_EQ(e["overtaker"]["tracks"], nlohmann::json::array({"2", "3"}));
    EXPECT_EQ(e["overtaken"]["car"], "1");
    EXPECT_EQ(e["road"], "main");
  }
  EXPECT_EQ(overtakes, 1);
  EXPECT_EQ(r.stats.relinks, 1u);
  EXPECT_EQ(r.events.at("overtake"), 1u);
  std::uint64_t counted = 0;
  for (const auto& [name, n] : r.events) counted += n;
  EXPECT_EQ(counted, events.size());
  const auto summary = nlohmann::json::parse(r.summary_json());
  EXPECT_EQ(summary["relinks"], 1);
  EXPECT_EQ(summary["events"]["overtake"], 1);
  EXPECT_EQ(summary["positions"], r.rows);
}

TEST(TrafficRun, TheSameTextInMemoryGivesTheSameEvents) {
  TrafficRunOptions files;
  files.roads = fixture("road.geojson");
  files.tracks = fixture("overtake_tracks.csv");
  auto net = gis::load_road_network(files.roads);
  TrafficRunOptions memory = files;
  memory.network = &net;
  memory.input_text = gis::read_text_file(files.tracks);
  std::vector<std::string> a, b;
  TrafficSinks sa, sb;
  sa.event = [&](const std::string& j) { a.push_back(j); };
  sb.event = [&](const std::string& j) { b.push_back(j); };
  run(files, sa);
  run(memory, sb);
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

TEST(TrafficRun, ABadRowStopsTheRunBeforeAnyEvent) {
  TrafficRunOptions o;
  o.roads = fixture("road.geojson");
  o.tracks = fixture("bad_tracks.csv");
  bool ready = false;
  TrafficSinks sinks;
  sinks.ready = [&] { ready = true; };
  try {
    run(o, sinks);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.line, 3);
    EXPECT_EQ(e.column, 7);
    EXPECT_NE(e.expected.find("lat: expected a finite number"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(ready);
  // With skip_bad_rows the two bad rows are left out, counted and handed to the sink.
  o.csv.skip_bad_rows = true;
  std::vector<int> lines;
  sinks.skipped_row = [&](const core::InputError& e) { lines.push_back(e.line); };
  const TrafficRunReport r = run(o, sinks);
  EXPECT_TRUE(ready);
  EXPECT_EQ(lines, (std::vector<int>{3, 4}));
  EXPECT_EQ(r.skipped_rows, 2u);
  EXPECT_EQ(r.rows, 1u);
}

TEST(TrafficRun, AChronicleFileThatDoesNotLoadIsAnInputError) {
  TrafficRunOptions o;
  o.roads = fixture("road.geojson");
  o.tracks = fixture("overtake_tracks.csv");
  o.chronicle_files = {std::string(KESTREL_SOURCE_DIR) + "/tests/reasoning/data/bad.chron"};
  try {
    run(o, {});
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.chron:4:9: unknown event 'behnd_end'"), std::string::npos) << e.what();
  }
}


// Every event says where it happened: the overtake where the overtaker was at its end (the fixture's
// track 3 at t = 9.1 s, the fix nearest t_end = 9.15 s), and the GeoJSON of the events is a
// FeatureCollection of those Points with the event's other fields as properties.
TEST(TrafficRun, EventsCarryWhereTheyHappenedAndGoToGeoJson) {
  TrafficRunOptions o;
  o.roads = fixture("road.geojson");
  o.tracks = fixture("overtake_tracks.csv");
  std::vector<std::string> events;
  TrafficSinks sinks;
  sinks.event = [&](const std::string& j) { events.push_back(j); };
  run(o, sinks);
  ASSERT_FALSE(events.empty());
  bool seen = false;
  for (const auto& text : events) {
    const auto e = nlohmann::json::parse(text);
    ASSERT_TRUE(e.contains("lat") && e.contains("lon")) << text;
    if (e["type"] != "overtake") continue;
    seen = true;
    EXPECT_NEAR(e["lat"].get<double>(), 58.41082825, 1e-6);
    EXPECT_NEAR(e["lon"].get<double>(), 15.62596360, 1e-6);
  }
  EXPECT_TRUE(seen);
  const auto fc = nlohmann::json::parse(events_geojson(events));
  EXPECT_EQ(fc["type"], "FeatureCollection");
  ASSERT_EQ(fc["features"].size(), events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    const auto e = nlohmann::json::parse(events[i]);
    const auto& f = fc["features"][i];
    EXPECT_EQ(f["type"], "Feature");
    EXPECT_EQ(f["geometry"]["type"], "Point");
    EXPECT_EQ(f["geometry"]["coordinates"], nlohmann::json::array({e["lon"], e["lat"]}));
    EXPECT_EQ(f["properties"]["type"], e["type"]);
    EXPECT_FALSE(f["properties"].contains("lat"));
    EXPECT_EQ(f["properties"]["t_start"], e["t_start"]);
  }
  // An event without a position has a null geometry; a line that is not an object is refused.
  const auto bare = nlohmann::json::parse(events_geojson({R"({"type":"turn","t_start":1})"}));
  EXPECT_TRUE(bare["features"][0]["geometry"].is_null());
  EXPECT_THROW(events_geojson({"[1,2]"}), std::invalid_argument);
}

// Matched input without lat/lon: the event is placed at the car's position on its road.
TEST(TrafficRun, MatchedInputWithoutPositionsPlacesEventsOnTheRoad) {
  TrafficRunOptions o;
  o.roads = fixture("road.geojson");
  auto net = gis::load_road_network(o.roads);
  o.network = &net;
  // Car 2 passes car 1 on road "main" (forward), 10 Hz, s from the road's first vertex.
  std::string csv = "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p\n";
  for (int i = 0; i <= 200; ++i) {
    const double t = 0.1 * i;
    char row[160];
    std::snprintf(row, sizeof row, "%.1f,1,main,forward,%.2f,0,0,0,1\n%.1f,2,main,forward,%.2f,0,0,0,1\n", t,
                  100 + 10 * t, t, 60 + 16 * t);
    csv += row;
  }
  o.matched = "in_memory.csv";
  o.input_text = csv;
  std::vector<nlohmann::json> overtakes;
  TrafficSinks sinks;
  sinks.event = [&](const std::string& j) {
    auto e = nlohmann::json::parse(j);
    if (e["type"] == "overtake") overtakes.push_back(e);
  };
  run(o, sinks);
  ASSERT_EQ(overtakes.size(), 1u);
  // Decided when car 2 is 3.5 m in front of car 1: s about 2 * 60 + ... ; on the road's line (lat 58.4108)
  // between s = 100 and s = 400 of it.
  const double lat = overtakes[0]["lat"], lon = overtakes[0]["lon"];
  EXPECT_NEAR(lat, 58.4108, 1e-5);
  const auto at = [&](double s) { return net.to_wgs84(net.point_at(0, s)).lon_deg; };
  EXPECT_GT(lon, at(100));
  EXPECT_LT(lon, at(400));
}

}  // namespace
}  // namespace kestrel::traffic
