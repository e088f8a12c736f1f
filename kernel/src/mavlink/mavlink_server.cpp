// The vehicle side of MAVLink, incoming half (mavlink_server.hpp): commands, modes, guided set-points,
// arming and the mission being flown. Telemetry is mavlink_telemetry.cpp.
#include "mavlink/mavlink_server.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "mavlink/mavlink_server_impl.hpp"

namespace kestrel::kernel::mavlink_io {

namespace mp = mavlink_proto;
namespace msg = mavlink::msg;
using mp::Intent;

namespace {
constexpr double kGuidedTimeout_s = 1.0;    // guided set-points older than this: back to hold
constexpr double kGuidedGain_per_s = 1.0;   // position target: velocity = gain * error (+ feed-forward)
constexpr double kReachedRadius_m = 3.0;    // a waypoint is reached within this distance
constexpr double kDisarmIdle_s = 10.0;      // armed on the ground without taking off: disarmed after

}  // namespace

MavlinkServer::Impl::Impl(MavlinkServerOptions o, FlightNode& n, OffboardVehicle& v)
    : opt(std::move(o)), node(n), offboard(v), frame(v.home()),
      ch(opt.address, opt.port, opt.sysid, mp::kCompAutopilot, signed_link(opt.key)), missions(ch) {
  if (opt.key) ch.encoder().enable_signing({*opt.key, 0});
}

Intent MavlinkServer::Impl::intent() const {
  if (guided) return Intent::kGuided;
  if (mission_running) return Intent::kMission;
  const std::string m = node.mode();
  if (m == "takeoff") return Intent::kTakeoff;
  if (m.find("land") != std::string::npos) return Intent::kLand;
  if (m == "return_home" || m.find("rth") != std::string::npos || m.find("return") != std::string::npos)
    return Intent::kReturn;
  return Intent::kHold;
}

void MavlinkServer::Impl::ack(std::uint16_t command, std::uint8_t result, std::uint8_t to_sys, std::uint8_t to_comp) {
  msg::CommandAck a;
  a.command = command, a.result = result, a.target_system = to_sys, a.target_component = to_comp;
  ch.send(a);
}

void MavlinkServer::Impl::submit(server::Command c, std::function<void(const std::string&, const std::string&)> on_status) {
  // Through the protocol's own parser: the same limits and messages as a JSON client's command.
  c.id = next_id++;
  landed_hold = false;
  const auto parsed = server::parse_line(server::command_line(c));
  if (parsed.kind != server::ParsedLine::Kind::kCommand) return on_status("rejected", parsed.error);
  node.submit(parsed.command, [on_status](const std::string& line) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object()) return;
    on_status(j.value("status", ""), j.value("error", ""));
  });
}

void MavlinkServer::Impl::submit_acked(server::Command c, std::uint16_t command, std::uint8_t to_sys,
                                       std::uint8_t to_comp) {
  auto answered = std::make_shared<bool>(false);
  submit(std::move(c), [this, answered, command, to_sys, to_comp](const std::string& status, const std::string& error) {
    if (*answered) {
      if (status == "failed") notice(mp::kSeverityWarning, "command " + std::to_string(command) + " failed: " + error);
      return;
    }
    *answered = true;
    ack(command, status == "rejected" ? mp::kResultDenied : mp::kResultAccepted, to_sys, to_comp);
    if (status == "rejected") notice(mp::kSeverityWarning, "command " + std::to_string(command) + " denied: " + error);
  });
}

void MavlinkServer::Impl::end_guided(const std::string& why) {
  if (!guided) return;
  guided = false;
  offboard.set_override(std::nullopt);
  notice(mp::kSeverityWarning, "guided ended: " + why);
}

void MavlinkServer::Impl::hold_after_guided() {
  if (on_ground()) {
    landed_hold = true;
    return;
  }
  server::Command c;
  c.name = "hover";
  submit(c, [](const std::string&, const std::string&) {});
}

void MavlinkServer::Impl::update_override() {
  if (landed_hold && !on_ground()) landed_hold = false;
  if (guided || !landed_hold) return;
  Setpoint rest;  // zero velocity on the ground: the controller keeps the rotor at rest
  rest.yaw_rad = node.estimate().yaw_rad;
  offboard.set_override(rest);
}

