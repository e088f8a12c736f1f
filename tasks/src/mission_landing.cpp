// The mission's landing on the pad's marker (see mission_landing.hpp).
#include "kestrel/tasks/mission_landing.hpp"

#include "kestrel/core/input_error.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/sim/pad_camera.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"

namespace kestrel::tasks {

LandingKind parse_landing(const std::string& name) {
  if (name == "home") return LandingKind::Home;
  if (name == "marker") return LandingKind::Marker;
  throw core::InputError("--landing", "expected 'home' or 'marker', got '" + name + "'");
}

struct MarkerLandingRig::Impl {
  kernel::sim::SimulatedUav& uav;
  kernel::sim::PadCamera camera;
};

namespace {
kernel::sim::PadCameraParams pad_at_home(std::uint64_t seed) {
  kernel::sim::PadCameraParams p;
  p.pad_ne_m = Eigen::Vector2d::Zero();
  p.pad_size_m = 1.0;
  p.marker_id = 0;
  p.seed = seed;
  return p;
}
}  // namespace

MarkerLandingRig::MarkerLandingRig(kernel::sim::SimulatedUav& uav, const gis::LatLonAlt& home, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(Impl{uav, kernel::sim::PadCamera(uav.airframe().body(), home, pad_at_home(seed))})) {}

MarkerLandingRig::~MarkerLandingRig() = default;

void MarkerLandingRig::attach(kernel::FlightNode& node) const { node.set_landing_target_source(&impl_->camera.target()); }

void MarkerLandingRig::tick(double t_s, const std::string& mode) {
  if (mode == "land") impl_->camera.step(t_s, impl_->uav.flight_stack().nav());
}

double MarkerLandingRig::landing_error_m() const {
  return (impl_->uav.airframe().true_state().pos_ned_m.head<2>() - impl_->camera.params().pad_ne_m).norm();
}

int MarkerLandingRig::frames() const { return impl_->camera.tracker().frames(); }
int MarkerLandingRig::pad_seen() const { return impl_->camera.tracker().seen(); }

}  // namespace kestrel::tasks
