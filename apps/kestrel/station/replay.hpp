// Replaying a finished run folder (`kestrel mission run --out DIR`) in the station: its per-UAV
// telemetry CSVs, events, summary, paths and saliency map gathered into one JSON document the page
// scrubs through with a time slider. The CSV reader is the station's own parser (fuzz/station).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace kestrel::station {

/// `j` as compact JSON text; invalid UTF-8 in strings (a chart state, a file's bytes) becomes U+FFFD
/// instead of an exception.
inline std::string json_text(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

/// A whole file; throws core::InputError(file, `expected`) when it cannot be read.
std::string read_text(const std::filesystem::path& file, const std::string& expected = "a readable file");

/// A telemetry_uavN.csv (tasks::telemetry_header() columns) as [[t, lat, lon, alt, yaw, mode,
/// on_ground], ...]. Throws core::InputError naming `source`, the line and what was expected.
nlohmann::json parse_telemetry_csv(const std::string& text, const std::string& source);

/// The whole folder: {"dir", "summary", "paths", "saliency", "uavs": [{"id", "samples"}], "events"}.
/// Throws core::InputError when it is not a finished run (no summary.json) or a file is malformed.
std::string load_replay(const std::filesystem::path& dir);

}  // namespace kestrel::station
