// Flight node: binds a chart's host calls to control laws and the vehicle (see flight_node.hpp).
#include "kestrel/kernel/flight_node.hpp"

#include <stdexcept>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/value.hpp"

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
}  // namespace

struct FlightNode::Impl {
  FlightNodeConfig config;
  PointMassVehicle vehicle;
  std::unique_ptr<ControlMode> mode;
  bool mode_reported = false;
  std::map<std::string, std::vector<Eigen::Vector3d>> paths;

  // Signal storage: read by the chart through pointers, refreshed every tick.
  double alt_m = 0, speed_mps = 0, dist_home_m = 0;
  bool on_ground = true;

  hcsm::HostBindings bindings;
  std::shared_ptr<const hcsm::Chart> chart;
  std::unique_ptr<hcsm::Interpreter> interp;

  explicit Impl(FlightNodeConfig c) : config(std::move(c)), vehicle(config.vehicle) {}

  const std::vector<Eigen::Vector3d>& path(const std::string& name) const {
    auto it = paths.find(name);
    if (it == paths.end() || it->second.empty()) throw std::runtime_error("no path named '" + name + "'");
    return it->second;
  }

  void switch_to(std::unique_ptr<ControlMode> m) {
    mode = std::move(m);
    mode_reported = false;
  }

  void bind() {
    auto& b = bindings;
    const auto& g = config.gains;
    b.function("takeoff", [this, g](Args a) {
      switch_to(make_takeoff(vehicle.state(), arg_number(a, 0, "takeoff"), g));
      return Value(true);
    });
    b.function("hover", [this, g](Args) {
      switch_to(make_hover(vehicle.state(), g));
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
    b.function("return_home", [this, g](Args a) {
      Eigen::Vector3d home_above(0, 0, vehicle.state().pos_ned_m.z());
      switch_to(make_goto(home_above, arg_number(a, 0, "return_home"), g));
      return Value(true);
    });
    b.function("land_home", [this, g](Args) {
      switch_to(make_land(Eigen::Vector2d::Zero(), g));
      return Value(true);
    });
    b.function("land_here", [this, g](Args) {
      switch_to(make_land(vehicle.state().pos_ned_m.head<2>(), g));
      return Value(true);
    });
    b.function("land_at", [this, g](Args a) {
      switch_to(make_land({arg_number(a, 0, "land_at"), arg_number(a, 1, "land_at")}, g));
      return Value(true);
    });
    b.signal("state.alt_m", &alt_m);
    b.signal("state.speed_mps", &speed_mps);
    b.signal("state.dist_home_m", &dist_home_m);
    b.signal("state.on_ground", &on_ground);
    for (auto& [name, value] : config.parameters) b.signal("mission." + name, &value);
  }

  void refresh_signals() {
    const auto& s = vehicle.state();
    alt_m = s.alt_m();
    speed_mps = s.vel_ned_mps.norm();
    dist_home_m = s.pos_ned_m.head<2>().norm();
    on_ground = s.on_ground;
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
  m.interp->step(now);
  Setpoint sp;
  sp.yaw_rad = m.vehicle.state().yaw_rad;
  if (m.mode) {
    ModeStatus st = m.mode->update(m.vehicle.state(), dt_s, sp);
    if (st != ModeStatus::kRunning && !m.mode_reported) {
      m.mode_reported = true;
      m.interp->enqueue({st == ModeStatus::kDone ? "mode.done" : "mode.failed", Value(std::string(m.mode->name()))});
    }
  }
  m.vehicle.step(sp, dt_s);
}

bool FlightNode::finished() const { return impl_->interp->finished(); }
const VehicleState& FlightNode::state() const { return impl_->vehicle.state(); }

std::string FlightNode::mode() const {
  std::string out;
  for (const auto& s : impl_->interp->configuration()) {
    if (!out.empty()) out += '+';
    out += s;
  }
  return out;
}

std::string FlightNode::control_law() const { return impl_->mode ? impl_->mode->name() : "idle"; }

}  // namespace kestrel::kernel
