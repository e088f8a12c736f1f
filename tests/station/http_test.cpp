// The station over real loopback sockets: the page and its files, /api/state as JSON, commands refused
// without the token (401) and accepted with it (202, then 409 while flying), plans of good and bad
// areas, and requests that are malformed or too large answered 400/413/431 without harm to the server.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "station_fixture.hpp"

using namespace kestrel::station;
using namespace kestrel::station::test;
using nlohmann::json;

namespace {

// A QGroundControl plan whose survey polygon is the default area near the built-in scene.
std::string plan_text() {
  return R"({"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
  "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 8, "hoverSpeed": 5,
    "plannedHomePosition": [58.3996, 15.5218, 0],
    "items": [{"type": "ComplexItem", "complexItemType": "survey", "version": 5, "angle": 0,
      "polygon": [[58.4000, 15.5200], [58.4000, 15.5241], [58.40144, 15.5241], [58.40144, 15.5200]],
      "TransectStyleComplexItem": {"CameraCalc": {"DistanceToSurface": 25}, "Items": []}}]},
  "geoFence": {"circles": [], "polygons": [], "version": 2}, "rallyPoints": {"points": [], "version": 2}})";
}

}  // namespace

TEST(StationHttp, ServesThePageAndLeafletLocally) {
  Running s;
  const auto page = request(s.port(), http::verb::get, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.header("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(page.body.find("/leaflet/leaflet.min.js"), std::string::npos);
  EXPECT_EQ(page.body.find("http://"), std::string::npos) << "nothing from the internet";
  EXPECT_NE(page.header("Content-Security-Policy").find("default-src 'self'"), std::string::npos);
  for (const char* f : {"/station.js", "/station.css", "/leaflet/leaflet.min.js", "/leaflet/leaflet.css"})
    EXPECT_EQ(request(s.port(), http::verb::get, f).status, 200) << f;
  EXPECT_GT(request(s.port(), http::verb::get, "/leaflet/leaflet.min.js").body.size(), 100000u);
  for (const char* f : {"/nope", "/../../etc/passwd", "/leaflet/../station.cpp", "/web/index.html"})
    EXPECT_EQ(request(s.port(), http::verb::get, f).status, 404) << f;
  EXPECT_EQ(request(s.port(), http::verb::post, "/").status, 405);
  EXPECT_EQ(request(s.port(), http::verb::get, "/api/replay").status, 404) << "no --run";
}

TEST(StationHttp, StateIsJsonWithUavsAndEvents) {
  Running s;
  const auto r = request(s.port(), http::verb::get, "/api/state");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  const auto j = json::parse(r.body);
  ASSERT_TRUE(j["uavs"].is_array());
  ASSERT_TRUE(j["events"].is_array());
  EXPECT_TRUE(j["uavs"].empty());
  EXPECT_FALSE(j["running"].get<bool>());
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/state", "{}").status, 405);
}

TEST(StationHttp, CommandsNeedTheToken) {
  Running s;
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/mission", "{}").status, 401);
  const auto wrong = request(s.port(), http::verb::post, "/api/mission", "{}", "s3cret-tokeN");
  EXPECT_EQ(wrong.status, 401);
  EXPECT_NE(wrong.header("WWW-Authenticate").find("Bearer"), std::string::npos);
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/mission", "{}", "s3cret-token-longer").status, 401);
  EXPECT_EQ(s.station.runs(), 0) << "nothing flew";
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/mission", "{\"area\": [[1, 2]]}", "s3cret-token").status, 400);
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/mission", "{\"speed\": -1}", "s3cret-token").status, 400);
  EXPECT_EQ(s.station.runs(), 0);
  const auto ok = request(s.port(), http::verb::post, "/api/mission", "{\"speed\": 1}", "s3cret-token");
  ASSERT_EQ(ok.status, 202) << ok.body;
  EXPECT_EQ(json::parse(ok.body)["run"], 1);
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/mission", "{}", "s3cret-token").status, 409) << "one flight at a time";
  EXPECT_TRUE(json::parse(request(s.port(), http::verb::get, "/api/state").body)["running"].get<bool>());
}  // the station closing abandons the flight