void MavlinkServer::Impl::set_mode(Intent want, std::uint16_t ack_command, std::uint8_t to_sys, std::uint8_t to_comp) {
  if (in_failsafe()) {
    notice(mp::kSeverityWarning, "mode change refused: a failsafe is in control");
    return ack(ack_command, mp::kResultTemporarilyRejected, to_sys, to_comp);
  }
  switch (want) {
    case Intent::kGuided:
      if (!armed || on_ground() || node.mode() == "ground") {
        notice(mp::kSeverityWarning, "guided needs the vehicle armed and airborne: take off first");
        return ack(ack_command, mp::kResultDenied, to_sys, to_comp);
      }
      mission_running = false;
      if (!guided) {
        target = GuidedTarget{node.estimate().pos_ned_m, std::nullopt, std::nullopt, std::nullopt, now_s};
        // The chart hovers under the guided set-points, so that nothing it was doing resumes after.
        server::Command hover;
        hover.name = "hover";
        submit(hover, [](const std::string&, const std::string&) {});
      }
      guided = true;
      return ack(ack_command, mp::kResultAccepted, to_sys, to_comp);
    case Intent::kMission:
      return start_mission(ack_command, to_sys, to_comp);
    case Intent::kTakeoff:
      return ack(ack_command, mp::kResultUnsupported, to_sys, to_comp);  // NAV_TAKEOFF carries the height
    default:
      break;
  }
  guided = false, mission_running = false;
  offboard.set_override(std::nullopt);
  server::Command c;
  c.name = want == Intent::kHold ? "hover" : want == Intent::kLand ? "land" : "return_home";
  submit_acked(c, ack_command, to_sys, to_comp);
}

void MavlinkServer::Impl::start_mission(std::uint16_t ack_command, std::uint8_t to_sys, std::uint8_t to_comp) {
  if (missions.items().empty() || !armed) {
    notice(mp::kSeverityWarning, missions.items().empty() ? "no mission to fly" : "mission start needs the vehicle armed");
    return ack(ack_command, mp::kResultDenied, to_sys, to_comp);
  }
  legs = plan_legs(missions.items(), frame.home(), on_ground());
  guided = false;
  offboard.set_override(std::nullopt);
  mission_running = true;
  leg = 0;
  current_seq = missions.items().front().seq;
  ack(ack_command, mp::kResultAccepted, to_sys, to_comp);
  notice(mp::kSeverityInfo, "mission started: " + std::to_string(legs.size()) + " legs");
  run_leg();
}

void MavlinkServer::Impl::run_leg() {
  if (!mission_running) return;
  if (leg >= legs.size()) {
    mission_running = false;
    notice(mp::kSeverityInfo, "mission complete");
    return;
  }
  leg_point = 0;
  if (!legs[leg].seqs.empty()) current_seq = legs[leg].seqs.front();
  const std::size_t this_leg = leg;
  submit(legs[leg].command, [this, this_leg](const std::string& status, const std::string& error) {
    if (!mission_running || leg != this_leg) return;
    if (status == "done") {
      for (auto s : legs[leg].seqs)
        if (std::find(reached.begin(), reached.end(), s) == reached.end()) reached.push_back(s);
      ++leg;
      run_leg();
    } else if (status == "rejected" || status == "failed") {
      mission_running = false;
      notice(mp::kSeverityCritical, "mission ended at item " + std::to_string(current_seq) + ": " + error);
    }
  });
}

