// How the push-button mission lands (`kestrel mission run --landing home|marker`). "home": the chart's
// land_home() on the navigation (GPS) estimate, as always. "marker": the landing pad at home carries
// an ArUco marker (1 m pad, DICT_4X4_50 id 0); the simulated UAV's downward camera is rendered from its
// true pose while the chart is in its land state, the pad tracker places the pad with the UAV's
// estimate, and the chart's marker_land() (kernel/marker_landing.hpp) descends on it. The landing
// error is then the *true* horizontal distance from the pad's centre (the estimate's distance from
// home in "home" mode, as the missions issue reports it).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::kernel {
class FlightNode;
namespace sim {
class SimulatedUav;
}
}  // namespace kestrel::kernel

namespace kestrel::tasks {

enum class LandingKind { Home, Marker };
/// "home" or "marker"; throws core::InputError (source "--landing") otherwise.
LandingKind parse_landing(const std::string& name);

class MarkerLandingRig {
 public:
  /// The pad at `home` under `uav`, whose camera the rig renders; `uav` must outlive the rig.
  MarkerLandingRig(kernel::sim::SimulatedUav& uav, const gis::LatLonAlt& home, std::uint64_t seed);
  ~MarkerLandingRig();
  /// Gives the node the pad tracker as its landing target source.
  void attach(kernel::FlightNode& node) const;
  /// One control period at `t_s` with the chart in `mode`: a camera frame when one is due in "land".
  void tick(double t_s, const std::string& mode);
  /// The true horizontal distance of the UAV from the pad's centre.
  double landing_error_m() const;
  int frames() const;
  int pad_seen() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::tasks
