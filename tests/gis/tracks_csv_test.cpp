// Tracks CSV reader (errors name file and line) and matched CSV writer.
#include "kestrel/gis/tracks_csv.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_tracks_csv(text, "t.csv");
  } catch (const GisError& e) {
    return e.what();
  }
  return "";
}

TEST(TracksCsv, ReadsColumnsInAnyOrderWithQuotesAndExtras) {
  auto v = parse_tracks_csv("\xEF\xBB\xBFlon,speed,lat,track_id,t\r\n15.6,3,58.4,\"car, 1\",0.5\r\n\r\n15.7,4,58.5,b,1\n", "t.csv");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].track_id, "car, 1");
  EXPECT_DOUBLE_EQ(v[0].t_s, 0.5);
  EXPECT_DOUBLE_EQ(v[0].lat_deg, 58.4);
  EXPECT_DOUBLE_EQ(v[1].lon_deg, 15.7);
}

TEST(TracksCsv, ErrorsNameTheLineAndTheColumn) {
  EXPECT_EQ(error_of(""), "t.csv: empty file, expected a header row t,track_id,lat,lon");
  EXPECT_NE(error_of("t,track_id,lat\n").find("t.csv:1: header has no column 'lon'"), std::string::npos);
  EXPECT_NE(error_of("t,track_id,lat,lon\n0,a,58,15\n1,a,58\n").find("t.csv:3: expected 4 fields, got 3"), std::string::npos);
  EXPECT_NE(error_of("t,track_id,lat,lon\n0,a,nan,15\n").find("t.csv:2: column lat: expected a finite number, got 'nan'"), std::string::npos);
  EXPECT_NE(error_of("t,track_id,lat,lon\n0,a,58,1e999\n").find("t.csv:2: column lon"), std::string::npos);
  EXPECT_NE(error_of("t,track_id,lat,lon\n0,a,91,15\n").find("t.csv:2: column lat: out of range"), std::string::npos);
  EXPECT_NE(error_of("t,track_id,lat,lon\n0,\"a,58,15\n").find("unterminated quoted field"), std::string::npos);
  try {
    read_tracks_csv(test::fixture("tracks_bad.csv"));
    FAIL();
  } catch (const GisError& e) {
    EXPECT_NE(std::string(e.what()).find("tracks_bad.csv:3: column lon: expected a finite number, got 'east'"), std::string::npos);
  }
}

TEST(MatchedCsv, RowsFollowTheContract) {
  EXPECT_EQ(matched_csv_header(), "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p");
  MatchResult m;
  m.t_s = 12.5;
  m.track_id = "7";
  m.road_id = "4227277";
  m.road_index = 3;
  m.direction = Direction::backward;
  m.s_m = 10.123;
  m.offset_m = -1.456;
  m.lane = 1;
  m.in_crossing = true;
  m.p = 0.87654;
  EXPECT_EQ(format_matched_row(m), "12.500,7,4227277,backward,10.12,-1.46,1,1,0.8765");
  MatchResult off;
  off.t_s = 1;
  off.track_id = "x,y";
  EXPECT_EQ(format_matched_row(off), "1.000,\"x,y\",,,,,,0,0");
}

}  // namespace
}  // namespace kestrel::gis
