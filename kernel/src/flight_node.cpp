// Flight node: binds a chart's host calls to control laws, commands, failsafes and the vehicle (see
// flight_node.hpp). Single-threaded: the host calls submit(), tick() and the setters from one loop.
#include "kestrel/kernel/flight_node.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <deque>
#include <numbers>
#include <stdexcept>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/value.hpp"
#include "kestrel/kernel/sim/simulated_vehicle.hpp"
#include "kestrel/reasoning/mtl.hpp"

namespace kestrel::kernel {

namespace {
using hcsm::Value;
using Args = std::span<const Value>;

std::string arg_string(Args a, size_t i, const char* fn) {
  if (i >= a.size() || !a[i].is_string())
    throw std::runtime_error(std::string(fn) + ": argument " + std::to_string(i + 1) + " must be a string");
  return std::string(a[i].as_string());
}
double arg_number(Args a, size_t i, const char* fn) {
  if (i >= a.size() || !(a[i].is_double() || a[i].is_int()))
    throw std::runtime_error(std::string(fn) + ": argument " + std::to_string(i + 1) + " must be a number");
  return a[i].as_double();
}
constexpr double kDeg = 180.0 / std::numbers::pi;

struct PendingCommand {
  server::Command cmd;
  ReplyFn reply;
  std::vector<Eigen::Vector3d> path_ned;  ///< resolved target / path in the local frame
};
}  // namespace

struct FlightNode::Impl {
  FlightNodeConfig config;
  std::unique_ptr<PointMassVehicle> point_mass;
  std::unique_ptr<sim::SimulatedVehicle> rigid;
  gis::LocalFrame frame;
  FailsafeMonitor monitor;
  std::unique_ptr<ControlMode> mode;
  bool mode_reported = false;
  std::map<std::string, std::vector<Eigen::Vector3d>> paths;
  const LandingTargetSource* landing_source = nullptr;

  // Signal storage: read by the chart through pointers, refreshed every tick.
  double alt_m = 0, speed_mps = 0, dist_home_m = 0, battery_pct = 100;
  bool on_ground = true, gps_ok = true, ground_up = false, node_up = true, fence_inside = true;

  std::deque<PendingCommand> inbox;
  std::optional<PendingCommand> pending, active, ptu_pending;
  std::vector<std::string> events;

  hcsm::HostBindings bindings;
  std::shared_ptr<const hcsm::Chart> chart;
  std::unique_ptr<hcsm::Interpreter> interp;

  // Execution monitoring: the rules over the signals (named as the chart sees them) and in.<state>.
  std::unique_ptr<reasoning::MtlRuleSet> rules;
  std::vector<std::string> state_ids;  // the in.<state> signals, after the fixed ones
  std::vector<double> values;
  std::vector<reasoning::MtlViolation> fresh;
  std::vector<MonitorViolation> violations;  // the first kMaxKeptViolations of them
  std::uint64_t violation_count = 0;
  std::vector<MonitorRule> active_rules;     // the rules monitored (optional ones may be left out)
  static constexpr std::size_t kMaxKeptViolations = 10000;

  explicit Impl(FlightNodeConfig c)
      : config(std::move(c)), frame(config.home), monitor(config.failsafe, &config.geofence) {
    if (config.rigid_body) rigid = std::make_unique<sim::SimulatedVehicle>(*config.rigid_body, config.ekf);
    else point_mass = std::make_unique<PointMassVehicle>(config.vehicle);
  }

  const VehicleState& est() const { return rigid ? rigid->estimated_state() : point_mass->state(); }
  const VehicleState& truth() const { return rigid ? rigid->true_state() : point_mass->state(); }
  double max_speed() const {
    return rigid ? config.rigid_body->airframe.max_horiz_speed_mps : config.vehicle.max_horiz_speed_mps;
  }

