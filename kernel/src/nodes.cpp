// The kernel's nodes over links (see nodes.hpp).
#include "kestrel/kernel/nodes.hpp"

#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <utility>

#include <nlohmann/json.hpp>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/server/command_ids.hpp"
#include "kestrel/kernel/server/command_server.hpp"
#include "kestrel/kernel/server/inbox.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"
#include "kestrel/kernel/vision_node.hpp"

namespace kestrel::kernel {

namespace {
using nlohmann::json;

/// Commands relayed to the flight node per deliberative period at most (as in sim_server.cpp).
constexpr std::size_t kCommandsPerTick = 8;

std::string jstr(const std::string& s) { return json(s).dump(); }

/// Telemetry crosses the link as a typed sample; the mode goes as an event when it changes.
std::vector<double> telemetry_values(const server::Telemetry& t) {
  return {t.t_s, t.lat_deg, t.lon_deg, t.alt_m, t.vn, t.ve, t.vd, t.roll_deg, t.pitch_deg, t.yaw_deg,
          t.battery_pct, t.on_ground ? 1.0 : 0.0, t.pan_deg, t.tilt_deg};
}
server::Telemetry telemetry_from(const std::vector<double>& v, const std::string& mode) {
  server::Telemetry t;
  if (v.size() < 14) return t;
  t.t_s = v[0], t.lat_deg = v[1], t.lon_deg = v[2], t.alt_m = v[3], t.vn = v[4], t.ve = v[5], t.vd = v[6];
  t.roll_deg = v[7], t.pitch_deg = v[8], t.yaw_deg = v[9], t.battery_pct = v[10], t.on_ground = v[11] > 0.5;
  t.pan_deg = v[12], t.tilt_deg = v[13];
  t.mode = mode;
  return t;
}

}  // namespace

KernelConfig load_kernel_config(const std::filesystem::path& file, const std::filesystem::path& chart_dir) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw sim::ConfigError(file.string() + ":1: cannot open the kernel config");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto line_of = [&](const std::string& key) {
    size_t p = text.find("\"" + key + "\"");
    int line = 1;
    for (size_t i = 0; i < p && i < text.size(); ++i) line += text[i] == '\n';
    return line;
  };
  auto fail = [&](const std::string& key, const std::string& msg) {
    throw sim::ConfigError(file.string() + ":" + std::to_string(key.empty() ? 1 : line_of(key)) + ": " + msg);
  };
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail("", "a kernel config is a JSON object");
  KernelConfig c;
  c.source = file;
  c.chart_dir = chart_dir;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    auto num = [&](double lo, double hi) {
      if (!v.is_number() || v.get<double>() < lo || v.get<double>() > hi)
        fail(k, "'" + k + "' must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return v.get<double>();
    };
    if (k == "vehicle") {
      if (!v.is_string()) fail(k, "'vehicle' must be a file name");
      auto p = std::filesystem::path(v.get<std::string>());
      if (p.is_relative()) p = file.parent_path() / p;
      c.vehicle = sim::load_vehicle_params(p);
    } else if (k == "home") {
      if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) fail(k, "'home' must be [lat, lon]");
      c.home = {v[0].get<double>(), v[1].get<double>(), 0};
      if (!gis::is_valid(c.home)) fail(k, "'home' out of range");
    } else if (k == "speed") {
      c.speed = num(0.01, 100);
    } else if (k == "heartbeat_s") {
      c.heartbeat_s = num(0.005, 10);
    } else if (k == "realtime_priority") {
      if (!v.is_boolean()) fail(k, "'realtime_priority' must be true or false");
      c.realtime_priority = v.get<bool>();
    } else if (k == "vision" && v.is_object()) {
      c.vision = true;
      c.vision_services = std::make_shared<const VisionServicesConfig>(parse_vision_services(v, file, line_of));
    } else if (k == "processes" || k == "vision") {
      if (!v.is_boolean()) fail(k, "'" + k + "' must be true or false" + (k == "vision" ? " or an object {\"scene\": ...}" : ""));
      (k == "processes" ? c.processes : c.vision) = v.get<bool>();
    } else if (k == "transport") {
      if (!v.is_string() || (v.get<std::string>() != "tcp" && v.get<std::string>() != "udp"))
        fail(k, "'transport' must be \"tcp\" or \"udp\"");
      c.udp = v.get<std::string>() == "udp";
    } else if (k == "node_lost_land_s") {
      c.node_lost_land_s = num(0, 600);
    } else if (k == "ground_lost_rth_s") {
      c.ground_lost_rth_s = num(0, 3600);
    } else if (k == "ground_heartbeat_timeout_s") {
      c.ground_heartbeat_timeout_s = num(0.1, 600);
    } else if (k == "gps_hold_s") {
      c.gps_hold_s = num(0, 600);
    } else if (k == "rth_speed_mps") {
      c.rth_speed_mps = num(0.5, 30);
    } else if (k == "server") {
      if (!v.is_object()) fail(k, "'server' must be an object {\"port\":P,\"token\":T}");
      for (auto s = v.begin(); s != v.end(); ++s) {
        if (s.key() == "port" && s.value().is_number_unsigned() && s.value().get<uint64_t>() <= 65535)
          c.server_port = static_cast<uint16_t>(s.value().get<uint64_t>());
        else if (s.key() == "token" && s.value().is_string() && !s.value().get<std::string>().empty())
          c.token = s.value().get<std::string>();
        else
          fail(s.key(), "'server." + s.key() + "': expected port (0..65535) or token (non-empty string)");
      }
    } else {
      fail(k, "unknown key '" + k + "'");
    }
  }
  return c;
}

