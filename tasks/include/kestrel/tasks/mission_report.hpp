// Files a mission run leaves behind: telemetry.csv, summary.json and flight.png (a map of the area
// with the planned and flown paths). Each is complete or absent: written to a temporary file beside the
// target and renamed over it (core::AtomicFile). summary.json carries "complete": true; `kestrel mission
// run` writes it last, so a folder without it holds no finished run. The chart trace (trace.jsonl) is
// written live, a line at a time, by the trace sink.
#pragma once

#include <filesystem>

#include "kestrel/tasks/mission.hpp"

namespace kestrel::tasks {

/// Header `t,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground`; fixed-precision numbers so that the
/// same run gives the same bytes.
void write_telemetry_csv(const MissionResult& r, const std::filesystem::path& file);
void write_summary_json(const MissionResult& r, const MissionConfig& c, const std::filesystem::path& file);
void render_flight_png(const MissionResult& r, const std::filesystem::path& file);

}  // namespace kestrel::tasks
