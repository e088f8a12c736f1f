// What `kestrel mission run`'s two missions share (cmd_mission.cpp: the one-UAV lawnmower or plan;
// cmd_mission_sar.cpp: search and rescue with several UAVs): the output folder's marker and clearing,
// and reading a plan into the mission's settings.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "cli.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace kestrel::cli {

/// Stands in the output folder while a run writes it (removed when the run finished).
inline constexpr const char* kMarker = "INCOMPLETE";
/// The files a run writes (a previous run's are deleted when the next starts): summary.json,
/// flight.png, telemetry.csv, trace.jsonl, report.png, saliency.geojson/.kml, paths.geojson/.kml,
/// events.jsonl, scene.json, trace_uavN.jsonl, telemetry_uavN.csv.
bool is_run_output(const std::string& name);
/// A new folder runs/mission-YYYYmmdd-HHMMSS[-N] (the CLI is where wall time enters).
std::filesystem::path default_out_dir();
/// Creates `out`, puts the marker there, then deletes a previous run's outputs (nothing else).
void prepare_out_dir(const std::filesystem::path& out);
/// Fills `cfg` from a plan (path, home, speeds, survey area, swath, one-zone geofence); returns the
/// plan's flight for what else the caller needs (its whole fence).
tasks::PlanFlight config_from_plan(tasks::MissionConfig& cfg, const std::string& file, std::optional<double> alt,
                                   std::optional<double> speed);
/// The lawnmower's options (--home, --alt, --speed, --fov, --overlap) into `cfg`.
void configure_lawnmower(const Args& args, tasks::MissionConfig& cfg);
/// Runs `fly` (a mission), turning what a mission throws for bad input — a chart that does not load,
/// a monitoring rule that does not parse, an area or path the planner refuses — into InputError (exit 2).
template <class F>
auto flying(F&& fly) {
  try {
    return fly();
  } catch (const hcsm::LoadError& e) {
    throw InputError(e.what());
  } catch (const kernel::MonitorRuleError& e) {
    throw InputError(e.what());
  } catch (const tasks::AreaError& e) {
    throw InputError(e.what());
  } catch (const std::invalid_argument& e) {  // the planner refusing the path's options
    throw InputError(e.what());
  }
}

/// `kestrel mission run` as search and rescue (cmd_mission_sar.cpp).
int mission_sar(const Args& args);

}  // namespace kestrel::cli