void run_flight_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_delib,
                     std::unique_ptr<link::Transport> to_vision, const std::atomic<bool>& stop, const NodeLog& log) {
  FlightNodeConfig fc;
  fc.chart = c.chart_dir / "flight_modes.scxml";
  fc.geofence = Geofence::circle(1000, 120);
  fc.failsafe.node_link = true;
  fc.failsafe.ground_link = true;
  fc.parameters = {{"rth_speed_mps", c.rth_speed_mps},
                   {"ground_lost_rth_s", c.ground_lost_rth_s},
                   {"gps_hold_s", c.gps_hold_s},
                   {"node_lost_land_s", c.node_lost_land_s}};
  sim::SimulatedUav uav(c.vehicle, c.home, "uav");
  FlightNode node(fc, uav.vehicle(), nullptr);
  link::LinkOptions lo;
  lo.heartbeat_period_s = c.heartbeat_s;
  link::Link dl("deliberative", std::move(to_delib), lo);
  std::optional<link::Link> vl;
  if (to_vision) vl.emplace("vision", std::move(to_vision), lo);
  Time now_s{0};

  struct DelibHandler : link::LinkHandler {
    FlightNode* node;
    link::Link* dl;
    const NodeLog* log;
    Time* now;
    void on_event(const link::EventMsg& e) override {
      if (e.name != "cmd.request") return;
      json j = json::parse(e.data_json, nullptr, false);
      if (!j.is_object() || !j.contains("client") || !j["client"].is_number_unsigned() || !j.contains("line") ||
          !j["line"].is_string())
        return;  // nobody to answer: not a request the deliberative node sends
      uint64_t client = j["client"].get<uint64_t>();
      auto reply = [this, client](const std::string& line) {
        dl->send_event("cmd.reply", json{{"client", client}, {"line", line}}.dump());
      };
      auto p = server::parse_line(j["line"].get<std::string>());
      if (p.kind != server::ParsedLine::Kind::kCommand) {
        // Every command gets an answer: one the flight node cannot read is rejected with the reason.
        if (p.id) reply(server::reply_status(*p.id, "rejected", p.error.empty() ? "not a command" : p.error));
        return;
      }
      node->submit(p.command, reply);
    }
    void on_sample(const link::SampleMsg& s) override {
      if (s.name == "ground.clients" && !s.values.empty()) node->set_ground_link(s.values[0] > 0);
    }
    void on_state(link::LinkState st) override {
      node->set_node_link(st == link::LinkState::kUp);
      if (st == link::LinkState::kLost) node->set_ground_link(false);
      (*log)("{\"node\":\"flight\",\"t\":" + std::to_string(to_seconds(*now)) + ",\"event\":\"link.deliberative_" +
             (st == link::LinkState::kUp ? "up" : "lost") + "\"}");
    }
  } dh;
  dh.node = &node, dh.dl = &dl, dh.log = &log, dh.now = &now_s;
  struct VisionHandler : link::LinkHandler {
    FlightNode* node;
    link::Link* dl;
    const NodeLog* log;
    Time* now;
    void on_sample(const link::SampleMsg& s) override {
      if (s.name == "ptu.cmd" && s.values.size() == 2) node->set_ptu(s.values[0], s.values[1]);
    }
    void on_event(const link::EventMsg& e) override {
      // Bodies the vision node confirmed (or withdrew) go on to the deliberative node.
      if (e.name != "vision.body_confirmed" && e.name != "vision.body_withdrawn") return;
      json j = json::parse(e.data_json, nullptr, false);
      if (!j.is_object()) return;
      dl->send_event(e.name, e.data_json);
      (*log)(json{{"node", "flight"}, {"t", to_seconds(*now)}, {"event", e.name}, {"body", j}}.dump());
    }
  } vh;
  vh.node = &node, vh.dl = &dl, vh.log = &log, vh.now = &now_s;
  const HomeFrame home_frame(uav.vehicle().home());
  auto pose_of = [&](const VehicleState& s) {
    const auto g = home_frame.to_geodetic(s.pos_ned_m);
    constexpr double kDeg = 180 / 3.14159265358979323846;
    return vision::VehiclePose{{g.lat_deg, g.lon_deg, home_frame.home().alt_m + g.alt_m},
                               s.roll_rad * kDeg, s.pitch_rad * kDeg, s.yaw_rad * kDeg};
  };

  Executive exec;
  std::string last_mode;
  long tick_no = 0;
  bool was_on_ground = true;
  exec.add_loop({"flight", 100, [&](Time now, double dt) {
                   now_s = now;
                   dl.poll(now, dh);
                   if (vl) vl->poll(now, vh);
                   node.tick(now, dt);
                   ++tick_no;
                   auto t = node.telemetry(now);
                   if (tick_no % 10 == 0) dl.send_sample("telemetry", t.t_s, telemetry_values(t));
                   if (vl && tick_no % 4 == 0) {  // the vision rate, 25 Hz
                     VisionPoseSample p;
                     p.t_s = t.t_s, p.believed = pose_of(node.estimate()), p.truth = pose_of(node.state());
                     p.pan_deg = t.pan_deg, p.tilt_deg = t.tilt_deg, p.on_ground = t.on_ground, p.alt_m = t.alt_m;
                     vl->send_sample("vision.pose", t.t_s, vision_pose_values(p));
                   }
                   bool on_ground = node.state().on_ground;
                   if (t.mode != last_mode || tick_no % 100 == 0 || on_ground != was_on_ground) {
                     if (t.mode != last_mode) dl.send_event("mode", jstr(t.mode));
                     char buf[256];
                     std::snprintf(buf, sizeof buf,
                                   "{\"node\":\"flight\",\"t\":%.2f,\"mode\":%s,\"alt_m\":%.2f,\"on_ground\":%s,\"link\":\"%s\"}",
                                   t.t_s, jstr(t.mode).c_str(), node.state().alt_m(), on_ground ? "true" : "false",
                                   link::to_string(dl.state()));
                     log(buf);
                     last_mode = t.mode;
                     was_on_ground = on_ground;
                   }
                 }});
  ScaledClock clock(c.speed);
  node.start(clock.now());
  exec.run_realtime(clock, stop, Time::max(), c.realtime_priority);
}