  const std::vector<Eigen::Vector3d>& path(const std::string& name) const {
    auto it = paths.find(name);
    if (it == paths.end() || it->second.empty()) throw std::runtime_error("no path named '" + name + "'");
    return it->second;
  }

  void switch_to(std::unique_ptr<ControlMode> m) {
    mode = std::move(m);
    mode_reported = false;
  }

  std::string mode_text() const {
    std::string out;
    for (const auto& s : interp->configuration()) {
      if (!out.empty()) out += '+';
      out += s;
    }
    return out;
  }

  // --- commands -------------------------------------------------------------------------------
  static void reply(const PendingCommand& p, std::string_view status, std::string_view error = {}) {
    if (p.reply) p.reply(server::reply_status(p.cmd.id, status, error));
  }
  PendingCommand& need_active(const char* fn) {
    if (!active) throw std::runtime_error(std::string(fn) + ": no active command");
    return *active;
  }
  double cmd_speed(const PendingCommand& p) const {
    return p.cmd.speed_mps ? *p.cmd.speed_mps : config.default_speed_mps;
  }

  void bind() {
    auto& b = bindings;
    const auto& g = config.gains;
    b.function("takeoff", [this, g](Args a) {
      switch_to(make_takeoff(est(), arg_number(a, 0, "takeoff"), g));
      return Value(true);
    });
    b.function("hover", [this, g](Args) {
      switch_to(make_hover(est(), g));
      return Value(true);
    });
    b.function("idle", [this](Args) {
      mode.reset();
      return Value(true);
    });
    b.function("goto_path_start", [this, g](Args a) {
      const auto& p = path(arg_string(a, 0, "goto_path_start"));
      switch_to(make_goto(p.front(), arg_number(a, 1, "goto_path_start"), g));
      return Value(true);
    });
    b.function("follow_path", [this, g](Args a) {
      const auto& p = path(arg_string(a, 0, "follow_path"));
      switch_to(make_follow_path(p, arg_number(a, 1, "follow_path"), g));
      return Value(true);
    });
    b.function("follow_spline", [this, g](Args a) {
      const auto& p = path(arg_string(a, 0, "follow_spline"));
      std::vector<Eigen::Vector3d> pts{est().pos_ned_m};
      pts.insert(pts.end(), p.begin(), p.end());
      switch_to(make_follow_spline(pts, arg_number(a, 1, "follow_spline"), g));
      return Value(true);
    });
    b.function("return_home", [this, g](Args a) {
      Eigen::Vector3d home_above(0, 0, est().pos_ned_m.z());
      switch_to(make_goto(home_above, arg_number(a, 0, "return_home"), g));
      return Value(true);
    });
    b.function("land_home", [this, g](Args) {
      switch_to(make_land(Eigen::Vector2d::Zero(), g));
      return Value(true);
    });
    b.function("land_here", [this, g](Args) {
      switch_to(make_land(est().pos_ned_m.head<2>(), g));
      return Value(true);
    });
    b.function("land_at", [this, g](Args a) {
      switch_to(make_land({arg_number(a, 0, "land_at"), arg_number(a, 1, "land_at")}, g));
      return Value(true);
    });
    b.function("vision_land", [this, g](Args) {
      switch_to(make_vision_land(landing_source, g));
      return Value(true);
    });
    // Commands.
    b.function("begin_command", [this](Args) {
      if (!pending) return Value(false);
      if (active) reply(*active, "failed", "superseded by command " + std::to_string(pending->cmd.id));
      active = std::move(pending);
      pending.reset();
      reply(*active, "accepted");
      return Value(true);
    });
    b.function("command_done", [this](Args) {
      if (active) reply(*active, "done");
      active.reset();
      return Value(true);
    });
    b.function("command_failed", [this](Args a) {
      if (active) reply(*active, "failed", arg_string(a, 0, "command_failed"));
      active.reset();
      return Value(true);
    });
    b.function("reject_command", [this](Args a) {
      if (pending) reply(*pending, "rejected", arg_string(a, 0, "reject_command"));
      pending.reset();
      return Value(true);
    });
    b.function("takeoff_cmd", [this, g](Args) {
      switch_to(make_takeoff(est(), *need_active("takeoff_cmd").cmd.alt_m, g));
      return Value(true);
    });
    b.function("goto_cmd", [this, g](Args) {
      auto& p = need_active("goto_cmd");
      switch_to(make_goto(p.path_ned.back(), cmd_speed(p), g));
      return Value(true);
    });
    b.function("follow_cmd", [this, g](Args) {
      auto& p = need_active("follow_cmd");
      std::vector<Eigen::Vector3d> pts{est().pos_ned_m};
      pts.insert(pts.end(), p.path_ned.begin(), p.path_ned.end());
      switch_to(make_follow_spline(pts, cmd_speed(p), g));
      return Value(true);
    });
    b.function("land_cmd", [this, g](Args) {
      auto& p = need_active("land_cmd");
      Eigen::Vector2d at = p.cmd.lat ? Eigen::Vector2d(p.path_ned.back().head<2>()) : Eigen::Vector2d(est().pos_ned_m.head<2>());
      switch_to(make_land(at, g));
      return Value(true);
    });
    b.function("return_home_cmd", [this, g](Args) {
      auto& p = need_active("return_home_cmd");
      switch_to(make_goto(Eigen::Vector3d(0, 0, est().pos_ned_m.z()), cmd_speed(p), g));
      return Value(true);
    });
    b.signal("state.alt_m", &alt_m);
    b.signal("state.speed_mps", &speed_mps);
    b.signal("state.dist_home_m", &dist_home_m);
    b.signal("state.on_ground", &on_ground);
    b.signal("battery.pct", &battery_pct);
    b.signal("gps.ok", &gps_ok);
    b.signal("link.ground_up", &ground_up);
    b.signal("link.node_up", &node_up);
    b.signal("fence.inside", &fence_inside);
    for (auto& [name, value] : config.parameters) b.signal("mission." + name, &value);
  }

