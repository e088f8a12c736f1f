#include "kestrel/reasoning/csv_input.hpp"

#include <gtest/gtest.h>

using namespace kestrel::reasoning;

TEST(TracksCsv, BadRowsAreReportedWithTheirLineAndSkipped) {
  const std::string text =
      "track_id,t,lat,lon,extra\n"
      "a,0.0,58.41,15.62,x\n"
      "b,0.5,58.41,15.62,x\n"
      "a,0.1,NaN,15.62,x\n"       // 4: NaN
      "a,0.2,58.41,15.62\n"       // 5: field count
      "a,0.3,58.41,15.62,x\n"
      "a,0.3,58.41,15.62,x\n"     // 7: duplicate
      "a,0.25,58.41,15.62,x\n"    // 8: backwards
      "\"b\",0.6,91,15.62,x\n"    // 9: lat out of range
      "b,0.1,58.41,15.62,x\n";    // 10: backwards within b
  auto r = parse_track_rows(text, "tracks.csv", false);
  ASSERT_EQ(r.rows.size(), 3u);
  EXPECT_EQ(r.rows[0].t_s, 0.0);
  EXPECT_EQ(r.rows[1].track, "a");  // sorted by time across tracks: a@0.3 before b@0.5
  EXPECT_EQ(r.rows[1].t_s, 0.3);
  ASSERT_EQ(r.issues.size(), 6u);
  EXPECT_EQ(r.issues[0].line, 4);
  EXPECT_NE(r.issues[0].what.find("lat"), std::string::npos);
  EXPECT_EQ(r.issues[1].line, 5);
  EXPECT_EQ(r.issues[2].line, 7);
  EXPECT_NE(r.issues[2].what.find("duplicate"), std::string::npos);
  EXPECT_EQ(r.issues[3].line, 8);
  EXPECT_NE(r.issues[3].what.find("backwards"), std::string::npos);
  EXPECT_EQ(r.issues[4].line, 9);
  EXPECT_EQ(r.issues[5].line, 10);
  try {
    parse_track_rows(text, "tracks.csv", true);
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("tracks.csv:4: lat", 0), 0u) << e.what();
  }
}

TEST(TracksCsv, HeaderProblemsAreFatal) {
  EXPECT_THROW(parse_track_rows("", "f", false), CsvError);
  try {
    parse_track_rows("t,track,lat,lon\n", "f", false);
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("f:1: header row lacks column 'track_id'"), std::string::npos);
  }
}

TEST(MatchedCsv, ReadsTheGisMatchFormat) {
  auto r = parse_matched_rows(
      "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p\n"
      "0.0,7,r1,forward,10.5,1.2,0,0,0.9\n"
      "0.1,7,,,,,-1,0,0\n"
      "0.2,7,r1,sideways,10.5,1.2,0,0,0.9\n",
      "m.csv", false);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].road, "r1");
  EXPECT_TRUE(r.rows[1].road.empty());
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_EQ(r.issues[0].line, 4);
}
