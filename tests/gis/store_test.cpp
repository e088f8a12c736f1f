// SQLite store: round trip, WAL mode, R*Tree agrees with the in-memory index, schema versions.
#include "kestrel/gis/store.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <unistd.h>

#include <filesystem>
#include <set>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

std::string temp_db(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / "kestrel-gis-test";
  std::filesystem::create_directories(dir);
  return (dir / (name + "-" + std::to_string(::getpid()) + ".sqlite")).string();
}

void exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

std::string query1(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  sqlite3_stmt* s = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
    out = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

TEST(Store, RoundTripKeepsTheNetwork) {
  ImportReport rep;
  auto net = test::geojson_network("tjunction.geojson", rep);
  const auto path = temp_db("roundtrip");
  save_sqlite(net, path, "tjunction.geojson");
  EXPECT_EQ(query1(path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(query1(path, "PRAGMA user_version"), "1");
  EXPECT_EQ(query1(path, "SELECT value FROM meta WHERE key='schema_version'"), "1");
  EXPECT_EQ(query1(path, "SELECT count(*) FROM roads_rtree"), "3");
  EXPECT_EQ(query1(path, "SELECT count(*) FROM connections"), std::to_string(net.connections().size()));
  auto back = load_sqlite(path);
  ASSERT_EQ(back.roads().size(), net.roads().size());
  EXPECT_EQ(back.crossings().size(), net.crossings().size());
  EXPECT_EQ(back.connections().size(), net.connections().size());
  EXPECT_EQ(back.lanes().size(), net.lanes().size());
  for (size_t i = 0; i < net.roads().size(); ++i) {
    EXPECT_EQ(back.roads()[i].id, net.roads()[i].id);
    EXPECT_EQ(back.roads()[i].name, net.roads()[i].name);
    EXPECT_EQ(back.roads()[i].geometry_wgs84.size(), net.roads()[i].geometry_wgs84.size());
    EXPECT_DOUBLE_EQ(back.roads()[i].length_m, net.roads()[i].length_m);
  }
  EXPECT_EQ(back.crossings()[0].id, net.crossings()[0].id);
  auto again = load_road_network(path);  // by extension
  EXPECT_EQ(again.roads().size(), 3u);
  std::filesystem::remove(path);
}

TEST(Store, RTreeQueryAgreesWithTheInMemoryIndex) {
  ImportReport rep;
  auto net = load_road_network(test::shared("osm/monaco-condamine-roads.osm"), &rep);
  const auto path = temp_db("rtree");
  save_sqlite(net, path);
  SqliteRoadQuery q(path);
  std::vector<RoadHit> hits;
  int compared = 0;
  for (double dlat = -0.003; dlat <= 0.003; dlat += 0.0007)
    for (double dlon = -0.004; dlon <= 0.004; dlon += 0.0009) {
      LatLonAlt p{43.734 + dlat, 7.422 + dlon, 0};
      auto ids = q.roads_near(p, 40);
      net.roads_within(net.to_local(p), 40, hits);
      std::set<std::string> mem, disk(ids.begin(), ids.end());
      for (const auto& h : hits) mem.insert(net.roads()[h.road].id);
      // distances differ slightly (equirectangular vs local frame): compare roads well inside
      for (const auto& h : hits)
        if (h.distance_m < 38) {
          EXPECT_TRUE(disk.count(net.roads()[h.road].id)) << net.roads()[h.road].id;
        }
      if (!hits.empty() && !ids.empty()) {
        // the R*Tree's nearest is (one of) the in-memory nearest, up to the distance formulas
        bool near_best = false;
        for (const auto& h : hits)
          near_best = near_best || (net.roads()[h.road].id == ids[0] && h.distance_m < hits[0].distance_m + 0.5);
        EXPECT_TRUE(near_best) << ids[0];
        ++compared;
      }
    }
  EXPECT_GT(compared, 20);
  std::filesystem::remove(path);
}

TEST(Store, OtherSchemaVersionsAreRefusedClearly) {
  ImportReport rep;
  auto net = test::geojson_network("tjunction.geojson", rep);
  const auto path = temp_db("version");
  save_sqlite(net, path);
  exec(path, "UPDATE meta SET value='2' WHERE key='schema_version'");
  try {
    load_sqlite(path);
    FAIL();
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 2 is newer than this Kestrel supports (1)"), std::string::npos) << e.what();
  }
  exec(path, "UPDATE meta SET value='0' WHERE key='schema_version'");
  try {
    load_sqlite(path);
    FAIL();
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("older than this Kestrel supports"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("re-import"), std::string::npos) << e.what();
  }
  exec(path, "DROP TABLE meta");
  EXPECT_THROW(load_sqlite(path), GisError);
  std::filesystem::remove(path);
  EXPECT_THROW(load_sqlite(path), GisError);
  // not a database at all
  EXPECT_THROW(load_sqlite(test::fixture("tjunction.geojson")), GisError);
}

}  // namespace
}  // namespace kestrel::gis
