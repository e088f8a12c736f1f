// Resuming a mission that ended early (a failsafe return, a landing): what a run leaves in its folder
// for a later `kestrel mission run --resume RUN_DIR` — the mission as it was configured (home, area,
// heights, speeds, swath, fence, rally points), its whole scan path, how far along it the vehicle got
// while scanning, and the tracks scanned so far by this run and the runs it resumed — and the
// configuration that flies only what is left. Written as resume.json (atomically) beside summary.json.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/tasks/mission.hpp"

namespace kestrel::tasks {

/// Where along a polyline: segment `segment` (from point segment to segment + 1), `fraction` of it.
struct PathProgress {
  std::size_t segment = 0;
  double fraction = 0;
};

/// How far along `path_en` the samples `track_en` (in flight order) got: each sample is projected on
/// the segments from the current one to three ahead (nearest within `tolerance_m`; farther samples are
/// skipped), never moving back. Before any sample: segment 0, fraction 0.
PathProgress progress_along(const std::vector<Eigen::Vector2d>& path_en, const std::vector<Eigen::Vector2d>& track_en,
                            double tolerance_m = 10.0);

struct ResumeState {
  MissionConfig mission;                  ///< home, area, alt, speeds, swath, fence, rally points (no faults, no chart)
  std::vector<Eigen::Vector3d> path_enu_m;  ///< the whole scan path of the run (east, north, up from home)
  PathProgress progress;                  ///< how far it was scanned
  bool complete = false;                  ///< the whole path was scanned
  std::vector<std::vector<Eigen::Vector2d>> scanned_en;  ///< tracks scanned, every run so far
  int runs = 1;                           ///< runs so far (this one included)
};

/// What run `r` of `config` leaves for a resume; `earlier` is the state it resumed from, or null.
ResumeState resume_state(const MissionConfig& config, const MissionResult& r, const ResumeState* earlier);
/// The path left: from `back_m` before where scanning stopped (not before the path's start) to the end.
std::vector<Eigen::Vector3d> path_left(const ResumeState& s, double back_m = 5.0);
/// The mission that flies what is left: `s.mission` with path_left as its path and the tracks
/// scanned so far as earlier_scans_en (the chart is the caller's to set). Throws core::InputError
/// when nothing is left.
MissionConfig resume_config(const ResumeState& s, const std::string& source);

void write_resume_json(const ResumeState& s, const std::filesystem::path& file);
/// Reads resume.json; throws core::InputError naming the file and what was expected.
ResumeState read_resume_json(const std::filesystem::path& file);

}  // namespace kestrel::tasks
