// Push-button mission: plan the lawnmower, fly it with the flight node on the executive in injected time.
#include "kestrel/tasks/mission.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <optional>

#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"
#include "kestrel/tasks/mission_landing.hpp"

namespace kestrel::tasks {

namespace {

/// Forwards every macrostep to the caller's sink and remembers the states entered.
class RecordingSink final : public hcsm::TraceSink {
 public:
  explicit RecordingSink(hcsm::TraceSink* next) : next_(next) {}
  void macrostep(const hcsm::MacrostepRecord& r) override {
    for (const auto& s : r.entered)
      if (entered_.empty() || entered_.back() != s) entered_.push_back(s);
    if (next_) next_->macrostep(r);
  }
  const std::vector<std::string>& entered() const { return entered_; }

 private:
  hcsm::TraceSink* next_;
  std::vector<std::string> entered_;
};

double path_length(const std::vector<Eigen::Vector2d>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

}  // namespace

gis::LatLonAlt default_home(const Area& area) {
  gis::LocalFrame f(area.vertices.front());
  double emin = INFINITY, emax = -INFINITY, nmin = INFINITY;
  for (const auto& v : area.vertices) {
    auto e = f.to_enu(v);
    emin = std::min(emin, e.e_m), emax = std::max(emax, e.e_m), nmin = std::min(nmin, e.n_m);
  }
  auto h = f.to_geodetic(gis::Enu{(emin + emax) / 2, nmin - 40.0, 0});
  h.alt_m = 0;
  return h;
}

std::vector<kernel::MonitorRule> default_mission_monitors() {
  return {
      {"scan_height", "always (in.scan -> state.alt_m > mission.scan_alt_min_m && state.alt_m < mission.scan_alt_max_m)", true},
      {"ceiling", "always state.alt_m < mission.ceiling_m", true},
      {"speed_envelope", "always state.speed_mps < mission.max_speed_mps", true},
      {"landing_done", "always (in.land -> eventually[0,120] state.on_ground)", true},
  };
}

MissionResult run_mission(const MissionConfig& cfg, kernel::Clock& clock, hcsm::TraceSink* trace,
                          const MissionProgress& progress) {
  const bool has_area = !cfg.area.vertices.empty();
  if (has_area) validate_area(cfg.area);
  if (!has_area && !cfg.home) throw AreaError("mission: neither an area nor a home to fly from");
  if (!has_area && cfg.path_enu_m.empty()) throw AreaError("mission: neither an area nor a path to fly");
  MissionResult r;
  r.home = cfg.home.value_or(has_area ? default_home(cfg.area) : gis::LatLonAlt{});
  r.home.alt_m = 0;
  const kernel::HomeFrame frame(r.home);
  for (const auto& v : cfg.area.vertices) r.area_en.push_back(frame.to_en(v));

  // Plan: the path given, or lawnmower lines spaced by the camera footprint at scan height.
  std::vector<Eigen::Vector3d> scan_ned;
  double scan_alt_min = cfg.alt_m, scan_alt_max = cfg.alt_m;
  if (!cfg.path_enu_m.empty()) {
    r.swath_width_m = cfg.swath_m > 0 ? cfg.swath_m : cfg.camera.swath_width_m(cfg.alt_m);
    r.line_spacing_m = cfg.swath_m;
    for (const auto& p : cfg.path_enu_m) {
      r.scan_path_en.push_back(p.head<2>());
      scan_ned.push_back(kernel::HomeFrame::ned_of_en(p.head<2>(), p.z()));
      scan_alt_min = std::min(scan_alt_min, p.z()), scan_alt_max = std::max(scan_alt_max, p.z());
    }
  } else {
    r.swath_width_m = cfg.camera.swath_width_m(cfg.alt_m);
    r.line_spacing_m = cfg.camera.line_spacing_m(cfg.alt_m);
    r.scan_path_en = plan_lawnmower(r.area_en, r.line_spacing_m, Eigen::Vector2d::Zero());
    for (const auto& p : r.scan_path_en) scan_ned.push_back(kernel::HomeFrame::ned_of_en(p, cfg.alt_m));
  }
  r.planned_scan_length_m = path_length(r.scan_path_en);

  kernel::FlightNodeConfig fc;
  fc.chart = cfg.chart;
  fc.parameters = {{"alt_m", cfg.alt_m},
                   {"scan_speed_mps", cfg.scan_speed_mps},
                   {"transit_speed_mps", cfg.transit_speed_mps},
                   {"scan_alt_min_m", scan_alt_min - 5},
                   {"scan_alt_max_m", scan_alt_max + 5},
                   {"ceiling_m", scan_alt_max + 20},
                   {"max_speed_mps", std::max(cfg.transit_speed_mps, cfg.scan_speed_mps) + 3},
                   {"landing_marker", parse_landing(cfg.landing) == LandingKind::Marker ? 1.0 : 0.0}};
  fc.monitors = cfg.monitors;
  fc.geofence = cfg.geofence;
  RecordingSink sink(trace);
  kernel::sim::SimulatedUav uav(cfg.vehicle, r.home, "uav");
  kernel::FlightNode node(fc, uav.vehicle(), &sink);
  node.set_path("scan", scan_ned);
  std::optional<MarkerLandingRig> marker_landing;  // --landing marker: the pad's camera
  if (parse_landing(cfg.landing) == LandingKind::Marker) marker_landing.emplace(uav, r.home, cfg.vehicle.seed);
  if (marker_landing) marker_landing->attach(node);

  // Rough duration estimate for the progress line only.
  double transit = scan_ned.empty() ? 0 : scan_ned.front().head<2>().norm();
  double estimate = 2 * cfg.alt_m / 1.5 + 2 * transit / cfg.transit_speed_mps +
                    r.planned_scan_length_m / cfg.scan_speed_mps + 20;

  const auto period = kernel::from_seconds(1.0 / cfg.control_rate_hz);
  const long ticks_per_sample = std::max(1L, std::lround(cfg.control_rate_hz / cfg.telemetry_rate_hz));
  const long ticks_per_progress = std::max(1L, std::lround(cfg.control_rate_hz));
  const long max_ticks = std::lround(cfg.max_time_s * cfg.control_rate_hz);

  auto sample = [&](kernel::Time t) {
    const auto& s = node.state();
    TelemetrySample ts;
    ts.t_s = kernel::to_seconds(t);
    ts.pos_ned_m = s.pos_ned_m;
    ts.vel_ned_mps = s.vel_ned_mps;
    ts.position = frame.to_geodetic(s.pos_ned_m);
    ts.yaw_deg = s.yaw_rad * 180.0 / std::numbers::pi;
    ts.mode = node.mode();
    ts.on_ground = s.on_ground;
    r.telemetry.push_back(std::move(ts));
  };

  // One loop on the executive: the flight node's control period (chart, law, vehicle), then the
  // mission's bookkeeping. Node time counts from 0 in whole periods, whatever the clock's epoch.
  long tick = 0;
  std::optional<double> lift_off, touchdown;
  bool was_on_ground = true;
  std::atomic<bool> done{false};
  kernel::Executive exec;
  exec.add_loop({"mission.flight", cfg.control_rate_hz, [&](kernel::Time, double dt) {
                   if (done.load()) return;
                   ++tick;
                   const kernel::Time t = period * tick;
                   node.tick(t, dt);
                   if (marker_landing) marker_landing->tick(kernel::to_seconds(t), node.mode());
                   const bool on_ground = node.state().on_ground;
                   if (was_on_ground && !on_ground && !lift_off) lift_off = kernel::to_seconds(t);
                   if (!was_on_ground && on_ground) touchdown = kernel::to_seconds(t);
                   was_on_ground = on_ground;
                   if (tick % ticks_per_sample == 0) sample(t);
                   if (progress && tick % ticks_per_progress == 0)
                     progress(kernel::to_seconds(t), node.mode(), std::min(0.99, kernel::to_seconds(t) / estimate));
                   if (node.finished() || tick >= max_ticks) done = true;
                 }});
  node.start(kernel::Time{0});
  sample(kernel::Time{0});
  const kernel::Time until = clock.now() + period * max_ticks;
  if (auto* virtual_clock = dynamic_cast<kernel::VirtualClock*>(&clock))
    exec.run_lockstep(*virtual_clock, until, [&] { return done.load(); });
  else
    exec.run_realtime(clock, done, until);
  if (tick % ticks_per_sample != 0) sample(period * tick);

  r.finished = node.finished();
  r.landed = node.state().on_ground;
  r.sim_time_s = kernel::to_seconds(period * tick);
  r.flight_time_s = lift_off && touchdown ? *touchdown - *lift_off : 0;
  r.modes_visited = sink.entered();
  r.landing_error_m = marker_landing ? marker_landing->landing_error_m() : node.state().pos_ned_m.head<2>().norm();
  r.violations = node.violations();
  r.violation_count = node.violation_count();
  r.monitored = node.monitored_rules();

  std::vector<Eigen::Vector2d> flown, scanned;
  for (const auto& ts : r.telemetry) {
    const Eigen::Vector2d en = kernel::HomeFrame::en_of_ned(ts.pos_ned_m);
    flown.push_back(en);
    if (ts.mode == "scan") scanned.push_back(en);
  }
  r.flown_length_m = path_length(flown);
  r.coverage = has_area ? coverage_fraction(r.area_en, scanned, r.swath_width_m) : 0.0;
  if (progress) progress(r.sim_time_s, node.mode(), 1.0);
  return r;
}

}  // namespace kestrel::tasks