  // The signals the rules see, in the order run_monitors() fills them in.
  static constexpr const char* kMonitorSignals[] = {
      "state.alt_m", "state.speed_mps", "state.climb_mps", "state.dist_home_m", "state.on_ground", "battery.pct",
      "gps.ok", "link.ground_up", "link.node_up", "fence.inside"};

  void load_rules() {
    if (config.monitors.empty()) return;
    std::vector<std::string> names(std::begin(kMonitorSignals), std::end(kMonitorSignals));
    for (const auto& [name, value] : config.parameters) names.push_back("mission." + name);
    state_ids = chart->state_ids();
    for (const auto& id : state_ids) names.push_back("in." + id);
    rules = std::make_unique<reasoning::MtlRuleSet>(names);
    for (const auto& r : config.monitors) {
      if (r.optional && names_missing_state(r.formula)) continue;
      const bool good_name = !r.name.empty() && std::all_of(r.name.begin(), r.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
      });
      const std::string where = r.origin.empty() ? std::string() : r.origin + ": ";
      if (!good_name)
        throw MonitorRuleError(where + "monitor rule '" + r.name + "': a name is letters, digits, '_', '-' or '.'");
      try {
        rules->add(r.name, r.formula);
      } catch (const reasoning::MtlParseError& e) {
        const std::string at = r.origin.empty() ? "column " + std::to_string(e.column) + ": "
                                                : r.origin + ":" + std::to_string(r.origin_column + e.column - 1) + ": ";
        std::string why = e.what();  // "col N: what was expected": the column is in `at` already
        if (why.rfind("col ", 0) == 0 && why.find(": ") != std::string::npos) why = why.substr(why.find(": ") + 2);
        throw MonitorRuleError(at + "monitor rule '" + r.name + "': " + why);
      }
      active_rules.push_back(r);
    }
    values.assign(names.size(), 0.0);
  }

