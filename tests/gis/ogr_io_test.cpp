// GeoPackage and Shapefile through GDAL/OGR (kestrel/gis/ogr_io.hpp): store -> GeoPackage -> store and
// store -> Shapefile -> store give the same network (its GeoJSON byte for byte, derived crossings
// staying derived), a GeoPackage written by GDAL's own ogr2ogr from a GeoJSON fixture reads as that
// fixture does, layers in another CRS are reprojected, and bad files throw an InputError naming the file.
#include "kestrel/gis/ogr_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "kestrel/gis/store.hpp"
#include "test_util.hpp"

namespace kestrel::gis {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  auto dir = fs::temp_directory_path() / ("kestrel-gis-ogr-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

RoadNetwork read_back(const std::string& path) {
  RoadNetworkBuilder b;
  ImportReport rep;
  read_ogr(path, b, rep);
  EXPECT_EQ(rep.warnings, 0u) << (rep.messages.empty() ? "" : rep.messages[0]);
  return std::move(b).build(rep);
}

// The network through the store first, as `gis export` sees it.
RoadNetwork through_store(const RoadNetwork& net, const std::string& name) {
  const std::string db = (temp_dir() / (name + ".sqlite")).string();
  fs::remove(db);
  save_sqlite(net, db, name);
  return load_sqlite(db);
}

TEST(GisOgr, StoreToGeoPackageAndBack) {
  ImportReport rep;
  // tjunction: crossings derived from the topology; explicit_crossing: an explicit polygon.
  for (const char* file : {"tjunction.geojson", "explicit_crossing.geojson"}) {
    const RoadNetwork net = through_store(test::geojson_network(file, rep), "gpkg");
    const std::string out = (temp_dir() / "net.gpkg").string();
    write_ogr(net, out, OgrFormat::geopackage);
    EXPECT_FALSE(fs::exists(out + ".partial"));
    const RoadNetwork back = through_store(read_back(out), "gpkg-back");
    EXPECT_EQ(to_geojson(back), to_geojson(net)) << file;
    ASSERT_EQ(back.crossings().size(), net.crossings().size());
    for (std::size_t i = 0; i < net.crossings().size(); ++i)
      EXPECT_EQ(back.crossings()[i].explicit_area, net.crossings()[i].explicit_area);
  }
}

TEST(GisOgr, StoreToShapefileAndBack) {
  ImportReport rep;
  for (const char* file : {"tjunction.geojson", "explicit_crossing.geojson"}) {
    const RoadNetwork net = through_store(test::geojson_network(file, rep), "shp");
    const std::string out = (temp_dir() / "net_shp").string();
    write_ogr(net, out, OgrFormat::shapefile);
    EXPECT_TRUE(fs::exists(fs::path(out) / "roads.shp"));
    EXPECT_TRUE(fs::exists(fs::path(out) / "roads.prj"));
    EXPECT_TRUE(is_ogr_path(out));
    const RoadNetwork back = through_store(read_back(out), "shp-back");
    // The same roads and crossings; a Shapefile stores outer rings clockwise and GDAL reads them back
    // counter-clockwise, so a crossing's ring may come back in the other order (the same area).
    ASSERT_EQ(back.roads().size(), net.roads().size());
    for (std::size_t i = 0; i < net.roads().size(); ++i) {
      EXPECT_EQ(back.roads()[i].id, net.roads()[i].id);
      EXPECT_EQ(back.roads()[i].lanes_forward, net.roads()[i].lanes_forward);
      EXPECT_EQ(back.roads()[i].lanes_backward, net.roads()[i].lanes_backward);
      EXPECT_EQ(back.roads()[i].speed_limit_mps, net.roads()[i].speed_limit_mps);
      EXPECT_EQ(back.roads()[i].width_m, net.roads()[i].width_m);
      EXPECT_EQ(back.roads()[i].length_m, net.roads()[i].length_m);
    }
    ASSERT_EQ(back.crossings().size(), net.crossings().size());
    for (std::size_t i = 0; i < net.crossings().size(); ++i) {
      const auto& a = net.crossings()[i];
      const auto& c = back.crossings()[i];
      EXPECT_EQ(c.id, a.id);
      EXPECT_EQ(c.explicit_area, a.explicit_area);
      auto key = [](const Crossing& x) {
        std::vector<std::pair<double, double>> v;
        for (const auto& p : x.polygon_wgs84) v.push_back({p.lat_deg, p.lon_deg});
        std::sort(v.begin(), v.end());
        return v;
      };
      EXPECT_EQ(key(c), key(a)) << file;
    }
    EXPECT_EQ(back.connections().size(), net.connections().size());
    // The roads' file alone is a network too (no crossings file: derived again from the topology).
    const RoadNetwork roads_only = read_back((fs::path(out) / "roads.shp").string());
    EXPECT_EQ(roads_only.roads().size(), net.roads().size());
  }
}

TEST(GisOgr, AnExistingDirectoryThatIsNotAnExportIsNotReplaced) {
  ImportReport rep;
  const RoadNetwork net = test::geojson_network("tjunction.geojson", rep);
  const fs::path dir = temp_dir() / "user_dir";
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine\n";
  EXPECT_THROW(write_ogr(net, dir.string(), OgrFormat::shapefile), core::InputError);
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
}

// ogr2ogr (gdal-bin) converts the GeoJSON fixture to a GeoPackage, once as it is and once reprojected
// to UTM zone 33N: both read as the fixture reads.
TEST(GisOgr, GeoPackageWrittenByOgr2ogrReadsAsItsGeoJson) {
  if (std::system("ogr2ogr --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "ogr2ogr (gdal-bin) not installed";
  ImportReport rep;
  const RoadNetwork want = test::geojson_network("explicit_crossing.geojson", rep);
  for (const std::string srs : {"", " -t_srs EPSG:32633"}) {
    const std::string out = (temp_dir() / "by_ogr2ogr.gpkg").string();
    fs::remove(out);
    const std::string cmd = "ogr2ogr -f GPKG" + srs + " " + out + " " + test::fixture("explicit_crossing.geojson");
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const RoadNetwork got = read_back(out);
    ASSERT_EQ(got.roads().size(), want.roads().size()) << srs;
    ASSERT_EQ(got.crossings().size(), want.crossings().size()) << srs;
    for (std::size_t i = 0; i < want.roads().size(); ++i) {
      EXPECT_EQ(got.roads()[i].id, want.roads()[i].id);
      EXPECT_EQ(got.roads()[i].lanes_forward, want.roads()[i].lanes_forward);
      EXPECT_NEAR(got.roads()[i].length_m, want.roads()[i].length_m, srs.empty() ? 1e-6 : 0.01);
    }
    EXPECT_NEAR(got.crossings()[0].centre.e_m, want.crossings()[0].centre.e_m, srs.empty() ? 1e-6 : 0.01);
  }
}

TEST(GisOgr, BadFilesNameTheFile) {
  const fs::path dir = temp_dir();
  const std::string not_gpkg = (dir / "not_a.gpkg").string();
  std::ofstream(not_gpkg) << "this is not a GeoPackage\n";
  const std::string empty_shp = (dir / "empty.shp").string();
  std::ofstream(empty_shp) << "";
  for (const std::string& bad : {not_gpkg, empty_shp, (dir / "missing.gpkg").string()}) {
    RoadNetworkBuilder b;
    ImportReport rep;
    try {
      read_ogr(bad, b, rep);
      ADD_FAILURE() << bad << ": no error";
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(is_ogr_path("x.GPKG"));
  EXPECT_FALSE(is_ogr_path("x.geojson"));
}

}  // namespace
}  // namespace kestrel::gis
