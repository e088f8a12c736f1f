// SimServer: flight node + command server on the executive (see sim_server.hpp).
//
// Between the server and the flight node sit two things: the per-client inbox
// (server/inbox.hpp; at most kCommandsPerTick commands reach the node per control period,
// round-robin over the clients), and the translation of command ids (server/command_ids.hpp). Clients choose their own ids,
// so two clients may both send command 7; the node sees a server-wide unique id instead, and the
// replies are given back the client's id, with "superseded by command N" saying whose command N was.
#include "kestrel/kernel/sim_server.hpp"

#include <limits>
#include <utility>

#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/server/command_ids.hpp"
#include "kestrel/kernel/server/command_server.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"
#include "kestrel/kernel/server/inbox.hpp"
#include "mavlink/mavlink_server.hpp"
#include "mavlink/offboard_vehicle.hpp"

namespace kestrel::kernel {

namespace {
/// Commands handed to the flight node per control period at most (the node's own queue holds 64).
constexpr std::size_t kCommandsPerTick = 8;
}  // namespace

struct SimServer::Impl {
  SimServerOptions opt;
  SteadyClock server_clock;  // the server's deadlines and rate limits are in real time, lockstep or not
  server::Inbox inbox;
  std::unique_ptr<sim::SimulatedUav> uav;  // the vehicle the node flies
  std::unique_ptr<mavlink_io::OffboardVehicle> offboard;  // the UAV as the node sees it (guided set-points)
  std::unique_ptr<FlightNode> node;
  std::unique_ptr<mavlink_io::MavlinkServer> mavlink;
  std::unique_ptr<server::CommandServer> server;
  std::function<void(Time, const FlightNode&)> tick_fn;
  Executive exec;
  server::GroundLinkMonitor ground_link;
  server::CommandIds ids;

  void handle_commands(Time now, VirtualClock* lockstep_clock, const std::atomic<bool>& stop) {
    // In real time the control loop never waits for the I/O thread's lock (Inbox::try_take).
    for (auto& [client, cmd] : lockstep_clock ? inbox.take(kCommandsPerTick) : inbox.try_take(kCommandsPerTick)) {
      auto reply = [this, c = client](const std::string& line) { server->reply(c, ids.translate(line, c)); };
      if (cmd.name == "step" && lockstep_clock) {
        // Commands sent before the step take effect at the current instant, however the lines were
        // batched on the way in: that keeps lockstep runs deterministic.
        node->process_commands(lockstep_clock->now());
        server->reply(client, server::reply_status(cmd.id, "accepted"));
        Time until = lockstep_clock->now() + from_seconds(*cmd.seconds);
        exec.run_lockstep(*lockstep_clock, until, [&] { return stop.load(); });
        server->reply(client, server::reply_status(cmd.id, "done"));
        continue;
      }
      cmd.id = ids.issue(client, cmd.id);
      node->submit(cmd, reply);
    }
    node->process_commands(lockstep_clock ? lockstep_clock->now() : now);
  }
};

SimServer::SimServer(SimServerOptions options, hcsm::TraceSink* trace) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.opt = std::move(options);
  FlightNodeConfig fc;
  fc.chart = m.opt.chart;
  fc.geofence = m.opt.geofence ? *m.opt.geofence : Geofence::circle(1000, 120);
  fc.failsafe.ground_link = m.opt.ground_link_failsafe;
  fc.parameters = {{"rth_speed_mps", m.opt.rth_speed_mps},
                   {"ground_lost_rth_s", m.opt.ground_lost_rth_s},
                   {"gps_hold_s", m.opt.gps_hold_s},
                   {"node_lost_land_s", m.opt.node_lost_land_s}};
  fc.monitors = m.opt.monitors;
  m.uav = std::make_unique<sim::SimulatedUav>(m.opt.vehicle, m.opt.home, "uav");
  m.offboard = std::make_unique<mavlink_io::OffboardVehicle>(m.uav->vehicle());
  m.node = std::make_unique<FlightNode>(fc, *m.offboard, trace);
  if (m.opt.mavlink_port) {
    mavlink_io::MavlinkServerOptions mo;
    mo.address = m.opt.address;
    mo.port = *m.opt.mavlink_port;
    mo.speed = m.opt.lockstep ? 1.0 : m.opt.speed;
    mo.gcs_timeout_s = m.opt.ground_heartbeat_timeout_s;
    if (m.opt.mavlink_passphrase) mo.key = mavlink::key_from_passphrase(*m.opt.mavlink_passphrase);
    m.mavlink = std::make_unique<mavlink_io::MavlinkServer>(mo, *m.node, *m.offboard);
  }
  // In lockstep the client drives time, so a silent client cannot be told from a paused one:
  // heartbeat clients then count as connected clients.
  m.ground_link = server::GroundLinkMonitor(m.opt.lockstep ? std::numeric_limits<double>::infinity()
                                                          : m.opt.ground_heartbeat_timeout_s);
  server::ServerOptions so;
  so.address = m.opt.address;
  so.port = m.opt.port;
  so.token = m.opt.token;
  so.clock = &m.server_clock;
  m.server = std::make_unique<server::CommandServer>(so, m.inbox);
}

SimServer::~SimServer() = default;
uint16_t SimServer::port() const { return impl_->server->port(); }
uint16_t SimServer::mavlink_port() const { return impl_->mavlink ? impl_->mavlink->port() : 0; }
const std::vector<MonitorViolation>& SimServer::violations() const { return impl_->node->violations(); }
std::uint64_t SimServer::violation_count() const { return impl_->node->violation_count(); }
void SimServer::on_tick(std::function<void(Time, const FlightNode&)> fn) { impl_->tick_fn = std::move(fn); }
const JitterStats& SimServer::loop_stats() const { return impl_->exec.stats(0); }

void SimServer::run(const std::atomic<bool>& stop) {
  auto& m = *impl_;
  auto tick = [&m](Time now, double dt) {
    // The heartbeat timeout is in real time (virtual time over the speed-up), except in lockstep.
    double t_s = to_seconds(now) / (m.opt.lockstep ? 1.0 : m.opt.speed);
    const bool json_link = m.ground_link.update(m.server->link_activity(), t_s);
    m.node->set_ground_link(json_link || (m.mavlink && m.mavlink->ground_station_up(now)));
    if (m.mavlink) m.mavlink->receive(now);
    m.node->tick(now, dt);
    m.server->publish(m.node->telemetry(now));
    if (m.mavlink) m.mavlink->publish(now);
    if (m.tick_fn) m.tick_fn(now, *m.node);
  };
  if (m.opt.lockstep) {
    // Time moves only inside "step" commands; other commands are delivered at the current instant.
    m.exec.add_loop({"flight", m.opt.control_rate_hz, tick});
    VirtualClock clock;
    m.node->start(clock.now());
    while (!stop.load()) {
      m.inbox.wait(std::chrono::milliseconds(50));
      m.handle_commands(clock.now(), &clock, stop);
    }
    return;
  }
  m.exec.add_loop({"flight", m.opt.control_rate_hz, [&m, &stop, tick](Time now, double dt) {
                     m.handle_commands(now, nullptr, stop);
                     tick(now, dt);
                   }});
  ScaledClock clock(m.opt.speed);
  m.node->start(clock.now());
  m.exec.run_realtime(clock, stop, Time::max(), m.opt.realtime_priority);
}

}  // namespace kestrel::kernel