TEST(StationHttp, PlansDrawnAndLoadedAreasAndRefusesBadOnes) {
  Running s;
  const auto def = request(s.port(), http::verb::post, "/api/plan", "");
  ASSERT_EQ(def.status, 200) << def.body;
  const auto p = json::parse(def.body);
  ASSERT_EQ(p["uavs"].size(), 2u);
  for (const auto& u : p["uavs"]) {
    EXPECT_GE(u["part"].size(), 3u);
    EXPECT_GE(u["path"].size(), 2u);
    EXPECT_GT(u["alt_m"].get<double>(), 10);
  }
  EXPECT_EQ(p["pads"].size(), 2u);
  const json drawn = {{"area", {{58.4002, 15.5205}, {58.4002, 15.5235}, {58.4012, 15.5235}, {58.4012, 15.5205}}}};
  const auto d = request(s.port(), http::verb::post, "/api/plan", drawn.dump());
  ASSERT_EQ(d.status, 200) << d.body;
  EXPECT_EQ(json::parse(d.body)["area"].size(), 4u);
  const json loaded = {{"file", {{"name", "survey.plan"}, {"text", plan_text()}}}};
  const auto l = request(s.port(), http::verb::post, "/api/plan", loaded.dump());
  ASSERT_EQ(l.status, 200) << l.body;
  EXPECT_EQ(json::parse(l.body)["source"], "survey.plan");
  const json geo = {{"file", {{"name", "a.geojson"}, {"text", R"({"type": "Polygon", "coordinates": [[[15.5205, 58.4002],
    [15.5235, 58.4002], [15.5235, 58.4012], [15.5205, 58.4002]]]})"}}}};
  EXPECT_EQ(request(s.port(), http::verb::post, "/api/plan", geo.dump()).status, 200);

  auto refused = [&](const std::string& body, const std::string& says) {
    const auto r = request(s.port(), http::verb::post, "/api/plan", body);
    EXPECT_EQ(r.status, 400) << body;
    const auto e = json::parse(r.body)["error"].get<std::string>();
    EXPECT_NE(e.find(says), std::string::npos) << e;
  };
  refused("not json", "JSON");
  refused("[1, 2]", "JSON object");
  refused(R"({"area": [[58.4, 15.52], [58.4, "x"], [58.401, 15.52]]})", "request.area[1]");
  refused(R"({"area": [[10, 10], [10, 10.01], [10.01, 10.01]]})", "2 km");  // far from the scene's pads
  refused(R"({"file": {"name": "broken.plan", "text": "{\"mission\": "}})", "broken.plan");
  refused(R"({"file": {"name": "x.exe", "text": ""}})", ".plan or .geojson");
}

TEST(StationHttp, MalformedAndOversizeRequestsGetErrorsNeverACrash) {
  Running s;
  EXPECT_NE(raw(s.port(), "GARBAGE\r\n\r\n").find("400 Bad Request"), std::string::npos);
  EXPECT_NE(raw(s.port(), "GET / HTTP/9.9\r\n\r\n").find("400"), std::string::npos);
  EXPECT_NE(raw(s.port(), "POST /api/plan HTTP/1.1\r\nHost: x\r\nContent-Length: abc\r\n\r\n").find("400"), std::string::npos);
  const std::string big = "POST /api/plan HTTP/1.1\r\nHost: x\r\nContent-Length: " + std::to_string(kMaxBody + 1) + "\r\n\r\n";
  EXPECT_NE(raw(s.port(), big).find("413 Payload Too Large"), std::string::npos);
  std::string chunked = "POST /api/mission HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n";
  for (int i = 0; i < 40; ++i) chunked += "8000\r\n" + std::string(0x8000, 'a') + "\r\n";
  EXPECT_NE(raw(s.port(), chunked).find("413"), std::string::npos);
  const std::string header = "GET / HTTP/1.1\r\nHost: x\r\nX-Long: " + std::string(kMaxHeader, 'h') + "\r\n\r\n";
  EXPECT_NE(raw(s.port(), header).find("431"), std::string::npos);
  raw(s.port(), "GET / HTTP/1.1\r\nHost: x\r\nContent-Len");  // truncated, then closed
  // Random bytes: bounded, each answered or dropped.
  std::uint32_t x = 12345;
  for (int i = 0; i < 50; ++i) {
    std::string junk(200 + i * 10, '\0');
    for (auto& ch : junk) x = x * 1664525u + 1013904223u, ch = static_cast<char>(x >> 24);
    raw(s.port(), junk);
  }
  // Still serving, keep-alive included: two requests on one connection.
  const auto two = raw(s.port(), "GET /api/state HTTP/1.1\r\nHost: x\r\n\r\nGET /api/state HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  size_t n = 0;
  for (auto at = two.find("200 OK"); at != std::string::npos; at = two.find("200 OK", at + 1)) ++n;
  EXPECT_EQ(n, 2u);
  EXPECT_EQ(s.station.runs(), 0);
}
