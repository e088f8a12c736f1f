// Flight node: binds a chart's host calls to control laws, commands, failsafes and the vehicle (see
// flight_node.hpp). The signal table, the execution monitor and command validation live in
// flight_node/. Single-threaded: the host calls submit(), tick() and the setters from one loop.
#include "kestrel/kernel/flight_node.hpp"

#include <deque>
#include <numbers>
#include <stdexcept>

#include "flight_node/commands.hpp"
#include "flight_node/monitoring.hpp"
#include "flight_node/signals.hpp"
#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/value.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/marker_landing.hpp"

namespace kestrel::kernel {

namespace {
using detail::PendingCommand;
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
constexpr std::size_t kMaxInbox = 64;
}  // namespace

struct FlightNode::Impl {
  FlightNodeConfig config;
  Vehicle& vehicle;
  HomeFrame frame;
  FailsafeMonitor failsafes;
  detail::NodeSignals signals;
  std::unique_ptr<ControlMode> mode;
  bool mode_reported = false;
  std::map<std::string, std::vector<Eigen::Vector3d>> paths;
  const LandingTargetSource* landing_source = nullptr;
  Eigen::Vector2d rally_target = Eigen::Vector2d::Zero();  ///< chosen by return_rally (home before)

  std::deque<PendingCommand> inbox;
  std::optional<PendingCommand> pending, active, ptu_pending;
  std::vector<std::string> events;
  std::string host_failure;  ///< why a host function threw while a command was pending (this delivery)

  hcsm::HostBindings bindings;
  std::shared_ptr<const hcsm::Chart> chart;
  std::unique_ptr<hcsm::Interpreter> interp;
  std::unique_ptr<detail::ExecutionMonitor> monitor;

  Impl(FlightNodeConfig c, Vehicle& v)
      : config(std::move(c)), vehicle(v), frame(v.home()), failsafes(config.failsafe, &config.geofence),
        signals(config.parameters) {}

  const VehicleState& est() const { return vehicle.state(); }

  const std::vector<Eigen::Vector3d>& path(const std::string& name) const {
    auto it = paths.find(name);
    if (it == paths.end() || it->second.empty()) throw std::runtime_error("no path named '" + name + "'");
    return it->second;
  }

