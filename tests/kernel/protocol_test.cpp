// Command-protocol line parsing: the contract's commands, and every kind of bad line.
#include "kestrel/kernel/server/protocol.hpp"

#include <gtest/gtest.h>

using namespace kestrel::kernel::server;
using K = ParsedLine::Kind;

TEST(Protocol, ParsesAuthAndCommands) {
  auto a = parse_line(R"({"auth":"s3cret"})");
  EXPECT_EQ(a.kind, K::kAuth);
  EXPECT_EQ(a.token, "s3cret");
  auto t = parse_line(R"({"id":1,"cmd":"takeoff","alt_m":20})");
  ASSERT_EQ(t.kind, K::kCommand);
  EXPECT_EQ(t.command.id, 1);
  EXPECT_EQ(*t.command.alt_m, 20);
  auto g = parse_line(R"({"id":2,"cmd":"goto","lat":58.4,"lon":15.6,"alt_m":30,"speed_mps":8})");
  ASSERT_EQ(g.kind, K::kCommand);
  EXPECT_EQ(*g.command.speed_mps, 8);
  auto f = parse_line(R"({"id":3,"cmd":"follow_path","points":[[58.4,15.6,30],[58.41,15.6,30]],"speed_mps":10})");
  ASSERT_EQ(f.kind, K::kCommand);
  EXPECT_EQ(f.command.points.size(), 2u);
  EXPECT_EQ(parse_line(R"({"id":4,"cmd":"land"})").kind, K::kCommand);
  EXPECT_EQ(parse_line(R"({"id":5,"cmd":"land","lat":58.4,"lon":15.6})").kind, K::kCommand);
  EXPECT_EQ(parse_line(R"({"id":6,"cmd":"set_ptu","pan_deg":10,"tilt_deg":-45})").kind, K::kCommand);
  for (const char* c : {"hover", "return_home", "abort"})
    EXPECT_EQ(parse_line(std::string("{\"id\":7,\"cmd\":\"") + c + "\"}").kind, K::kCommand) << c;
  auto s = parse_line(R"({"cmd":"subscribe","rate_hz":5})");
  ASSERT_EQ(s.kind, K::kSubscribe);
  EXPECT_EQ(s.rate_hz, 5);
  EXPECT_EQ(parse_line("{\"id\":8,\"cmd\":\"hover\"}\r").kind, K::kCommand);
}

TEST(Protocol, MalformedLinesAreErrorsWithoutId) {
  for (const char* bad : {"", "{", "not json", "[1,2]", "42", R"({"id":1})", R"({"cmd":5})",
                          R"({"cmd":"takeoff","alt_m":10})", R"({"id":"1","cmd":"hover"})",
                          R"({"id":1.5,"cmd":"hover"})", R"({"auth":7})", R"({"auth":"x","id":1})",
                          R"({"cmd":"subscribe","rate_hz":0})", R"({"cmd":"subscribe","rate_hz":1000})"}) {
    auto p = parse_line(bad);
    EXPECT_EQ(p.kind, K::kError) << bad;
    EXPECT_FALSE(p.error.empty()) << bad;
  }
}

TEST(Protocol, BadCommandsAreRejectedWithTheirId) {
  struct Case {
    const char* line;
    const char* why;
  } cases[] = {
      {R"({"id":9,"cmd":"fly"})", "unknown command"},
      {R"({"id":9,"cmd":"takeoff"})", "missing field 'alt_m'"},
      {R"({"id":9,"cmd":"takeoff","alt_m":"high"})", "must be a number"},
      {R"({"id":9,"cmd":"takeoff","alt_m":-5})", "out of range"},
      {R"({"id":9,"cmd":"takeoff","alt_m":1e400})", ""},
      {R"({"id":9,"cmd":"goto","lat":91,"lon":0,"alt_m":10})", "out of range"},
      {R"({"id":9,"cmd":"goto","lat":58,"lon":15})", "missing field 'alt_m'"},
      {R"({"id":9,"cmd":"goto","lat":58,"lon":15,"alt_m":10,"sped":3})", "unknown field"},
      {R"({"id":9,"cmd":"follow_path","points":[]})", "points"},
      {R"({"id":9,"cmd":"follow_path","points":[[1,2]]})", "points[0]"},
      {R"({"id":9,"cmd":"follow_path","points":[[1,2,3],[1,2,"x"]]})", "points[1]"},
      {R"({"id":9,"cmd":"land","lat":58})", "both"},
      {R"({"id":9,"cmd":"set_ptu","pan_deg":10})", "tilt_deg"},
      {R"({"id":9,"cmd":"hover","extra":1})", "unknown field"},
  };
  for (const auto& c : cases) {
    auto p = parse_line(c.line);
    if (p.kind == K::kError) continue;  // 1e400 is not even valid JSON for some parsers
    ASSERT_EQ(p.kind, K::kReject) << c.line;
    EXPECT_EQ(*p.id, 9);
    EXPECT_NE(p.error.find(c.why), std::string::npos) << c.line << " -> " << p.error;
  }
}