  // Does the formula name a chart state (in.<id>) the chart does not have?
  bool names_missing_state(const std::string& f) const {
    const auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; };
    for (std::size_t i = f.find("in."); i != std::string::npos; i = f.find("in.", i + 1)) {
      if (i > 0 && ident(f[i - 1])) continue;
      std::size_t j = i + 3;
      while (j < f.size() && ident(f[j])) ++j;
      if (std::find(state_ids.begin(), state_ids.end(), f.substr(i + 3, j - i - 3)) == state_ids.end()) return true;
    }
    return false;
  }

  void run_monitors(Time now) {
    if (!rules) return;
    const auto& s = est();
    std::size_t k = 0;
    values[k++] = alt_m;
    values[k++] = speed_mps;
    values[k++] = -s.vel_ned_mps.z();
    values[k++] = dist_home_m;
    values[k++] = on_ground;
    values[k++] = battery_pct;
    values[k++] = gps_ok;
    values[k++] = ground_up;
    values[k++] = node_up;
    values[k++] = fence_inside;
    for (const auto& [name, value] : config.parameters) values[k++] = value;
    for (const auto& id : state_ids) values[k++] = interp->is_active(id) ? 1.0 : 0.0;
    fresh.clear();
    const double t = to_seconds(now);
    rules->step(t, values, fresh);
    for (const auto& v : fresh) {
      ++violation_count;
      if (violations.size() < kMaxKeptViolations) violations.push_back({v.name, v.t_s});
      interp->enqueue({"monitor." + v.name, Value(v.t_s)});
    }
  }

  void refresh_signals() {
    const auto& s = est();
    alt_m = s.alt_m();
    speed_mps = s.vel_ned_mps.norm();
    dist_home_m = s.pos_ned_m.head<2>().norm();
    on_ground = s.on_ground;
    if (rigid) battery_pct = rigid->body().battery().percent();
    gps_ok = monitor.gps_ok();
    fence_inside = monitor.fence_inside();
  }

  Eigen::Vector3d to_ned(double lat, double lon, double alt) const {
    auto n = frame.to_ned(gis::LatLonAlt{lat, lon, config.home.alt_m});
    return {n.n_m, n.e_m, -alt};
  }

  /// Checks a command against the vehicle and the geofence; fills the resolved path. Returns the
  /// reason to reject it, or an empty string.
  std::string validate(PendingCommand& p) const {
    const auto& c = p.cmd;
    const auto& s = est();
    const bool airborne = !s.on_ground;
    const Eigen::Vector3d here = s.pos_ned_m;
    const Geofence& fence = config.geofence;
    if (c.speed_mps && *c.speed_mps > max_speed())
      return "speed_mps " + std::to_string(*c.speed_mps) + " exceeds the vehicle's " + std::to_string(max_speed()) + " m/s";
    std::vector<Eigen::Vector3d> check;
    if (c.name == "takeoff") {
      if (rigid && !monitor.gps_ok()) return "no GPS: take-off needs a position fix";
      check = {here, Eigen::Vector3d(here.x(), here.y(), -*c.alt_m)};
    } else if (c.name == "goto") {
      if (!airborne) return "on the ground: take off first";
      p.path_ned = {to_ned(*c.lat, *c.lon, *c.alt_m)};
      check = {here, p.path_ned.back()};
    } else if (c.name == "follow_path") {
      if (!airborne) return "on the ground: take off first";
      for (const auto& q : c.points) p.path_ned.push_back(to_ned(q[0], q[1], q[2]));
      check = {here};
      check.insert(check.end(), p.path_ned.begin(), p.path_ned.end());
    } else if (c.name == "land") {
      if (!airborne) return "already on the ground";
      if (c.lat) {
        Eigen::Vector3d t = to_ned(*c.lat, *c.lon, 0.0);
        p.path_ned = {t};
        check = {here, Eigen::Vector3d(t.x(), t.y(), here.z()), t};
      }
    } else if (c.name == "return_home") {
      if (!airborne) return "on the ground";
      check = {here, Eigen::Vector3d(0, 0, here.z())};
    } else if (c.name == "hover") {
      if (!airborne) return "on the ground";
    } else if (c.name == "abort") {
    } else if (c.name == "step") {
      return "'step' is only available when the simulator runs in lockstep";
    } else {
      return "unknown command '" + c.name + "'";
    }
    if (!check.empty()) {
      if (auto why = fence.check_path(check)) return *why;
    }
    return {};
  }

  void deliver_commands(Time now) {
    while (!inbox.empty()) {
      pending = std::move(inbox.front());
      inbox.pop_front();
      std::string name = pending->cmd.name;
      interp->enqueue({"cmd." + name, Value(static_cast<int64_t>(pending->cmd.id))});
      interp->step(now);
      if (pending) {
        reply(*pending, "rejected", "not accepted in mode '" + mode_text() + "'");
        pending.reset();
      }
    }
  }

  void run_failsafes(Time now) {
    FailsafeInputs in;
    in.t_s = to_seconds(now);
    if (rigid) {
      in.battery_pct = rigid->body().battery().percent();
      in.battery_low_pct = config.rigid_body->battery.low_pct;
      in.battery_critical_pct = config.rigid_body->battery.critical_pct;
      in.gps_age_s = rigid->gps_age_s();
    }
    in.pos_ned_m = est().pos_ned_m;
    in.airborne = !est().on_ground;
    in.ground_link_up = ground_up;
    in.node_link_up = node_up;
    events.clear();
    monitor.update(in, events);
    for (auto& e : events) interp->enqueue({e, Value()});
  }
};

