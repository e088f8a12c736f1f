// Private to the station: the live state behind Station (station.cpp: requests and state; flight.cpp:
// the worker thread and coverage; replay.cpp: run folders).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/sar.hpp"
#include "replay.hpp"
#include "station.hpp"

namespace kestrel::station {

/// The fraction of an area seen by camera footprints: the area rasterised in cells of at most
/// 1 m (coarser for large areas, at most ~250,000 cells), a cell seen once its centre is inside a footprint.
class CoverageGrid {
 public:
  explicit CoverageGrid(const std::vector<gis::LatLonAlt>& area);
  void mark(const std::vector<gis::LatLonAlt>& footprint);
  double fraction() const { return inside_ ? static_cast<double>(seen_) / inside_ : 0.0; }

 private:
  gis::LocalFrame frame_;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<signed char> cells_;  ///< -1 outside the area, 0 not seen, 1 seen
  long inside_ = 0, seen_ = 0;
};

struct Station::Live {
  int run = 0;
  nlohmann::json plan;                     ///< {"area", "uavs", "pads"} or null
  struct Uav {
    nlohmann::json last;                   ///< the latest telemetry entry
    std::vector<std::array<double, 2>> trail;
    std::vector<std::string> failsafes;    ///< "t name"
    std::uint64_t violations = 0;
  };
  std::vector<Uav> uavs;
  nlohmann::json events = nlohmann::json::array();  ///< the last kMaxEvents
  nlohmann::json bodies = nlohmann::json::object(); ///< by id: the latest event of each body
  nlohmann::json result;                   ///< run_finished's summary, or null
  double t_s = 0, coverage = 0;
  long seq = 0;
};

inline constexpr std::size_t kMaxEvents = 2000;

/// The request's area (docs/STATION.md): "area": [[lat, lon], ...], or "file": {"name", "text"}
/// (.plan or GeoJSON, read by tasks::load_area_file), or neither (the default area).
tasks::Area request_area(const nlohmann::json& request);
/// Parses a request body: a JSON object (an empty body is {}). Throws core::InputError.
nlohmann::json parse_request(const std::string& body);
/// The default two-UAV search-and-rescue configuration of `kestrel mission run` on `area`, validated.
tasks::SarConfig sar_config(const StationConfig& cfg, const tasks::Area& area);
/// {"area", "uavs": [{id, alt_m, speed_mps, swath_m, spacing_m, part, path}], "pads", "scene_bodies"}
nlohmann::json plan_of(const tasks::SarConfig& c);
/// [[lat, lon], ...] of a polygon.
nlohmann::json latlon_array(const std::vector<gis::LatLonAlt>& ps);

}  // namespace kestrel::station
