// The CSV formats of `kestrel gis match`: tracks in (header row with at least t,track_id,lat,lon in
// any order; extra columns ignored; RFC 4180 quoting) and matched positions out
// (t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "kestrel/gis/map_matching.hpp"

namespace kestrel::gis {

/// Parses a tracks CSV. Throws GisError "source:line: what was expected" on a missing column,
/// a wrong field count, a value that is not a finite number, or a coordinate out of range.
std::vector<Observation> parse_tracks_csv(std::string_view text, const std::string& source);
/// Reads and parses a file (GisError when it cannot be opened).
std::vector<Observation> read_tracks_csv(const std::string& path);

/// The header row of the matched CSV (without newline).
std::string_view matched_csv_header();
/// One matched row (without newline). Numbers: t as given (%.3f), s_m/offset_m to the centimetre.
std::string format_matched_row(const MatchResult& m);

}  // namespace kestrel::gis
