// The CSV formats of tracks and matched positions — the one reader of each, used by `kestrel gis match`
// and `kestrel traffic` alike, so the same file gets the same answer (and the same error) whichever
// command reads it (the policy: docs/TRAFFIC.md, "Bad input").
//
// Tracks: a header row with at least t,track_id,lat,lon (aliases t_s, id, lat_deg/latitude,
// lon_deg/longitude; any order, any case; extra columns ignored), RFC 4180 quoting (quoted fields may
// hold commas, doubled quotes and newlines), an optional UTF-8 byte-order mark, blank lines ignored.
// Matched positions: the output of `kestrel gis match` (t,track_id,road_id,direction,s_m,offset_m,lane,
// in_crossing,p) with optional columns crossing_id, lat, lon.
//
// Policy: a bad row stops the read with a core::InputError naming the file, line, column (1-based byte
// column of the field) and what was expected; with `skip_bad_rows` it is left out and its error kept in
// `skipped` instead. Header problems, an over-long line or too many columns always stop the read.
// Checked on every row: field count as in the header, finite numbers, t within ±kMaxTimeS, latitude and
// longitude ranges, a non-empty track id, time not going backwards and no duplicate time within a track.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/map_matching.hpp"

namespace kestrel::gis {

/// |t| beyond this (about 317 years in seconds) is not a time: an error, not a silent overflow.
inline constexpr double kMaxTimeS = 1e10;

struct CsvReadOptions {
  bool skip_bad_rows = false;
  /// Bounds on one physical line and on the header's columns: a line or header beyond them is an
  /// error (its memory is never taken).
  std::size_t max_line_bytes = 1 << 16;
  std::size_t max_columns = 256;
};

/// One row of a tracks CSV and the line it starts on.
struct TrackRow {
  Observation obs;
  int line = 0;
};

/// One row of a matched CSV.
struct MatchedRow {
  double t_s = 0;
  std::string track;
  std::string road;       // empty off-road
  bool forward = true;
  double s_m = 0, offset_m = 0;
  int lane = -1;
  bool in_crossing = false;
  std::string crossing;   // optional column crossing_id ("crossing" when in a crossing without one)
  double p = 0;
  double lat_deg = 0, lon_deg = 0;
  bool has_position = false;  // optional columns lat,lon (both empty: no position)
  int line = 0;
};

/// Rows in file order, and the rows left out under skip_bad_rows (each error names its line).
template <class Row>
struct CsvRows {
  std::vector<Row> rows;
  std::vector<core::InputError> skipped;
};

CsvRows<TrackRow> parse_track_rows(std::string_view text, const std::string& source, const CsvReadOptions& options = {});
CsvRows<MatchedRow> parse_matched_rows(std::string_view text, const std::string& source,
                                       const CsvReadOptions& options = {});
/// A whole file's bytes (core::InputError when it cannot be read).
std::string read_text_file(const std::string& path);

/// The observations of a tracks CSV, in file order (the first bad row throws core::InputError).
std::vector<Observation> parse_tracks_csv(std::string_view text, const std::string& source);
std::vector<Observation> read_tracks_csv(const std::string& path);

/// The header row of the matched CSV (without newline).
std::string_view matched_csv_header();
/// One matched row (without newline). Numbers: t as given (%.3f), s_m/offset_m to the centimetre.
std::string format_matched_row(const MatchResult& m);

}  // namespace kestrel::gis