FlightNode::FlightNode(FlightNodeConfig config, hcsm::TraceSink* trace)
    : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->bind();
  hcsm::LoadOptions opts;
  opts.bindings = &impl_->bindings;
  impl_->chart = hcsm::load_chart(impl_->config.chart, opts);
  hcsm::InterpreterOptions iopts;
  iopts.trace = trace;
  impl_->interp = std::make_unique<hcsm::Interpreter>(impl_->chart, iopts);
  impl_->load_rules();
}

FlightNode::~FlightNode() = default;

void FlightNode::set_path(const std::string& name, std::vector<Eigen::Vector3d> points_ned_m) {
  impl_->paths[name] = std::move(points_ned_m);
}

void FlightNode::start(Time now) {
  impl_->refresh_signals();
  impl_->interp->start(now);
}

void FlightNode::tick(Time now, double dt_s) {
  auto& m = *impl_;
  m.refresh_signals();
  m.run_failsafes(now);
  m.run_monitors(now);
  m.interp->step(now);
  m.deliver_commands(now);
  if (m.ptu_pending && m.rigid && m.rigid->body().ptu().at_target()) {
    Impl::reply(*m.ptu_pending, "done");
    m.ptu_pending.reset();
  }
  Setpoint sp;
  sp.yaw_rad = m.est().yaw_rad;
  if (m.mode) {
    ModeStatus st = m.mode->update(m.est(), dt_s, sp);
    if (st != ModeStatus::kRunning && !m.mode_reported) {
      m.mode_reported = true;
      m.interp->enqueue({st == ModeStatus::kDone ? "mode.done" : "mode.failed", Value(std::string(m.mode->name()))});
    }
  } else {
    sp.vel_ned_mps.setZero();  // idle: on the ground the controller keeps the rotor at rest
  }
  if (m.rigid) m.rigid->step(sp, dt_s);
  else m.point_mass->step(sp, dt_s);
}