void MavlinkServer::Impl::command_long(const mavlink::Frame& f) {
  const auto c = f.as<msg::CommandLong>();
  if (c.target_system != 0 && c.target_system != opt.sysid) return;
  const std::uint8_t to_sys = f.sysid, to_comp = f.compid;
  switch (c.command) {
    case mp::kCmdArmDisarm:
      if (c.param1 >= 0.5) {
        if (!armed && (!on_ground() || in_failsafe())) return ack(c.command, mp::kResultDenied, to_sys, to_comp);
        if (!armed) armed = true, armed_at_s = now_s, flew_since_arm = false;
        return ack(c.command, mp::kResultAccepted, to_sys, to_comp);
      }
      if (!on_ground()) {
        notice(mp::kSeverityWarning, "disarm refused: in the air");
        return ack(c.command, mp::kResultDenied, to_sys, to_comp);
      }
      armed = false;
      if (guided) end_guided("disarmed"), hold_after_guided();
      return ack(c.command, mp::kResultAccepted, to_sys, to_comp);
    case mp::kCmdNavTakeoff: {
      if (!armed) {
        notice(mp::kSeverityWarning, "take-off refused: not armed");
        return ack(c.command, mp::kResultDenied, to_sys, to_comp);
      }
      server::Command t;
      t.name = "takeoff";
      t.alt_m = std::isfinite(c.param7) && c.param7 > frame.home().alt_m ? c.param7 - frame.home().alt_m : 10.0;
      guided = false, mission_running = false;
      offboard.set_override(std::nullopt);
      return submit_acked(t, c.command, to_sys, to_comp);
    }
    case mp::kCmdNavLand:
    case mp::kCmdNavRtl: {
      server::Command t;
      t.name = c.command == mp::kCmdNavLand ? "land" : "return_home";
      if (c.command == mp::kCmdNavLand && std::isfinite(c.param5) && std::isfinite(c.param6) &&
          (c.param5 != 0 || c.param6 != 0))
        t.lat = c.param5, t.lon = c.param6;
      guided = false, mission_running = false;
      offboard.set_override(std::nullopt);
      return submit_acked(t, c.command, to_sys, to_comp);
    }
    case mp::kCmdMissionStart:
      return start_mission(c.command, to_sys, to_comp);
    case mp::kCmdDoSetMode: {
      const auto want = mp::intent_of(static_cast<std::uint32_t>(c.param2), mp::kAutopilotGeneric);
      if (!want) return ack(c.command, mp::kResultUnsupported, to_sys, to_comp);
      return set_mode(*want, c.command, to_sys, to_comp);
    }
    default:
      return ack(c.command, mp::kResultUnsupported, to_sys, to_comp);
  }
}

void MavlinkServer::Impl::set_target(const mavlink::Frame& f) {
  GuidedTarget t;
  std::uint16_t mask = 0;
  if (f.msgid == msg::SetPositionTargetLocalNed::kId) {
    const auto s = f.as<msg::SetPositionTargetLocalNed>();
    if ((s.target_system != 0 && s.target_system != opt.sysid) || s.coordinate_frame != mp::kFrameLocalNed) return;
    mask = s.type_mask;
    if (!(mask & mp::kIgnorePosition)) t.pos_ned_m = Eigen::Vector3d(s.x, s.y, s.z);
    if (!(mask & mp::kIgnoreVelocity)) t.vel_ned_mps = Eigen::Vector3d(s.vx, s.vy, s.vz);
    if (!(mask & mp::kIgnoreAccel)) t.accel_ned_mps2 = Eigen::Vector3d(s.afx, s.afy, s.afz);
    if (!(mask & mp::kIgnoreYaw)) t.yaw_rad = s.yaw;
  } else {
    const auto s = f.as<msg::SetPositionTargetGlobalInt>();
    if ((s.target_system != 0 && s.target_system != opt.sysid) ||
        (s.coordinate_frame != mp::kFrameGlobalInt && s.coordinate_frame != mp::kFrameGlobalRelativeAltInt))
      return;
    mask = s.type_mask;
    const double h = s.coordinate_frame == mp::kFrameGlobalInt ? s.alt - frame.home().alt_m : s.alt;
    if (!(mask & mp::kIgnorePosition)) t.pos_ned_m = frame.to_ned(s.lat_int * 1e-7, s.lon_int * 1e-7, h);
    if (!(mask & mp::kIgnoreVelocity)) t.vel_ned_mps = Eigen::Vector3d(s.vx, s.vy, s.vz);
    if (!(mask & mp::kIgnoreAccel)) t.accel_ned_mps2 = Eigen::Vector3d(s.afx, s.afy, s.afz);
    if (!(mask & mp::kIgnoreYaw)) t.yaw_rad = s.yaw;
    t.global = true;
  }
  auto finite = [](const std::optional<Eigen::Vector3d>& v) { return !v || v->allFinite(); };
  if (!finite(t.pos_ned_m) || !finite(t.vel_ned_mps) || !finite(t.accel_ned_mps2) ||
      (t.yaw_rad && !std::isfinite(*t.yaw_rad)) || (!t.pos_ned_m && !t.vel_ned_mps))
    return;  // nothing flyable in it
  t.t_s = now_s;
  target = t;
}

