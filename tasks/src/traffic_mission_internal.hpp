// Internals of the traffic-watch mission: scoring the tracker against the simulation's truth (the FCD
// vehicles' centres) frame by frame.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/traffic_mission.hpp"

namespace kestrel::tasks::detail {

class TruthScorer {
 public:
  TruthScorer(const gis::LocalFrame& frame, const Area& area, double gate_m);
  /// One frame: the true vehicles and the tracked positions of time t (frames dt apart).
  void frame(double t, const std::vector<vision::VehicleState>& vehicles, const std::vector<vision::TrackPoint>& points, double dt);
  TrackerTruth result() const;

 private:
  const gis::LocalFrame& frame_;
  std::vector<std::pair<double, double>> area_en_;
  double gate_m_;
  TrackerTruth r_;
  double sum2_ = 0;
  std::uint64_t inside_frames_ = 0, inside_seen_ = 0;
  std::map<std::string, std::uint32_t> last_track_;                // vehicle -> its last track id
  std::map<std::uint32_t, std::map<std::string, int>> votes_;      // track -> vehicle -> positions
};

}  // namespace kestrel::tasks::detail