void run_deliberative_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_flight,
                           const std::atomic<bool>& stop, const NodeLog& log) {
  // Each client has its own bounded queue; the server's deadlines and rate limits run on the
  // real-time clock handed to it; ids are made unique across clients before they reach the flight
  // node, and its replies translated back (server/inbox.hpp, server/command_ids.hpp).
  server::Inbox inbox;
  SteadyClock server_clock;
  server::CommandIds ids;
  server::ServerOptions so;
  so.port = c.server_port;
  so.token = c.token;
  so.clock = &server_clock;
  server::CommandServer srv(so, inbox);
  log("{\"node\":\"deliberative\",\"listening\":\"127.0.0.1\",\"port\":" + std::to_string(srv.port()) +
      ",\"token\":" + jstr(c.token) + "}");
  bool relay = false;
  hcsm::HostBindings b;
  b.function("relay_enabled", [&relay](std::span<const hcsm::Value> a) {
    relay = !a.empty() && a[0].truthy();
    return hcsm::Value(true);
  });
  hcsm::LoadOptions lo_chart;
  lo_chart.bindings = &b;
  auto chart = hcsm::load_chart(c.chart_dir / "deliberative_node.scxml", lo_chart);
  hcsm::Interpreter interp(chart);
  link::LinkOptions lo;
  lo.heartbeat_period_s = c.heartbeat_s;
  link::Link fl("flight", std::move(to_flight), lo);
  Time now_s{0};
  struct Handler : link::LinkHandler {
    server::CommandServer* srv;
    server::CommandIds* ids;
    hcsm::Interpreter* interp;
    const NodeLog* log;
    Time* now;
    std::string mode;
    void on_event(const link::EventMsg& e) override {
      if (e.name == "cmd.reply") {
        json j = json::parse(e.data_json, nullptr, false);
        if (j.is_object() && j.contains("client") && j.contains("line"))
          if (j["client"].is_number_unsigned() && j["line"].is_string()) {
            const auto client = j["client"].get<uint64_t>();
            const auto& line = j["line"].get_ref<const std::string&>();
            if (ids->issued(line)) srv->reply(client, ids->translate(line, client));
          }
      } else if (e.name == "mode") {
        json j = json::parse(e.data_json, nullptr, false);
        if (j.is_string()) mode = j.get<std::string>();
      } else if (e.name == "vision.body_confirmed" || e.name == "vision.body_withdrawn") {
        json j = json::parse(e.data_json, nullptr, false);
        if (j.is_object()) (*log)(json{{"node", "deliberative"}, {"t", to_seconds(*now)}, {"event", e.name}, {"body", j}}.dump());
      }
    }
    void on_sample(const link::SampleMsg& s) override {
      if (s.name == "telemetry") srv->publish(telemetry_from(s.values, mode));
    }
    void on_state(link::LinkState st) override {
      bool up = st == link::LinkState::kUp;
      interp->enqueue({up ? "link.flight_up" : "link.flight_lost", hcsm::Value()});
      // Commands relayed and not finished will get no answer from a node that is gone: fail them
      // (its own failsafes fly the vehicle now); a late reply for one of them is dropped.
      if (!up)
        for (auto& [client, line] : ids->fail_all("flight node link lost: the command's outcome is unknown"))
          srv->reply(client, line);
      (*log)("{\"node\":\"deliberative\",\"t\":" + std::to_string(to_seconds(*now)) + ",\"event\":\"link.flight_" +
             (up ? "up" : "lost") + "\"}");
    }
  } h;
  h.srv = &srv, h.ids = &ids, h.interp = &interp, h.log = &log, h.now = &now_s;
  server::GroundLinkMonitor ground_link(c.ground_heartbeat_timeout_s);
  Executive exec;
  exec.add_loop({"deliberative", 10, [&](Time now, double) {
                   now_s = now;
                   fl.poll(now, h);
                   interp.step(now);
                   for (auto& [client, cmd] : inbox.try_take(kCommandsPerTick)) {
                     if (!relay) {
                       srv.reply(client, server::reply_status(cmd.id, "rejected", "flight node unreachable"));
                       continue;
                     }
                     cmd.id = ids.issue(client, cmd.id);
                     fl.send_event("cmd.request", json{{"client", client}, {"line", server::command_line(cmd)}}.dump());
                   }
                   bool ground_up = ground_link.update(srv.link_activity(), to_seconds(now) / c.speed);
                   fl.send_sample("ground.clients", to_seconds(now), {ground_up ? 1.0 : 0.0});
                 }});
  ScaledClock clock(c.speed);
  interp.start(clock.now());
  exec.run_realtime(clock, stop);
}

}  // namespace kestrel::kernel