void MavlinkServer::Impl::handle(const mavlink::Frame& f) {
  switch (f.msgid) {
    case msg::Heartbeat::kId:
      if (f.as<msg::Heartbeat>().type == mp::kTypeGcs || f.sysid != opt.sysid) gcs_beat_real_s = real_s(now_s);
      return;
    case msg::CommandLong::kId:
      return command_long(f);
    case msg::SetMode::kId: {
      const auto s = f.as<msg::SetMode>();
      if (s.target_system != opt.sysid) return;
      const auto want = (s.base_mode & mp::kFlagCustomMode) ? mp::intent_of(s.custom_mode, mp::kAutopilotGeneric)
                                                            : std::nullopt;
      if (!want) return ack(msg::SetMode::kId, mp::kResultUnsupported, f.sysid, f.compid);
      return set_mode(*want, msg::SetMode::kId, f.sysid, f.compid);
    }
    case msg::SetPositionTargetLocalNed::kId:
    case msg::SetPositionTargetGlobalInt::kId:
      return set_target(f);
    default:
      missions.handle(f, real_s(now_s), mission_running);
  }
}

void MavlinkServer::Impl::update_guided() {
  if (!guided) return;
  if (in_failsafe()) return end_guided("failsafe " + node.mode());
  if (now_s - target.t_s > kGuidedTimeout_s) {
    // On the ground (a companion that landed and went away) the vehicle stays down and is disarmed.
    end_guided(on_ground() ? "set-points lost on the ground: landed" : "set-points lost, holding");
    return hold_after_guided();
  }
  const auto& est = node.estimate();
  Setpoint sp;
  sp.yaw_rad = target.yaw_rad.value_or(est.yaw_rad);
  if (target.vel_ned_mps) sp.vel_ned_mps = *target.vel_ned_mps;
  if (target.accel_ned_mps2) sp.accel_ned_mps2 = *target.accel_ned_mps2;
  if (target.pos_ned_m) sp.vel_ned_mps += kGuidedGain_per_s * (*target.pos_ned_m - est.pos_ned_m);
  const double vmax = offboard.max_speed_mps();
  if (sp.vel_ned_mps.norm() > vmax) sp.vel_ned_mps *= vmax / sp.vel_ned_mps.norm();
  offboard.set_override(sp);
}

void MavlinkServer::Impl::update_mission() {
  if (!mission_running) return;
  if (in_failsafe()) {
    mission_running = false;
    notice(mp::kSeverityCritical, "mission ended by failsafe " + node.mode());
    return;
  }
  const auto& l = legs[leg];
  if (l.command.name != "follow_path") return;
  while (leg_point < l.points_ned_m.size() &&
         (node.estimate().pos_ned_m - l.points_ned_m[leg_point]).norm() < kReachedRadius_m) {
    reached.push_back(l.seqs[leg_point]);
    ++leg_point;
    if (leg_point < l.seqs.size()) current_seq = l.seqs[leg_point];
  }
}

void MavlinkServer::Impl::update_arming() {
  if (!on_ground()) flew_since_arm = true;
  if (!armed && !on_ground()) armed = true;  // flown by a JSON client: armed as far as MAVLink can tell
  const bool idle_on_ground = on_ground() && (node.mode() == "ground" || landed_hold);
  if (armed && idle_on_ground && (flew_since_arm || now_s - armed_at_s > kDisarmIdle_s) && !mission_running) {
    armed = false;
    end_guided("landed");
    notice(mp::kSeverityInfo, "landed: disarmed");
  }
}

MavlinkServer::MavlinkServer(MavlinkServerOptions options, FlightNode& node, OffboardVehicle& offboard)
    : impl_(std::make_unique<Impl>(std::move(options), node, offboard)) {}
MavlinkServer::~MavlinkServer() = default;
std::uint16_t MavlinkServer::port() const { return impl_->ch.port(); }
const mavlink::ParserStats& MavlinkServer::stats() const { return impl_->ch.stats(); }

bool MavlinkServer::ground_station_up(Time now) const {
  return impl_->real_s(to_seconds(now)) - impl_->gcs_beat_real_s <= impl_->opt.gcs_timeout_s;
}

void MavlinkServer::receive(Time now) {
  auto& m = *impl_;
  m.now_s = to_seconds(now);
  m.ch.poll([&m](const mavlink::Frame& f) { m.handle(f); });
  m.missions.update(m.real_s(m.now_s));
  m.update_guided();
  m.update_override();
}

void MavlinkServer::publish(Time now) {
  auto& m = *impl_;
  m.now_s = to_seconds(now);
  m.update_mission();
  m.update_arming();
  m.publish(m.now_s);
}

}  // namespace kestrel::kernel::mavlink_io
