#include "kestrel/tasks/area.hpp"

#include <gtest/gtest.h>

#include <fstream>

using kestrel::tasks::AreaError;
using kestrel::tasks::load_area_file;
using kestrel::tasks::parse_area_spec;

namespace {
std::string write_temp(const std::string& name, const std::string& text) {
  auto p = std::filesystem::temp_directory_path() / ("kestrel_area_test_" + name);
  std::ofstream(p) << text;
  return p.string();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const AreaError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(AreaSpec, TwoCornersMakeARectangle) {
  auto a = parse_area_spec("58.40,15.52,58.401,15.523");
  ASSERT_EQ(a.vertices.size(), 4u);
  EXPECT_DOUBLE_EQ(a.vertices[2].lat_deg, 58.401);
  EXPECT_DOUBLE_EQ(a.vertices[2].lon_deg, 15.523);
}

TEST(AreaSpec, PolygonWithSemicolons) {
  auto a = parse_area_spec("58.40,15.52;58.40,15.53;58.41,15.525");
  EXPECT_EQ(a.vertices.size(), 3u);
}

TEST(AreaSpec, BadInputIsExplained) {
  EXPECT_NE(error_of([] { parse_area_spec("58.4,15.5,58.5"); }).find("lat1,lon1,lat2,lon2"), std::string::npos);
  EXPECT_NE(error_of([] { parse_area_spec("58.4,abc,58.5,15.6"); }).find("lon1"), std::string::npos);
  EXPECT_NE(error_of([] { parse_area_spec("95,15.5,96,15.6"); }).find("out of range"), std::string::npos);
  EXPECT_NE(error_of([] { parse_area_spec("58.4,15.5,58.4,15.6"); }).find("no area"), std::string::npos);
  EXPECT_NE(error_of([] { parse_area_spec("58.4,15.5,59.4,15.6"); }).find("wider"), std::string::npos);
  EXPECT_NE(error_of([] { parse_area_spec("nan,15.5,58.5,15.6"); }).find("number"), std::string::npos);
}

TEST(AreaSpec, SelfIntersectingPolygonIsRejected) {
  auto msg = error_of([] { parse_area_spec("58.40,15.52;58.41,15.53;58.40,15.53;58.41,15.52"); });
  EXPECT_NE(msg.find("cross"), std::string::npos) << msg;
}

TEST(AreaFile, QGroundControlSurveyPlan) {
  auto a = load_area_file(std::string(KESTREL_SHARED_DATA) + "/plans/mavsdk_qgroundcontrol_sample_with_survey.plan");
  ASSERT_EQ(a.vertices.size(), 4u);
  EXPECT_NEAR(a.vertices[0].lat_deg, 47.3979, 1e-3);
  EXPECT_NEAR(a.vertices[0].lon_deg, 8.5457, 1e-3);
}

TEST(AreaFile, PlanWithoutPolygonIsAnError) {
  auto msg = error_of([] { load_area_file(std::string(KESTREL_SHARED_DATA) + "/plans/mavsdk_qgroundcontrol_sample.plan"); });
  EXPECT_NE(msg.find("no survey polygon"), std::string::npos) << msg;
}

TEST(AreaFile, GeoJsonPolygonLonLatOrder) {
  auto f = write_temp("ok.geojson", R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},
    "geometry":{"type":"Polygon","coordinates":[[[15.52,58.40],[15.53,58.40],[15.53,58.41],[15.52,58.40]]]}}]})");
  auto a = load_area_file(f);
  ASSERT_EQ(a.vertices.size(), 3u);  // closing vertex dropped
  EXPECT_DOUBLE_EQ(a.vertices[1].lat_deg, 58.40);
  EXPECT_DOUBLE_EQ(a.vertices[1].lon_deg, 15.53);
}

TEST(AreaFile, InvalidJsonNamesLineAndColumn) {
  auto f = write_temp("bad.geojson", "{\n  \"type\": \"Polygon\",\n  \"coordinates\": [[[15.5, 58.4],,]]\n}\n");
  auto msg = error_of([&] { load_area_file(f); });
  EXPECT_NE(msg.find(f + ":3:"), std::string::npos) << msg;
}

TEST(AreaFile, MissingFile) {
  auto msg = error_of([] { load_area_file("/nonexistent/area.geojson"); });
  EXPECT_NE(msg.find("cannot open"), std::string::npos);
}