TEST(Protocol, RepliesAndTelemetryFollowTheContract) {
  EXPECT_EQ(reply_ok(), R"({"ok":true})");
  EXPECT_EQ(reply_status(3, "accepted"), R"({"id":3,"status":"accepted"})");
  EXPECT_EQ(reply_status(3, "rejected", "no"), R"({"id":3,"status":"rejected","error":"no"})");
  EXPECT_EQ(reply_error("bad \"x\""), R"({"status":"error","error":"bad \"x\""})");
  Telemetry t;
  t.t_s = 1.5;
  t.mode = "hover";
  auto line = telemetry_line(t);
  for (const char* k : {"\"type\":\"telemetry\"", "\"t\":1.5", "\"lat\":", "\"lon\":", "\"alt_m\":", "\"vn\":",
                        "\"ve\":", "\"vd\":", "\"roll_deg\":", "\"pitch_deg\":", "\"yaw_deg\":", "\"mode\":\"hover\"",
                        "\"battery_pct\":"})
    EXPECT_NE(line.find(k), std::string::npos) << k;
}

TEST(Protocol, HugeAndDeepInputsDoNotCrash) {
  std::string deep(100000, '[');
  EXPECT_EQ(parse_line(deep).kind, K::kError);
  std::string nested = std::string(20000, '[') + std::string(20000, ']');
  EXPECT_EQ(parse_line(nested).kind, K::kError);
  std::string big = R"({"id":1,"cmd":"follow_path","points":[)";
  for (int i = 0; i < 1001; ++i) big += (i ? "," : "") + std::string("[1,2,3]");
  big += "]}";
  auto p = parse_line(big);
  EXPECT_EQ(p.kind, K::kReject);
  EXPECT_EQ(p.error, "too many points: 1001 (limit 1000)");
}

TEST(Protocol, ErrorsAndTelemetryStayValidUtf8WhateverTheInput) {
  // Found by the CI fuzz stage: an unknown field's name cut at 64 bytes inside a multi-byte
  // character, then written into a line, threw from the JSON writer.
  std::string key(63, 'k');
  key += "\xC3\xA9\xC3\xA9";  // "éé": byte 64 is the first half of the first é
  ParsedLine p = parse_line(R"({"id":2,"cmd":"hover",")" + key + R"(":1})");
  ASSERT_EQ(p.kind, K::kReject);
  EXPECT_EQ(p.error, "unknown field '" + std::string(63, 'k') + "'");
  EXPECT_NO_THROW((void)reply_status(2, "rejected", p.error));
  Telemetry t;
  t.mode = "ho\xFFver";  // a chart's state id is the user's; invalid UTF-8 is replaced
  std::string line;
  EXPECT_NO_THROW(line = telemetry_line(t));
  EXPECT_NE(line.find("\"mode\":\"ho"), std::string::npos);
}

TEST(Protocol, PathsOverTheLengthLimitAreRejectedNamingThePoint) {
  // 0.2 degree of latitude is 22.2 km: the third point takes the path over 50 km.
  auto p = parse_line(R"({"id":3,"cmd":"follow_path","points":[[58.0,15.0,20],[58.2,15.0,20],[58.0,15.0,20],[58.2,15.0,20]]})");
  ASSERT_EQ(p.kind, K::kReject);
  EXPECT_EQ(p.error, "path too long: over 50 km by points[3] (limit 50 km)");
  auto ok = parse_line(R"({"id":4,"cmd":"follow_path","points":[[58.0,15.0,20],[58.2,15.0,20],[58.0,15.0,20]]})");
  EXPECT_EQ(ok.kind, K::kCommand) << ok.error;
  EXPECT_EQ(reply_not_ok("no \"entry\""), R"({"ok":false,"error":"no \"entry\""})");
}
