// Push-button mission: plan the lawnmower, fly it with the flight node on the executive in injected time.
#include "kestrel/tasks/mission.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "mission_flight.hpp"

namespace kestrel::tasks {

namespace detail {

/// Forwards every macrostep to the caller's sink and remembers the states entered.
class RecordingSink final : public hcsm::TraceSink {
 public:
  explicit RecordingSink(hcsm::TraceSink* next) : next_(next) {}
  void macrostep(const hcsm::MacrostepRecord& r) override {
    for (const auto& s : r.entered)
      if (entered_.empty() || entered_.back() != s) entered_.push_back(s);
    for (const auto& l : r.logs)
      if (l.rfind("outcome: ", 0) == 0) outcome_ = l.substr(9);
    if (next_) next_->macrostep(r);
  }
  const std::vector<std::string>& entered() const { return entered_; }
  /// The chart's last log labelled "outcome" (why the mission ended early), or empty.
  const std::string& outcome() const { return outcome_; }

 private:
  hcsm::TraceSink* next_;
  std::vector<std::string> entered_;
  std::string outcome_;
};

double path_length(const std::vector<Eigen::Vector2d>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

namespace {

gis::LatLonAlt home_of(const MissionConfig& cfg) {
  const bool has_area = !cfg.area.vertices.empty();
  if (has_area) validate_area(cfg.area);
  if (!has_area && !cfg.home) throw AreaError("mission: neither an area nor a home to fly from");
  if (!has_area && cfg.path_enu_m.empty()) throw AreaError("mission: neither an area nor a path to fly");
  auto h = cfg.home.value_or(has_area ? default_home(cfg.area) : gis::LatLonAlt{});
  h.alt_m = 0;
  return h;
}

}  // namespace

VehicleFlight::VehicleFlight(const MissionConfig& cfg, hcsm::TraceSink* trace, const std::string& name)
    : frame_(home_of(cfg)) {
  r_.home = home_of(cfg);
  for (const auto& v : cfg.area.vertices) r_.area_en.push_back(frame_.to_en(v));

  // Plan: the path given, or lawnmower lines spaced by the camera footprint at scan height.
  std::vector<Eigen::Vector3d> scan_ned;
  double scan_alt_min = cfg.alt_m, scan_alt_max = cfg.alt_m;
  if (!cfg.path_enu_m.empty()) {
    r_.swath_width_m = cfg.swath_m > 0 ? cfg.swath_m : cfg.camera.swath_width_m(cfg.alt_m);
    r_.line_spacing_m = cfg.swath_m;
    for (const auto& p : cfg.path_enu_m) {
      r_.scan_path_en.push_back(p.head<2>());
      scan_ned.push_back(kernel::HomeFrame::ned_of_en(p.head<2>(), p.z()));
      scan_alt_min = std::min(scan_alt_min, p.z()), scan_alt_max = std::max(scan_alt_max, p.z());
    }
  } else {
    r_.swath_width_m = cfg.camera.swath_width_m(cfg.alt_m);
    r_.line_spacing_m = cfg.camera.line_spacing_m(cfg.alt_m);
    r_.scan_path_en = plan_lawnmower(r_.area_en, r_.line_spacing_m, Eigen::Vector2d::Zero());
    for (const auto& p : r_.scan_path_en) scan_ned.push_back(kernel::HomeFrame::ned_of_en(p, cfg.alt_m));
  }
  r_.planned_scan_length_m = path_length(r_.scan_path_en);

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
  for (const auto& p : cfg.rally_en_m) fc.rally_ne_m.emplace_back(p.y(), p.x());
  fc.failsafe.ground_link = true;  // the operator's station: up unless a fault drops it
  faults_ = kernel::sim::FaultSchedule(cfg.faults);
  structure_ = cfg.structure;
  facade_camera_ = cfg.facade_camera;
  earlier_scans_ = cfg.earlier_scans_en;
  sink_ = std::make_unique<RecordingSink>(trace);
  if (cfg.flown_vehicle) {
    if (!cfg.faults.empty() || parse_landing(cfg.landing) == LandingKind::Marker)
      throw AreaError("mission: faults and marker landing need the simulated vehicle, not an external one");
    node_ = std::make_unique<kernel::FlightNode>(fc, *cfg.flown_vehicle, sink_.get());
  } else {
    uav_ = std::make_unique<kernel::sim::SimulatedUav>(cfg.vehicle, r_.home, name);
    node_ = std::make_unique<kernel::FlightNode>(fc, uav_->vehicle(), sink_.get());
  }
  node_->set_path("scan", scan_ned);
  if (uav_ && parse_landing(cfg.landing) == LandingKind::Marker) {  // --landing marker: the pad's camera
    marker_landing_ = std::make_unique<MarkerLandingRig>(*uav_, r_.home, cfg.vehicle.seed);
    marker_landing_->attach(*node_);
  }

  // Rough duration estimate for the progress line only.
  const double transit = scan_ned.empty() ? 0 : scan_ned.front().head<2>().norm();
  estimate_s_ = 2 * cfg.alt_m / 1.5 + 2 * transit / cfg.transit_speed_mps +
                r_.planned_scan_length_m / cfg.scan_speed_mps + 20;
  ticks_per_sample_ = std::max(1L, std::lround(cfg.control_rate_hz / cfg.telemetry_rate_hz));
}

VehicleFlight::~VehicleFlight() = default;

void VehicleFlight::sample(kernel::Time t) {
  const auto& s = node_->state();
  TelemetrySample ts;
  ts.t_s = kernel::to_seconds(t);
  ts.pos_ned_m = s.pos_ned_m;
  ts.vel_ned_mps = s.vel_ned_mps;
  ts.position = frame_.to_geodetic(s.pos_ned_m);
  ts.yaw_deg = s.yaw_rad * 180.0 / std::numbers::pi;
  ts.mode = node_->mode();
  ts.on_ground = s.on_ground;
  if (const auto g = node_->vehicle().status().gimbal) ts.pan_deg = g->pan_deg, ts.tilt_deg = g->tilt_deg;
  if (on_sample) on_sample(ts);
  r_.telemetry.push_back(std::move(ts));
}

void VehicleFlight::start() {
  node_->set_ground_link(uav_ ? faults_.apply(0.0, uav_->airframe()) : true);
  node_->start(kernel::Time{0});
  sample(kernel::Time{0});
}

bool VehicleFlight::tick(kernel::Time t, double dt) {
  if (node_->finished()) return true;
  ++tick_;
  node_->set_ground_link(uav_ ? faults_.apply(kernel::to_seconds(t), uav_->airframe()) : true);
  if (structure_) {
    const auto [pan, tilt] = facade_aim(*structure_, node_->estimate().pos_ned_m, node_->estimate().yaw_rad);
    node_->set_ptu(pan, tilt);
  }
  node_->tick(t, dt);
  if (marker_landing_) marker_landing_->tick(kernel::to_seconds(t), node_->mode());
  const bool on_ground = node_->state().on_ground;
  if (was_on_ground_ && !on_ground && !lift_off_) lift_off_ = kernel::to_seconds(t);
  if (!was_on_ground_ && on_ground) touchdown_ = kernel::to_seconds(t);
  was_on_ground_ = on_ground;
  if (tick_ % ticks_per_sample_ == 0) sample(t);
  return node_->finished();
}

MissionResult& VehicleFlight::finish(kernel::Time t) {
  if (r_.telemetry.empty() || r_.telemetry.back().t_s < kernel::to_seconds(t) - 1e-9) sample(t);
  r_.finished = node_->finished();
  r_.landed = node_->state().on_ground;
  r_.sim_time_s = kernel::to_seconds(t);
  r_.flight_time_s = lift_off_ && touchdown_ ? *touchdown_ - *lift_off_ : 0;
  r_.modes_visited = sink_->entered();
  r_.landing_error_m = marker_landing_ ? marker_landing_->landing_error_m() : node_->state().pos_ned_m.head<2>().norm();
  r_.violations = node_->violations();
  r_.violation_count = node_->violation_count();
  r_.monitored = node_->monitored_rules();
  r_.failsafe_events = node_->failsafes().history();
  r_.outcome = sink_->outcome();

  std::vector<Eigen::Vector2d> flown, scanned;
  for (const auto& ts : r_.telemetry) {
    const Eigen::Vector2d en = kernel::HomeFrame::en_of_ned(ts.pos_ned_m);
    flown.push_back(en);
    if (ts.mode == "scan") scanned.push_back(en);
  }
  r_.flown_length_m = path_length(flown);
  r_.coverage = r_.area_en.empty() ? 0.0 : coverage_fraction(r_.area_en, scanned, r_.swath_width_m);
  r_.coverage_all_runs = r_.coverage;
  if (!r_.area_en.empty() && !earlier_scans_.empty()) {
    std::vector<SwathPath> tracks{{scanned, r_.swath_width_m}};
    for (const auto& track : earlier_scans_) tracks.push_back({track, r_.swath_width_m});
    r_.coverage_all_runs = coverage_fraction(r_.area_en, tracks);
  }
  if (structure_) {
    std::vector<CameraPose> poses;
    for (const auto& ts : r_.telemetry)
      if (ts.mode == "scan")
        poses.push_back({ts.pos_ned_m, (ts.yaw_deg + ts.pan_deg) * std::numbers::pi / 180, ts.tilt_deg * std::numbers::pi / 180});
    r_.facade = facade_coverage(*structure_, poses, facade_camera_);
  }
  return r_;
}

}  // namespace detail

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
                          const MissionProgress& progress, const TelemetryObserver& telemetry) {
  detail::VehicleFlight flight(cfg, trace);
  if (telemetry) flight.on_sample = telemetry;
  const double estimate = flight.estimate_s();
  const auto period = kernel::from_seconds(1.0 / cfg.control_rate_hz);
  const long ticks_per_progress = std::max(1L, std::lround(cfg.control_rate_hz));
  const long max_ticks = std::lround(cfg.max_time_s * cfg.control_rate_hz);

  // One loop on the executive: the flight node's control period (chart, law, vehicle), then the
  // mission's bookkeeping. Node time counts from 0 in whole periods, whatever the clock's epoch.
  long tick = 0;
  std::atomic<bool> done{false};
  kernel::Executive exec;
  exec.add_loop({"mission.flight", cfg.control_rate_hz, [&](kernel::Time, double dt) {
                   if (done.load()) return;
                   ++tick;
                   const kernel::Time t = period * tick;
                   const bool finished = flight.tick(t, dt);
                   if (progress && tick % ticks_per_progress == 0)
                     progress(kernel::to_seconds(t), flight.node().mode(),
                              std::min(0.99, kernel::to_seconds(t) / estimate));
                   if (finished || tick >= max_ticks) done = true;
                 }});
  flight.start();
  const kernel::Time until = clock.now() + period * max_ticks;
  if (auto* virtual_clock = dynamic_cast<kernel::VirtualClock*>(&clock))
    exec.run_lockstep(*virtual_clock, until, [&] { return done.load(); });
  else
    exec.run_realtime(clock, done, until);
  MissionResult r = flight.finish(period * tick);
  if (progress) progress(r.sim_time_s, flight.node().mode(), 1.0);
  return r;
}

}  // namespace kestrel::tasks
