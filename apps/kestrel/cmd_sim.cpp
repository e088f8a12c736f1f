// kestrel sim serve: one simulated vehicle (rigid body, EKF, flight-mode chart, failsafes) behind the
// flight command server (JSON lines over TCP, kernel/include/kestrel/kernel/server/protocol.hpp).
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <random>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "fleet_reporter.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "monitor_rules.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/latlon.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/sim_server.hpp"

namespace kestrel::cli {

namespace {

constexpr const char* kHelp = R"(usage: kestrel sim serve [options]

Runs one simulated vehicle — rigid-body model, sensors, EKF, the flight-mode chart, failsafes —
and serves it over the flight command protocol (JSON lines over TCP; see docs/KERNEL.md). Prints
one line {"listening":ADDR,"port":P,"token":T} when ready; stops on SIGINT/SIGTERM.

options:
  --port P          TCP port (default 0: any free port, printed)
  --bind ADDR       address to listen on (default 127.0.0.1; anything else exposes the vehicle)
  --token T         token clients must send first (default: a random one, printed)
  --speed X         run X times faster than real time (default 1)
  --lockstep        virtual time advances only on {"id":N,"cmd":"step","seconds":S}
  --vehicle FILE    vehicle parameters (default: built-in RMAX; examples/vehicles/*.json)
  --home LAT,LON    take-off point (default 58.3950,15.5780)
  --geofence FILE   {"polygon":[[lat,lon],...],"max_alt_m":M} (default: 1 km circle, 120 m)
  --chart FILE      flight-mode chart (default: kernel/charts/flight_modes.scxml)
  --trace FILE      write the chart's trace (JSONL)
  --monitor 'NAME: FORMULA', --monitors FILE
                    execution-monitoring rules (MTL over the flight node's signals, docs/KERNEL.md): a
                    violation is the chart event monitor.NAME; the count goes to stderr on stop
  --heartbeat-timeout S  a client that sends {"cmd":"heartbeat"} keeps the ground link up only
                    while its heartbeats come at least every S real seconds (default 3)
  --realtime-priority  run the control loop under SCHED_FIFO (root or CAP_SYS_NICE; the way to
                    keep loop jitter p99 under 1 ms when the other cores are busy)
  --mqtt HOST:PORT  publish telemetry (10 Hz), state and chart transitions on the fleet bus
                    (docs/FLEET.md); --fleet F (default: default), --name V (default: sim)
  --mavlink PORT    also speak MAVLink v2 on UDP ADDR:PORT (ADDR from --bind; 0: any free port,
                    printed as "mavlink"), system id 1: telemetry, missions, commands, guided
                    set-points (docs/MAVLINK.md); a ground station's HEARTBEATs keep the ground link up
  --mavlink-key PASSPHRASE  sign MAVLink frames (key: SHA-256 of the pass phrase) and refuse unsigned ones
  --no-link-failsafe  do not treat a lost ground link (no client connected, or heartbeats
                    stopped) as a failsafe trigger
)";

std::atomic<bool> g_stop{false};
extern "C" void on_sim_signal(int) { g_stop = true; }

gis::LatLonAlt parse_home(const std::string& s) {
  auto p = core::parse_latlon(s);
  if (!p) throw UsageError("--home expects LAT,LON in degrees, got '" + s + "'");
  return {p->lat_deg, p->lon_deg, 0};
}

/// The chart's trace as it runs: one JSON line per macrostep, flushed at once (core::LineLog), so a
/// run that is killed keeps every record written before the kill.
class LineLogTraceSink final : public hcsm::TraceSink {
 public:
  explicit LineLogTraceSink(const std::string& path) : log_(path) {}
  void macrostep(const hcsm::MacrostepRecord& r) override { log_.line(hcsm::to_json_line(r)); }

 private:
  core::LineLog log_;
};

int sim_serve(const Words& words) {
  Args args(words, {"port", "bind", "token", "speed", "vehicle", "home", "geofence", "chart", "trace", "monitor", "monitors",
                    "heartbeat-timeout", "mqtt", "fleet", "name", "mavlink", "mavlink-key"},
            {"lockstep", "no-link-failsafe", "realtime-priority"});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals().front() + "'");
  kernel::SimServerOptions o;
  double port = args.number("port", 0);
  if (port < 0 || port > 65535 || port != static_cast<int>(port)) throw UsageError("--port must be 0..65535");
  o.port = static_cast<uint16_t>(port);
  o.address = args.get_or("bind", "127.0.0.1");
  o.token = args.get_or("token", random_token());
  if (o.token.empty()) throw UsageError("--token must not be empty");
  o.speed = args.number("speed", 1);
  if (o.speed <= 0 || o.speed > 1000) throw UsageError("--speed must be in (0, 1000]");
  o.lockstep = args.flag("lockstep");
  o.realtime_priority = args.flag("realtime-priority");
  o.ground_link_failsafe = !args.flag("no-link-failsafe");
  o.ground_heartbeat_timeout_s = args.number("heartbeat-timeout", 3);
  if (!(o.ground_heartbeat_timeout_s >= 0.1 && o.ground_heartbeat_timeout_s <= 600))
    throw UsageError("--heartbeat-timeout must be 0.1..600 seconds");
  if (auto h = args.get("home")) o.home = parse_home(*h);
  if (args.get("mavlink")) {
    const double mp = args.number("mavlink", 0);
    if (mp < 0 || mp > 65535 || mp != static_cast<int>(mp)) throw UsageError("--mavlink must be a UDP port 0..65535");
    o.mavlink_port = static_cast<uint16_t>(mp);
  }
  if (auto k = args.get("mavlink-key")) {
    if (!o.mavlink_port) throw UsageError("--mavlink-key needs --mavlink PORT");
    if (k->empty()) throw UsageError("--mavlink-key must not be empty");
    o.mavlink_passphrase = *k;
  }
  try {
    if (auto v = args.get("vehicle")) o.vehicle = kernel::sim::load_vehicle_params(*v);
    if (auto g = args.get("geofence")) o.geofence = kernel::Geofence::load(*g, gis::LocalFrame(o.home));
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
  o.chart = args.get_or("chart", chart_path("flight_modes.scxml").string());
  add_monitor_rules(args, o.monitors);

  std::unique_ptr<LineLogTraceSink> trace;
  if (auto t = args.get("trace")) trace = std::make_unique<LineLogTraceSink>(*t);
  // --vehicle is the vehicle file here, so the fleet bus takes the vehicle's name from --name.
  std::unique_ptr<FleetReporter> bus;
  if (auto m = args.get("mqtt")) {
    const std::string fleet = args.get_or("fleet", "default"), name = args.get_or("name", "sim");
    if (!fleet::valid_name(fleet) || !fleet::valid_name(name))
      throw UsageError("--fleet and --name expect 1-64 of [A-Za-z0-9_.-]");
    bus = std::make_unique<FleetReporter>(fleet::parse_broker(*m, "--mqtt"), fleet, name);
  } else if (args.get("fleet") || args.get("name")) {
    throw UsageError("--fleet and --name go with --mqtt HOST:PORT");
  }
  std::unique_ptr<kernel::SimServer> server;
  try {
    server = std::make_unique<kernel::SimServer>(o, bus ? bus->trace(trace.get()) : trace.get());
  } catch (const hcsm::LoadError& e) {
    throw InputError(e.what());
  } catch (const kernel::MonitorRuleError& e) {
    throw InputError(e.what());
  }
  if (bus) {  // telemetry at 10 Hz of virtual time, from the control loop (publishing only queues)
    const long every = std::max(1L, std::lround(o.control_rate_hz / 10));
    auto ticks = std::make_shared<long>(0);
    auto frame = std::make_shared<kernel::HomeFrame>(o.home);
    server->on_tick([&bus, every, ticks, frame](kernel::Time t, const kernel::FlightNode& node) {
      if ((*ticks)++ % every != 0) return;
      const auto& st = node.state();
      tasks::TelemetrySample s;
      s.t_s = kernel::to_seconds(t);
      s.pos_ned_m = st.pos_ned_m;
      s.vel_ned_mps = st.vel_ned_mps;
      s.position = frame->to_geodetic(st.pos_ned_m);
      s.yaw_deg = st.yaw_rad * 180.0 / M_PI;
      s.mode = node.mode();
      s.on_ground = st.on_ground;
      bus->telemetry(s);
    });
  }
  std::signal(SIGINT, on_sim_signal);
  std::signal(SIGTERM, on_sim_signal);
  nlohmann::ordered_json ready;
  ready["listening"] = o.address;
  ready["port"] = server->port();
  ready["token"] = o.token;
  ready["vehicle"] = o.vehicle.name;
  ready["lockstep"] = o.lockstep;
  if (o.mavlink_port) ready["mavlink"] = server->mavlink_port();
  std::printf("%s\n", ready.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  std::fflush(stdout);
  server->run(g_stop);
  if (bus) bus->finish();
  const auto& st = server->loop_stats();
  std::fprintf(stderr, "kestrel sim: stopped; control loop %llu periods, jitter p50 %.0f us p99 %.0f us max %.0f us, %llu overruns\n",
               static_cast<unsigned long long>(st.count()), st.quantile_us(0.5), st.quantile_us(0.99), st.max_us(),
               static_cast<unsigned long long>(st.overruns()));
  if (!o.monitors.empty()) {
    std::string first;
    for (std::size_t i = 0; i < std::min<std::size_t>(server->violations().size(), 10); ++i)
      first += (first.empty() ? ": " : ", ") + server->violations()[i].rule + " at " +
               std::to_string(server->violations()[i].t_s) + " s";
    std::fprintf(stderr, "kestrel sim: %llu monitoring violation(s)%s\n",
                 static_cast<unsigned long long>(server->violation_count()), first.c_str());
  }
  return kExitOk;
}

}  // namespace

int cmd_sim(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h") {
    std::fputs(kHelp, words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  if (words[0] != "serve") throw UsageError("unknown verb '" + words[0] + "' (expected: serve)");
  return sim_serve(Words(words.begin() + 1, words.end()));
}

}  // namespace kestrel::cli