  /// Home or the rally point nearest `ne` (home when equally near).
  Eigen::Vector2d nearest_rally(const Eigen::Vector2d& ne) const {
    Eigen::Vector2d best = Eigen::Vector2d::Zero();
    for (const auto& r : config.rally_ne_m)
      if ((r - ne).squaredNorm() < (best - ne).squaredNorm()) best = r;
    return best;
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
  /// The current position followed by `p`: where a spline from here starts.
  std::vector<Eigen::Vector3d> from_here(const std::vector<Eigen::Vector3d>& p) const {
    std::vector<Eigen::Vector3d> pts{est().pos_ned_m};
    pts.insert(pts.end(), p.begin(), p.end());
    return pts;
  }

  /// A host function that starts a control law; `make` returns the law.
  template <class Make>
  void law(const char* name, Make make) {
    bindings.function(name, [this, make](Args a) {
      switch_to(make(a));
      return Value(true);
    });
  }

  void bind() {
    const ControlGains& g = config.gains;
    law("takeoff", [this, &g](Args a) { return make_takeoff(est(), arg_number(a, 0, "takeoff"), g); });
    law("hover", [this, &g](Args) { return make_hover(est(), g); });
    bindings.function("idle", [this](Args) {
      mode.reset();
      return Value(true);
    });
    law("goto_path_start", [this, &g](Args a) {
      return make_goto(path(arg_string(a, 0, "goto_path_start")).front(), arg_number(a, 1, "goto_path_start"), g);
    });
    law("follow_path", [this, &g](Args a) {
      return make_follow_path(path(arg_string(a, 0, "follow_path")), arg_number(a, 1, "follow_path"), g);
    });
    law("follow_spline", [this, &g](Args a) {
      return make_follow_spline(from_here(path(arg_string(a, 0, "follow_spline"))), arg_number(a, 1, "follow_spline"), g);
    });
    law("return_home", [this, &g](Args a) {
      return make_goto(Eigen::Vector3d(0, 0, est().pos_ned_m.z()), arg_number(a, 0, "return_home"), g);
    });
    law("return_rally", [this, &g](Args a) {
      rally_target = nearest_rally(est().pos_ned_m.head<2>());
      return make_goto(Eigen::Vector3d(rally_target.x(), rally_target.y(), est().pos_ned_m.z()),
                       arg_number(a, 0, "return_rally"), g);
    });
    law("land_rally", [this, &g](Args) { return make_land(rally_target, g); });
    law("return_inside", [this, &g](Args a) {
      return make_goto(failsafes.last_inside_ned_m(), arg_number(a, 0, "return_inside"), g);
    });
    law("land_home", [&g](Args) { return make_land(Eigen::Vector2d::Zero(), g); });
    law("land_here", [this, &g](Args) { return make_land(est().pos_ned_m.head<2>(), g); });
    law("land_at", [&g](Args a) { return make_land({arg_number(a, 0, "land_at"), arg_number(a, 1, "land_at")}, g); });
    law("vision_land", [this, &g](Args) { return make_vision_land(landing_source, g); });
    // Vision-based landing on the pad at home (marker_landing.hpp): hand-over, hold and retry when lost.
    law("marker_land", [this](Args) { return make_marker_land(landing_source, Eigen::Vector2d::Zero()); });
    // Commands.
    bindings.function("begin_command", [this](Args) {
      if (!pending) return Value(false);
      if (active) reply(*active, "failed", "superseded by command " + std::to_string(pending->cmd.id));
      active = std::move(pending);
      pending.reset();
      reply(*active, "accepted");
      return Value(true);
    });
    bindings.function("command_done", [this](Args) {
      if (active) reply(*active, "done");
      active.reset();
      return Value(true);
    });
    bindings.function("command_failed", [this](Args a) {
      if (active) reply(*active, "failed", arg_string(a, 0, "command_failed"));
      active.reset();
      return Value(true);
    });
    bindings.function("reject_command", [this](Args a) {
      if (pending) reply(*pending, "rejected", arg_string(a, 0, "reject_command"));
      pending.reset();
      return Value(true);
    });
    law("takeoff_cmd", [this, &g](Args) { return make_takeoff(est(), *need_active("takeoff_cmd").cmd.alt_m, g); });
    law("goto_cmd", [this, &g](Args) {
      auto& p = need_active("goto_cmd");
      return make_goto(p.path_ned.back(), cmd_speed(p), g);
    });
    law("follow_cmd", [this, &g](Args) {
      auto& p = need_active("follow_cmd");
      return make_follow_spline(from_here(p.path_ned), cmd_speed(p), g);
    });
    law("land_cmd", [this, &g](Args) {
      auto& p = need_active("land_cmd");
      return make_land(p.cmd.lat ? Eigen::Vector2d(p.path_ned.back().head<2>()) : Eigen::Vector2d(est().pos_ned_m.head<2>()), g);
    });
    law("return_home_cmd", [this, &g](Args) {
      auto& p = need_active("return_home_cmd");
      return make_goto(Eigen::Vector3d(0, 0, est().pos_ned_m.z()), cmd_speed(p), g);
    });
    signals.bind(bindings);
    guard_host_functions();
  }

  /// A result for every command whatever the chart does: a host function that throws while a
  /// command is in progress ends that command "failed" with the function and its reason, and the
  /// chart gets mode.failed (its fallback, hover in flight_modes.scxml) besides the error.execution
  /// the interpreter raises; a command still pending is rejected with that reason after the step.
  /// Without an active command nothing is queued, so a fallback that throws as well cannot loop.
  void guard_host_functions() {
    auto fns = bindings.functions();
    for (auto& [name, fn] : fns)
      bindings.function(name, [this, name = name, fn = std::move(fn)](Args a) -> Value {
        try {
          return fn(a);
        } catch (const std::exception& e) {
          const std::string why = name + "(): " + e.what();
          if (active) {
            reply(*active, "failed", why);
            active.reset();
            interp->enqueue({"mode.failed", Value(name)});
          }
          if (pending && host_failure.empty()) host_failure = why;
          throw;
        }
      });
  }

  /// After a step: a chart that has ended answers nothing any more, so its command ends here.
  // A chart that halted (its work budget at one instant spent: hcsm::Interpreter::halted) has ended too.
  bool chart_ended() const { return interp->finished() || !interp->halted().empty(); }
  std::string ended_why() const {
    return interp->halted().empty() ? "the flight-mode chart has ended" : "the flight-mode chart halted: " + interp->halted();
  }

  void end_if_finished() {
    if (!chart_ended()) return;
    if (active) reply(*active, "failed", ended_why());
    active.reset();
  }

  void run_monitors(Time now) {
    if (monitor->empty()) return;
    auto& v = monitor->values();
    signals.values(v.data());
    std::size_t k = signals.size();
    for (const auto& id : monitor->state_ids()) v[k++] = interp->is_active(id) ? 1.0 : 0.0;
    for (const auto& violation : monitor->step(to_seconds(now)))
      interp->enqueue({"monitor." + violation.rule, Value(violation.t_s)});
  }

  void deliver_commands(Time now) {
    while (!inbox.empty()) {
      pending = std::move(inbox.front());
      inbox.pop_front();
      std::string name = pending->cmd.name;
      interp->enqueue({"cmd." + name, Value(static_cast<int64_t>(pending->cmd.id))});
      host_failure.clear();
      interp->step(now);
      if (pending) {
        reply(*pending, "rejected", !host_failure.empty() ? host_failure : chart_ended()
                                        ? ended_why()
                                        : "not accepted in mode '" + mode_text() + "'");
        pending.reset();
      }
      end_if_finished();
    }
  }

  void run_failsafes(Time now, const VehicleStatus& status) {
    FailsafeInputs in;
    in.t_s = to_seconds(now);
    in.battery_pct = status.battery_pct;
    in.battery_low_pct = status.battery_low_pct;
    in.battery_critical_pct = status.battery_critical_pct;
    in.gps_age_s = status.gps_age_s;
    in.pos_ned_m = est().pos_ned_m;
    in.airborne = !est().on_ground;
    in.ground_link_up = signals.ground_up;
    in.node_link_up = signals.node_up;
    events.clear();
    failsafes.update(in, events);
    for (auto& e : events) interp->enqueue({e, Value()});
  }
};

FlightNode::FlightNode(FlightNodeConfig config, Vehicle& vehicle, hcsm::TraceSink* trace)
    : impl_(std::make_unique<Impl>(std::move(config), vehicle)) {
  auto& m = *impl_;
  m.bind();
  hcsm::LoadOptions opts;
  opts.bindings = &m.bindings;
  m.chart = hcsm::load_chart(m.config.chart, opts);
  hcsm::InterpreterOptions iopts;
  iopts.trace = trace;
  m.interp = std::make_unique<hcsm::Interpreter>(m.chart, iopts);
  m.monitor = std::make_unique<detail::ExecutionMonitor>(m.config.monitors, m.signals.names(), m.chart->state_ids());
}

FlightNode::~FlightNode() = default;

void FlightNode::set_path(const std::string& name, std::vector<Eigen::Vector3d> points_ned_m) {
  impl_->paths[name] = std::move(points_ned_m);
}

void FlightNode::start(Time now) {
  auto& m = *impl_;
  m.signals.refresh(m.est(), m.vehicle.status(), m.failsafes);
  m.interp->start(now);
}

void FlightNode::tick(Time now, double dt_s) {
  auto& m = *impl_;
  const VehicleStatus status = m.vehicle.status();
  for (auto& e : m.vehicle.take_events()) m.interp->enqueue({std::move(e), Value()});
  m.signals.refresh(m.est(), status, m.failsafes);
  m.run_failsafes(now, status);
  m.run_monitors(now);
  m.interp->step(now);
  m.end_if_finished();
  m.deliver_commands(now);
  if (m.ptu_pending && status.gimbal && m.vehicle.status().gimbal->at_target) {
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
  m.vehicle.send(sp);
  m.vehicle.advance(dt_s);
}

void FlightNode::submit(const server::Command& command, ReplyFn reply) {
  auto& m = *impl_;
  PendingCommand p{command, std::move(reply), {}};
  if (command.name == "set_ptu") {
    const std::string why = detail::validate_ptu(command, m.vehicle.status().gimbal);
    if (!why.empty()) return Impl::reply(p, "rejected", why);
    if (m.ptu_pending) Impl::reply(*m.ptu_pending, "failed", "superseded by command " + std::to_string(command.id));
    m.vehicle.point_gimbal(*command.pan_deg, *command.tilt_deg);
    Impl::reply(p, "accepted");
    m.ptu_pending = std::move(p);
    return;
  }
  const VehicleStatus status = m.vehicle.status();
  const detail::CommandContext ctx{m.est(), m.vehicle.max_speed_mps(), status.gps_age_s.has_value(),
                                   m.failsafes.gps_ok(), m.config.geofence, m.frame};
  std::string why = detail::validate_command(p, ctx);
  if (!why.empty()) return Impl::reply(p, "rejected", why);
  if (m.inbox.size() >= kMaxInbox) return Impl::reply(p, "rejected", "busy: too many pending commands");
  m.inbox.push_back(std::move(p));
}

void FlightNode::process_commands(Time now) { impl_->deliver_commands(now); }

void FlightNode::set_ground_link(bool up) { impl_->signals.ground_up = up; }
void FlightNode::set_node_link(bool up) { impl_->signals.node_up = up; }
void FlightNode::inject(const std::string& event) { impl_->interp->enqueue({event, Value()}); }

bool FlightNode::finished() const { return impl_->chart_ended(); }
const VehicleState& FlightNode::state() const { return impl_->vehicle.true_state(); }
const VehicleState& FlightNode::estimate() const { return impl_->est(); }
Vehicle& FlightNode::vehicle() { return impl_->vehicle; }
const Vehicle& FlightNode::vehicle() const { return impl_->vehicle; }
std::string FlightNode::mode() const { return impl_->mode_text(); }
const std::vector<MonitorViolation>& FlightNode::violations() const { return impl_->monitor->violations(); }
std::uint64_t FlightNode::violation_count() const { return impl_->monitor->violation_count(); }
const std::vector<MonitorRule>& FlightNode::monitored_rules() const { return impl_->monitor->rules(); }
const hcsm::HostBindings& FlightNode::host_bindings() const { return impl_->bindings; }
std::string FlightNode::control_law() const { return impl_->mode ? impl_->mode->name() : "idle"; }
const FailsafeMonitor& FlightNode::failsafes() const { return impl_->failsafes; }
void FlightNode::set_landing_target_source(const LandingTargetSource* s) { impl_->landing_source = s; }

bool FlightNode::set_ptu(double pan_deg, double tilt_deg) { return impl_->vehicle.point_gimbal(pan_deg, tilt_deg); }

server::Telemetry FlightNode::telemetry(Time now) const {
  const auto& m = *impl_;
  const auto& s = m.est();
  const VehicleStatus status = m.vehicle.status();
  server::Telemetry t;
  t.t_s = to_seconds(now);
  const auto g = m.frame.to_geodetic(Eigen::Vector3d(s.pos_ned_m.x(), s.pos_ned_m.y(), 0.0));
  t.lat_deg = g.lat_deg;
  t.lon_deg = g.lon_deg;
  t.alt_m = s.alt_m();
  t.vn = s.vel_ned_mps.x(), t.ve = s.vel_ned_mps.y(), t.vd = s.vel_ned_mps.z();
  t.roll_deg = s.roll_rad * kDeg, t.pitch_deg = s.pitch_rad * kDeg, t.yaw_deg = s.yaw_rad * kDeg;
  t.mode = m.mode_text();
  t.battery_pct = status.battery_pct.value_or(100.0);
  t.on_ground = s.on_ground;
  if (status.gimbal) t.pan_deg = status.gimbal->pan_deg, t.tilt_deg = status.gimbal->tilt_deg;
  return t;
}

}  // namespace kestrel::kernel
