// Files a mission run leaves behind: telemetry.csv, summary.json and flight.png (a map of the area
// with the planned and flown paths). The chart trace (trace.jsonl) is written live by the trace sink.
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