void FlightNode::submit(const server::Command& command, ReplyFn reply) {
  auto& m = *impl_;
  PendingCommand p{command, std::move(reply), {}};
  if (command.name == "set_ptu") {
    if (!m.rigid) return Impl::reply(p, "rejected", "this vehicle has no pan-tilt unit");
    const auto& lim = m.rigid->body().ptu().params();
    if (*command.pan_deg < lim.pan_min_deg || *command.pan_deg > lim.pan_max_deg ||
        *command.tilt_deg < lim.tilt_min_deg || *command.tilt_deg > lim.tilt_max_deg)
      return Impl::reply(p, "rejected", "pan must be in [" + std::to_string(lim.pan_min_deg) + ", " +
                                            std::to_string(lim.pan_max_deg) + "] and tilt in [" +
                                            std::to_string(lim.tilt_min_deg) + ", " + std::to_string(lim.tilt_max_deg) + "] degrees");
    if (m.ptu_pending) Impl::reply(*m.ptu_pending, "failed", "superseded by command " + std::to_string(command.id));
    m.rigid->body().ptu().command(*command.pan_deg, *command.tilt_deg);
    Impl::reply(p, "accepted");
    m.ptu_pending = std::move(p);
    return;
  }
  std::string why = m.validate(p);
  if (!why.empty()) return Impl::reply(p, "rejected", why);
  if (m.inbox.size() >= 64) return Impl::reply(p, "rejected", "busy: too many pending commands");
  m.inbox.push_back(std::move(p));
}

void FlightNode::process_commands(Time now) { impl_->deliver_commands(now); }

void FlightNode::set_ground_link(bool up) { impl_->ground_up = up; }
void FlightNode::set_node_link(bool up) { impl_->node_up = up; }
void FlightNode::inject(const std::string& event) { impl_->interp->enqueue({event, Value()}); }

bool FlightNode::finished() const { return impl_->interp->finished(); }
const VehicleState& FlightNode::state() const { return impl_->truth(); }
const VehicleState& FlightNode::estimate() const { return impl_->est(); }
std::string FlightNode::mode() const { return impl_->mode_text(); }
const std::vector<MonitorViolation>& FlightNode::violations() const { return impl_->violations; }
std::uint64_t FlightNode::violation_count() const { return impl_->violation_count; }
const std::vector<MonitorRule>& FlightNode::monitored_rules() const { return impl_->active_rules; }
std::string FlightNode::control_law() const { return impl_->mode ? impl_->mode->name() : "idle"; }
sim::SimulatedVehicle* FlightNode::simulated() { return impl_->rigid.get(); }
const FailsafeMonitor& FlightNode::failsafes() const { return impl_->monitor; }
void FlightNode::set_landing_target_source(const LandingTargetSource* s) { impl_->landing_source = s; }

bool FlightNode::set_ptu(double pan_deg, double tilt_deg) {
  return impl_->rigid ? impl_->rigid->body().ptu().command(pan_deg, tilt_deg) : false;
}

server::Telemetry FlightNode::telemetry(Time now) const {
  const auto& m = *impl_;
  const auto& s = m.est();
  server::Telemetry t;
  t.t_s = to_seconds(now);
  auto g = m.frame.to_geodetic(gis::Ned{s.pos_ned_m.x(), s.pos_ned_m.y(), 0.0});
  t.lat_deg = g.lat_deg;
  t.lon_deg = g.lon_deg;
  t.alt_m = s.alt_m();
  t.vn = s.vel_ned_mps.x(), t.ve = s.vel_ned_mps.y(), t.vd = s.vel_ned_mps.z();
  t.roll_deg = s.roll_rad * kDeg, t.pitch_deg = s.pitch_rad * kDeg, t.yaw_deg = s.yaw_rad * kDeg;
  t.mode = m.mode_text();
  t.battery_pct = m.rigid ? m.rigid->body().battery().percent() : 100.0;
  t.on_ground = s.on_ground;
  if (m.rigid) t.pan_deg = m.rigid->body().ptu().pan_deg(), t.tilt_deg = m.rigid->body().ptu().tilt_deg();
  return t;
}

}  // namespace kestrel::kernel
