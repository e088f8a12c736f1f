// The tracks and matched CSV readers (one policy for `gis match` and `traffic`: errors name file, line,
// column and what was expected; bad rows stop the read or, on request, are skipped and kept) and the
// matched CSV writer.
#include "kestrel/gis/tracks_csv.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

std::string error_of(const std::string& text, const CsvReadOptions& o = {}) {
  try {
    parse_track_rows(text, "t.csv", o);
  } catch (const core::InputError& e) {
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
  // Aliases and case: T_S, ID, Latitude, Longitude; a quoted field may hold a newline.
  auto w = parse_track_rows("T_S,ID,Latitude,Longitude\n0,\"a\nb\",58,15\n1,c,58,15\n", "t.csv");
  ASSERT_EQ(w.rows.size(), 2u);
  EXPECT_EQ(w.rows[0].obs.track_id, "a\nb");
  EXPECT_EQ(w.rows[1].line, 4);
}

TEST(TracksCsv, ErrorsNameTheLineTheColumnAndWhatWasExpected) {
  EXPECT_EQ(error_of(""), "t.csv: empty file: expected a header row with t,track_id,lat,lon");
  EXPECT_EQ(error_of("t,track_id,lat\n"), "t.csv:1: header: expected a column 'lon' (needs at least t,track_id,lat,lon)");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,a,58,15\n1,a,58\n"), "t.csv:3: expected 4 fields as in the header, found 3");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,a,nan,15\n"), "t.csv:2:5: lat: expected a finite number, found 'nan'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,a,58,1e999\n"), "t.csv:2:8: lon: expected a finite number, found '1e999'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,a,91,15\n"), "t.csv:2:5: lat: expected a latitude in [-90, 90], found '91'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,\"a,58,15\n"), "t.csv:2:3: unterminated quoted field: expected a closing '\"'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0, ,58,15\n"), "t.csv:2:3: track_id: expected a non-empty id");
  try {
    read_tracks_csv(test::fixture("tracks_bad.csv"));
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()), test::fixture("tracks_bad.csv") + ":3:10: lon: expected a finite number, found 'east'");
    EXPECT_EQ(e.line, 3);
    EXPECT_EQ(e.column, 10);
  }
  EXPECT_THROW(read_tracks_csv(test::fixture("no_such_tracks.csv")), core::InputError);
}

// A time beyond +-1e10 s (here 1e300) is an error at its line; before, the row was taken and the rest of
// its track was silently lost downstream (27 -> 9 events on a SUMO scenario).
TEST(TracksCsv, TimesOutOfRangeAreErrorsAtTheirLine) {
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0,a,58,15\n1e300,a,58,15\n2,a,58,15\n"),
            "t.csv:3:1: t: expected a time in seconds within +-1e10, found '1e300'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\n-2e10,a,58,15\n"), "t.csv:2:1: t: expected a time in seconds within +-1e10, found '-2e10'");
  EXPECT_EQ(error_of("t,track_id,lat,lon\ninf,a,58,15\n"), "t.csv:2:1: t: expected a finite number, found 'inf'");
  EXPECT_EQ(parse_track_rows("t,track_id,lat,lon\n1.7e9,a,58,15\n", "t.csv").rows.size(), 1u);  // UNIX time is fine
}

// Lines and columns are bounded: a 10-million-column header fails at its 257th column (the readers
// took 619 MB for it), a line longer than the bound at the byte past it.
TEST(TracksCsv, LinesAndColumnsAreBounded) {
  std::string wide = "t,track_id,lat,lon";
  for (int i = 0; i < 300; ++i) wide += ",c";
  EXPECT_EQ(error_of(wide + "\n"), "t.csv:1:524: expected at most 256 columns");
  CsvReadOptions small;
  small.max_line_bytes = 32;
  small.max_columns = 5;
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0," + std::string(40, 'x') + ",58,15\n", small),
            "t.csv:2:33: expected a line of at most 32 bytes");
  EXPECT_EQ(error_of("t,track_id,lat,lon,a,b\n", small), "t.csv:1:22: expected at most 5 columns");
  // Skipping bad rows does not skip the limits.
  small.skip_bad_rows = true;
  EXPECT_EQ(error_of("t,track_id,lat,lon\n0," + std::string(40, 'x') + ",58,15\n", small),
            "t.csv:2:33: expected a line of at most 32 bytes");
}

TEST(TracksCsv, BadRowsStopTheReadOrAreSkippedAndKept) {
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
  CsvReadOptions skip;
  skip.skip_bad_rows = true;
  auto r = parse_track_rows(text, "tracks.csv", skip);
  ASSERT_EQ(r.rows.size(), 3u);  // in file order
  EXPECT_EQ(r.rows[0].obs.t_s, 0.0);
  EXPECT_EQ(r.rows[1].obs.track_id, "b");
  EXPECT_EQ(r.rows[2].obs.t_s, 0.3);
  EXPECT_EQ(r.rows[2].line, 6);
  ASSERT_EQ(r.skipped.size(), 6u);
  const int lines[] = {4, 5, 7, 8, 9, 10};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(r.skipped[i].line, lines[i]) << r.skipped[i].what();
  EXPECT_NE(r.skipped[0].expected.find("lat"), std::string::npos);
  EXPECT_NE(r.skipped[2].expected.find("duplicate"), std::string::npos);
  EXPECT_NE(r.skipped[3].expected.find("backwards"), std::string::npos);
  // The default policy stops at the first bad row with the same error.
  EXPECT_EQ(error_of(text), std::string("t.csv:4:7: lat: expected a finite number, found 'NaN'"));
  EXPECT_EQ(std::string(r.skipped[0].what()), "tracks.csv:4:7: lat: expected a finite number, found 'NaN'");
}

TEST(MatchedCsv, ReadsTheGisMatchFormat) {
  const std::string header = "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p\n";
  CsvReadOptions skip;
  skip.skip_bad_rows = true;
  auto r = parse_matched_rows(header +
                                  "0.0,7,r1,forward,10.5,1.2,0,0,0.9\n"
                                  "0.1,7,,,,,-1,0,0\n"
                                  "0.2,7,r1,sideways,10.5,1.2,0,0,0.9\n",
                              "m.csv", skip);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].road, "r1");
  EXPECT_EQ(r.rows[0].lane, 0);
  EXPECT_TRUE(r.rows[1].road.empty());
  EXPECT_EQ(r.rows[1].lane, -1);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_EQ(r.skipped[0].line, 4);
  EXPECT_EQ(std::string(r.skipped[0].what()), "m.csv:4:10: direction: expected forward or backward, found 'sideways'");
  // The written format reads back; lat/lon, when present, are checked like a track's.
  auto back = parse_matched_rows(std::string(matched_csv_header()) + ",crossing_id,lat,lon\n1.000,7,r1,backward,3.00,-1.00,1,1,0.5,x1,58.4,15.6\n",
                                 "m.csv");
  ASSERT_EQ(back.rows.size(), 1u);
  EXPECT_FALSE(back.rows[0].forward);
  EXPECT_TRUE(back.rows[0].in_crossing);
  EXPECT_EQ(back.rows[0].crossing, "x1");
  EXPECT_TRUE(back.rows[0].has_position);
  try {
    parse_matched_rows(header + "0,7,r1,forward,1,1,0,0,0.9\n0.1,7,r1,forward,1,1,2.5,0,0.9\n", "m.csv");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "m.csv:3:22: lane: expected a whole number, found '2.5'");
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
