// Files a search-and-rescue run leaves behind, each written whole (core::AtomicFile): summary.json,
// saliency.geojson / saliency.kml (the merged map), paths.geojson / paths.kml (the area, each UAV's
// part, planned and flown path), report.png (like the thesis's figure 2.15: the area, the paths,
// the bodies found with their certainty, the misses and the distractors). The per-UAV telemetry and
// traces are streamed while flying (telemetry_line / the CLI's trace sinks).
#pragma once

#include <filesystem>
#include <string>

#include "kestrel/tasks/sar.hpp"

namespace kestrel::tasks {

/// The streamed telemetry's header: `t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground`.
std::string telemetry_header();
/// One sample as a line of it; `utc_start_s` is the UTC (Unix seconds) of simulated time 0.
std::string telemetry_line(const TelemetrySample& s, double utc_start_s);
/// ISO 8601 UTC with milliseconds, e.g. 2026-01-01T00:01:02.300Z.
std::string utc_iso8601(double unix_s);

void write_sar_summary_json(const SarResult& r, const SarConfig& c, const std::filesystem::path& file);
void write_saliency_files(const SarResult& r, const SarConfig& c, const std::filesystem::path& dir);
void write_path_files(const SarResult& r, const SarConfig& c, const std::filesystem::path& dir);
void render_sar_report_png(const SarResult& r, const SarConfig& c, const std::filesystem::path& file);

}  // namespace kestrel::tasks
