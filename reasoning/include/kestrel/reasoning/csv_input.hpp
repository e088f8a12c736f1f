// Tolerant readers for the CSV inputs of `kestrel traffic`: raw tracks (t,track_id,lat,lon — the GIS
// issue's TRACKS format) and matched positions (the MATCHED format of `kestrel gis match`, optionally with
// crossing_id and lat,lon columns). A bad row is reported with its line number and skipped — or, with
// `strict`, stops the read. Checked: field count, numbers (NaN and infinities rejected), coordinate ranges,
// time going backwards within a track, duplicate (track, time) rows. Header problems always throw.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kestrel::reasoning {

/// A CSV file that cannot be used: "source:line: what was expected".
struct CsvError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CsvIssue {
  int line = 0;
  std::string what;
};

struct TrackRow {
  double t_s = 0;
  std::string track;
  double lat_deg = 0, lon_deg = 0;
  int line = 0;
};

struct MatchedRow {
  double t_s = 0;
  std::string track;
  std::string road;       // empty off-road
  bool forward = true;
  double s_m = 0, offset_m = 0;
  int lane = -1;
  bool in_crossing = false;
  std::string crossing;   // optional column crossing_id
  double p = 0;
  double lat_deg = 0, lon_deg = 0;
  bool has_position = false;  // optional columns lat,lon
  int line = 0;
};

template <class Row>
struct CsvRead {
  std::vector<Row> rows;        // in time order (stable: ties keep file order)
  std::vector<CsvIssue> issues;  // every skipped row
};

CsvRead<TrackRow> parse_track_rows(std::string_view text, const std::string& source, bool strict);
CsvRead<MatchedRow> parse_matched_rows(std::string_view text, const std::string& source, bool strict);
/// Reads a whole file (CsvError when it cannot be opened).
std::string read_text_file(const std::string& path);

}  // namespace kestrel::reasoning
