// Replay of a run folder: the telemetry CSV reader (line-numbered errors), a folder gathered into one
// document, and the station serving it at /api/replay.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "replay.hpp"
#include "station_fixture.hpp"

using namespace kestrel;
using namespace kestrel::station;
using namespace kestrel::station::test;
using nlohmann::json;

namespace {

const std::string kHeader = "t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground\n";

std::string error_of(const std::string& csv) {
  try {
    parse_telemetry_csv(csv, "telemetry_uav0.csv");
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

void write(const std::filesystem::path& p, const std::string& s) { std::ofstream(p) << s; }

}  // namespace

TEST(StationReplay, ReadsTelemetryAndNamesTheBadLine) {
  const auto rows = parse_telemetry_csv(kHeader + "0.00,2026-01-01T00:00:00.000Z,58.39964265,15.52180347,0.000,0,0,0,0.00,takeoff,1\r\n" +
                                            "0.10,u,58.4,15.5,1.5,0,0,0,90.00,<script>,0\n",
                                        "x");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[1][0].get<double>(), 0.1);
  EXPECT_EQ(rows[1][5], "<script>") << "kept as data; the page shows it as text";
  EXPECT_FALSE(rows[1][6].get<bool>());
  EXPECT_NE(error_of("").find("header"), std::string::npos);
  EXPECT_NE(error_of("t,lat\n").find(":1"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "0,u,58,15,0,0,0,0,0,m,1\n1,u,x,15,0,0,0,0,0,m,1\n").find(":3"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "0,u,58,15,0,0,0,0,0,m\n").find("11 comma-separated"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "0,u,91,15,0,0,0,0,0,m,1\n").find("lat in"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "0,u,58,15,0,0,0,0,0,m,2\n").find("on_ground"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "5,u,58,15,0,0,0,0,0,m,1\n4,u,58,15,0,0,0,0,0,m,1\n").find("in order"), std::string::npos);
  EXPECT_NE(error_of(kHeader + "nan,u,58,15,0,0,0,0,0,m,1\n").find("column t"), std::string::npos);
}

TEST(StationReplay, ServesAFinishedRunFolder) {
  const auto dir = std::filesystem::path(KESTREL_BINARY_DIR) / "tests/station/replay_run";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  EXPECT_THROW(load_replay(dir), core::InputError) << "no summary.json: not a finished run";
  write(dir / "summary.json", R"({"complete": true, "area": {"polygon": [[58.4, 15.52], [58.4, 15.524], [58.401, 15.524]]}})");
  EXPECT_THROW(load_replay(dir), core::InputError) << "no telemetry";
  write(dir / "telemetry_uav0.csv", kHeader + "0,u,58.4,15.52,0,0,0,0,0,takeoff,1\n1,u,58.4001,15.52,5,0,0,0,0,scan,0\n");
  write(dir / "telemetry_uav1.csv", kHeader + "0,u,58.4,15.523,0,0,0,0,0,takeoff,1\n");
  write(dir / "events.jsonl", R"({"uav":1,"certainty":0.9,"class":"person","event":"body_confirmed","id":1,"lat":58.4006,"lon":15.5228,"t":0.5})"
                              "\n");
  const auto j = json::parse(load_replay(dir));
  EXPECT_EQ(j["uavs"].size(), 2u);
  EXPECT_EQ(j["uavs"][0]["samples"].size(), 2u);
  ASSERT_EQ(j["events"].size(), 1u);
  EXPECT_EQ(j["events"][0]["kind"], "body_confirmed");

  auto c = test_config();
  c.run_dir = dir;
  Running s(c);
  const auto r = request(s.port(), http::verb::get, "/api/replay");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(json::parse(r.body)["uavs"].size(), 2u);
  EXPECT_TRUE(json::parse(request(s.port(), http::verb::get, "/api/state").body)["replay"].get<bool>());

  write(dir / "events.jsonl", "{\"t\": 1}\nnot json\n");
  try {
    load_replay(dir);
    ADD_FAILURE() << "a bad events line is refused";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("events.jsonl:2"), std::string::npos) << e.what();
  }
}
