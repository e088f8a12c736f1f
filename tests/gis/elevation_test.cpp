// Ground models: flat ground and ESRI ASCII grids, ray-terrain intersection.
#include "kestrel/gis/elevation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/gis/road_network.hpp"
#include "test_util.hpp"

namespace kestrel::gis {
namespace {

TEST(FlatGround, NadirAndObliqueRays) {
  FlatGround g(20);
  LatLonAlt uav{58.4, 15.6, 120};
  auto p = g.intersect(uav, {0, 0, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->lat_deg, 58.4, 1e-9);
  EXPECT_NEAR(p->alt_m, 20, 1e-6);
  auto q = g.intersect(uav, {1, 0, 1});  // 45 deg down, looking north: 100 m away
  ASSERT_TRUE(q);
  EXPECT_NEAR(geodesic_inverse(uav, *q).distance_m, 100, 0.1);
  EXPECT_NEAR(geodesic_inverse(uav, *q).bearing_deg, 0, 0.01);
  EXPECT_FALSE(g.intersect(uav, {1, 0, -0.1}));  // upwards
  EXPECT_FALSE(g.intersect(uav, {0, 0, 0}));
  EXPECT_FALSE(g.intersect({58.4, 15.6, 10}, {0, 0, 1}));  // starts below ground
  EXPECT_FALSE(g.intersect(uav, {1, 0, 0.01}, 1000));  // too shallow for the range
}

TEST(ElevationGrid, ParsesAndInterpolates) {
  auto g = ElevationGrid::load_esri_ascii(test::fixture("slope.asc"));
  EXPECT_EQ(g.cols(), 5);
  EXPECT_EQ(g.rows(), 4);
  // cell centres: x = 15.005 + 0.01 i, y = 58.005 + 0.01 j; south row is 100, north row 130
  EXPECT_NEAR(*g.height_m(58.005, 15.005), 100, 1e-6);
  EXPECT_NEAR(*g.height_m(58.035, 15.005), 130, 1e-6);
  EXPECT_NEAR(*g.height_m(58.010, 15.015), 105, 1e-4);
  EXPECT_FALSE(g.height_m(58.02, 15.035));  // touches the no-data cell
  EXPECT_FALSE(g.height_m(57.0, 15.0));
}

TEST(ElevationGrid, RayHitsTheSlope) {
  auto g = ElevationGrid::load_esri_ascii(test::fixture("slope.asc"));
  LatLonAlt uav{58.008, 15.01, 300};
  auto p = g.intersect(uav, {0, 0, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->alt_m, *g.height_m(58.008, 15.01), 1e-6);
  EXPECT_NEAR(p->alt_m, 103, 0.01);
  // looking north and down: meets rising ground before flat ground at 103 m would be reached
  auto q = g.intersect(uav, {1, 0, 0.2}, 20000);
  ASSERT_TRUE(q);
  EXPECT_GT(q->lat_deg, 58.008);
  EXPECT_NEAR(q->alt_m, *g.height_m(q->lat_deg, q->lon_deg), 1e-6);
  const double d = geodesic_inverse(uav, *q).distance_m;
  EXPECT_NEAR((300 - q->alt_m) / d, 0.2, 0.01);
}

TEST(ElevationGrid, BadFilesNameTheLine) {
  auto err = [](const std::string& text) {
    try {
      ElevationGrid::parse_esri_ascii(text, "g.asc");
    } catch (const GisError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2\n3 4\n").find("header needs"), std::string::npos);
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 x\n").find("data ended"), std::string::npos);
  // A header claiming far more cells than the file holds is refused before allocating them (a
  // 100,000 x 100,000 grid would be 40 GB of floats).
  EXPECT_NE(err("ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n").find("header claims 10000 x 10000 values"),
            std::string::npos);
  EXPECT_NE(err("ncols 1e10\n").find("g.asc:1: header ncols: expected a whole number"), std::string::npos);
  EXPECT_NE(err("ncols 2.5\n").find("expected a whole number"), std::string::npos);
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 1e300\n").find("expected a finite height"),
            std::string::npos);
  // The no-data value is not a height, whatever its size.
  EXPECT_EQ(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1e30\n1 2\n3 -1e30\n"), "");
  const auto odd = ElevationGrid::parse_esri_ascii("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1.1e30\n1 2\n3 -1.1e30\n", "g.asc");
  EXPECT_FALSE(odd.height_m(1.0, 1.0)) << "a no-data value a float cannot hold exactly is still no data";
  EXPECT_NE(err("ncols x\n").find("g.asc:1: header ncols: expected a number"), std::string::npos);
  EXPECT_NE(err("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2\n3 4\n").find("cellsize must be positive"), std::string::npos);
  EXPECT_THROW(ElevationGrid::load_esri_ascii("/nonexistent.asc"), GisError);
}

TEST(ElevationGrid, UtmGrid) {
  // 3 x 3 grid in UTM 32N around Monaco (372751, 4843098), 100 m cells, heights 0..80
  const std::string text =
      "ncols 3\nnrows 3\nxllcenter 372651\nyllcenter 4842998\ncellsize 100\n"
      "60 70 80\n30 40 50\n0 10 20\n";
  auto g = ElevationGrid::parse_esri_ascii(text, "utm.asc", GridCrs{32, true});
  // (43.73, 7.42) is at 372751.123 E, 4843098.236 N: bilinear 40 + 10 * 0.00123 + 30 * 0.00236
  EXPECT_NEAR(*g.height_m(43.73, 7.42), 40.0832, 0.001);
}

}  // namespace
}  // namespace kestrel::gis

// ---- GeoTIFF: fixtures are written here with libtiff + libgeotiff (no GDAL needed)
#include <geotiff/geotiffio.h>
#include <geotiff/xtiffio.h>

#include <filesystem>
#include <unistd.h>

namespace kestrel::gis {
namespace {

std::string write_geotiff(const std::string& name, bool utm, bool tiled = false, std::uint32_t w = 4,
                          std::uint32_t h = 3) {
  auto path = (std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()) + ".tif")).string();
  TIFF* tif = XTIFFOpen(path.c_str(), "w");
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 32);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  if (tiled) {
    TIFFSetField(tif, TIFFTAG_TILEWIDTH, 16);
    TIFFSetField(tif, TIFFTAG_TILELENGTH, 16);
  } else {
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, h);
  }
  double scale[3] = {utm ? 100.0 : 0.01, utm ? 100.0 : 0.01, 0};
  double tie[6] = {0, 0, 0, utm ? 372600.0 : 15.0, utm ? 4843200.0 : 58.03, 0};  // north-west corner
  TIFFSetField(tif, TIFFTAG_GEOPIXELSCALE, 3, scale);
  TIFFSetField(tif, TIFFTAG_GEOTIEPOINTS, 6, tie);
  GTIF* gt = GTIFNew(tif);
  GTIFKeySet(gt, GTRasterTypeGeoKey, TYPE_SHORT, 1, RasterPixelIsArea);
  if (utm) {
    GTIFKeySet(gt, GTModelTypeGeoKey, TYPE_SHORT, 1, ModelTypeProjected);
    GTIFKeySet(gt, ProjectedCSTypeGeoKey, TYPE_SHORT, 1, 32632);
  } else {
    GTIFKeySet(gt, GTModelTypeGeoKey, TYPE_SHORT, 1, ModelTypeGeographic);
    GTIFKeySet(gt, GeographicTypeGeoKey, TYPE_SHORT, 1, GCS_WGS_84);
  }
  GTIFWriteKeys(gt);
  GTIFFree(gt);
  // rows north to south: 120, 110, 100, ... (+ column index)
  std::vector<float> data(w * h);
  for (std::uint32_t r = 0; r < h; ++r)
    for (std::uint32_t c = 0; c < w; ++c) data[r * w + c] = static_cast<float>(120 - 10.0 * r + c);
  if (tiled) {
    for (std::uint32_t ty = 0; ty < h; ty += 16)
      for (std::uint32_t tx = 0; tx < w; tx += 16) {
        std::vector<float> tile(16 * 16, -999.f);  // the part beyond the image is padding
        for (std::uint32_t r = ty; r < std::min(h, ty + 16); ++r)
          for (std::uint32_t c = tx; c < std::min(w, tx + 16); ++c) tile[(r - ty) * 16 + (c - tx)] = data[r * w + c];
        TIFFWriteTile(tif, tile.data(), tx, ty, 0, 0);
      }
  } else {
    for (std::uint32_t r = 0; r < h; ++r) TIFFWriteScanline(tif, &data[r * w], r, 0);
  }
  XTIFFClose(tif);
  return path;
}

TEST(GeoTiff, GeographicGrid) {
  const auto path = write_geotiff("geo", false);
  auto g = ElevationGrid::load(path);
  EXPECT_EQ(g.cols(), 4);
  EXPECT_EQ(g.rows(), 3);
  // row 0 (north) centre at lat 58.025, column 0 centre at lon 15.005
  ASSERT_TRUE(g.height_m(58.025, 15.005));
  EXPECT_NEAR(*g.height_m(58.025, 15.005), 120, 1e-4);
  ASSERT_TRUE(g.height_m(58.005, 15.035));
  EXPECT_NEAR(*g.height_m(58.005, 15.035), 103, 1e-4);
  ASSERT_TRUE(g.height_m(58.015, 15.010));
  EXPECT_NEAR(*g.height_m(58.015, 15.010), 110.5, 1e-3);
  EXPECT_FALSE(g.height_m(58.1, 15.0));
  auto hit = g.intersect({58.015, 15.010, 500}, {0, 0, 1});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->alt_m, 110.5, 1e-3);
  std::filesystem::remove(path);
}

// 20 x 18 cells in 16 x 16 tiles: four tiles, three of them partly padding.
TEST(GeoTiff, TiledGrid) {
  const auto path = write_geotiff("tiled", false, true, 20, 18);
  auto g = ElevationGrid::load_geotiff(path);
  EXPECT_EQ(g.cols(), 20);
  EXPECT_EQ(g.rows(), 18);
  // cell (row r from north, column c) has its centre at lat 58.025 - 0.01 r, lon 15.005 + 0.01 c
  // and height 120 - 10 r + c
  const auto at = [&](int r, int c) { return g.height_m(58.025 - 0.01 * r, 15.005 + 0.01 * c); };
  for (auto [r, c] : {std::pair{0, 0}, {0, 15}, {0, 16}, {15, 19}, {16, 0}, {17, 19}, {16, 16}}) {
    ASSERT_TRUE(at(r, c)) << r << "," << c;
    EXPECT_NEAR(*at(r, c), 120 - 10.0 * r + c, 1e-3) << r << "," << c;
  }
  // bilinear across the tile boundary between columns 15 and 16
  ASSERT_TRUE(g.height_m(58.025, 15.16));
  EXPECT_NEAR(*g.height_m(58.025, 15.16), 135.5, 1e-3);
  std::filesystem::remove(path);
}

TEST(GeoTiff, UtmGridAndUnsupportedLayouts) {
  const auto path = write_geotiff("utm", true);
  auto g = ElevationGrid::load_geotiff(path);
  // (43.73, 7.42) = 372751.123 E, 4843098.236 N; cell centres x = 372650 + 100 i, y = 4843150 - 100 r
  const double fx = (372751.123 - 372650) / 100, fy_from_north = (4843150 - 4843098.236) / 100;
  const double expected = 120 - 10 * fy_from_north + fx;
  ASSERT_TRUE(g.height_m(43.73, 7.42));
  EXPECT_NEAR(*g.height_m(43.73, 7.42), expected, 1e-3);
  std::filesystem::remove(path);
  EXPECT_THROW(ElevationGrid::load_geotiff(test::fixture("slope.asc")), GisError);
  EXPECT_THROW(ElevationGrid::load("x.png"), GisError);
}

}  // namespace
}  // namespace kestrel::gis
