// traffic::run, the one call from files to events (the CLI's, the benchmarks'): on the overtake fixture
// it reports the overtake with the car's two tracks, as the golden CLI test does, events reach the sink
// as they are recognised, and a bad input throws core::InputError before any event.
#include "kestrel/traffic/run.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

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

}  // namespace
}  // namespace kestrel::traffic
