// The vehicle side of MAVLink, outgoing half: the telemetry streams, mission progress and STATUSTEXT
// (rates in mavlink_server.hpp; all in the simulation's time, from the node's estimate).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "mavlink/mavlink_server_impl.hpp"

namespace kestrel::kernel::mavlink_io {

namespace mp = mavlink_proto;
namespace msg = mavlink::msg;

mavlink::msg::StatusText status_text(std::uint8_t severity, std::string_view text) {
  msg::StatusText s;
  s.severity = severity;
  std::copy_n(text.begin(), std::min(text.size(), s.text.size()), s.text.begin());
  return s;
}

namespace {

template <class T>
T clamp_to(double v) {
  if (!std::isfinite(v)) return 0;
  return static_cast<T>(std::clamp(std::round(v), static_cast<double>(std::numeric_limits<T>::min()),
                                   static_cast<double>(std::numeric_limits<T>::max())));
}

/// True once per period: `next` is the due time of the stream.
bool due(double& next, double now, double rate_hz) {
  if (now + 1e-9 < next) return false;
  next = std::max(next + 1.0 / rate_hz, now);
  return true;
}

std::uint16_t counter(std::uint64_t n) { return static_cast<std::uint16_t>(std::min<std::uint64_t>(n, 65535)); }

}  // namespace

void MavlinkServer::Impl::publish(double t) {
  const auto& est = node.estimate();
  const VehicleStatus status = offboard.status();
  const auto boot_ms = static_cast<std::uint32_t>(std::max(0.0, t) * 1000.0);
  const double battery = status.battery_pct.value_or(100.0);

  // Chart mode changes worth telling the station: failsafes (critical) and the mode itself (info).
  const std::string mode = node.mode();
  if (mode != last_mode) {
    if (mode.rfind("fs_", 0) == 0) notice(mp::kSeverityCritical, "failsafe: " + mode);
    last_mode = mode;
  }

  if (due(next_slow, t, 1.0)) {
    msg::Heartbeat hb;
    hb.type = mp::kTypeHelicopter, hb.autopilot = mp::kAutopilotGeneric, hb.mavlink_version = 3;
    const auto intent = this->intent();
    hb.custom_mode = mp::custom_mode(intent, mp::kAutopilotGeneric);
    hb.base_mode = mp::kFlagCustomMode | mp::kFlagStabilize | (armed ? mp::kFlagArmed : 0) |
                   (intent == mp::Intent::kGuided ? mp::kFlagGuided : 0) |
                   (intent == mp::Intent::kMission ? mp::kFlagAuto : 0);
    hb.system_status = in_failsafe() ? mp::kStateCritical : armed ? mp::kStateActive : mp::kStateStandby;
    ch.send(hb);

    const auto& st = ch.stats();
    msg::SysStatus ss;
    ss.voltage_battery = std::numeric_limits<std::uint16_t>::max();
    ss.current_battery = -1;
    ss.battery_remaining = clamp_to<std::int8_t>(battery);
    ss.errors_comm = counter(st.dropped());
    ss.errors_count1 = counter(st.bad_crc);
    ss.errors_count2 = counter(st.truncated);
    ss.errors_count3 = counter(st.malformed);
    ss.errors_count4 = counter(st.unknown_message);
    ch.send(ss);

    msg::BatteryStatus bs;
    bs.voltages.fill(std::numeric_limits<std::uint16_t>::max());
    bs.temperature = std::numeric_limits<std::int16_t>::max();
    bs.current_battery = -1, bs.current_consumed = -1, bs.energy_consumed = -1;
    bs.battery_function = 1, bs.type = 1;  // MAV_BATTERY_FUNCTION_ALL, MAV_BATTERY_TYPE_LIPO
    bs.battery_remaining = clamp_to<std::int8_t>(battery);
    bs.charge_state = battery <= status.battery_critical_pct ? 3 : battery <= status.battery_low_pct ? 2 : 1;
    ch.send(bs);

    if (!missions.items().empty()) {
      msg::MissionCurrent mc;
      mc.seq = current_seq;
      mc.total = counter(missions.items().size());
      mc.mission_state = mission_running ? 3 : 2;  // MISSION_STATE_ACTIVE : NOT_STARTED
      ch.send(mc);
    }
    // Dropped frames: told once a second while the count grows.
    if (st.dropped() != reported_drops && t >= next_drop_note) {
      reported_drops = st.dropped();
      next_drop_note = t + 1.0;
      notice(mp::kSeverityWarning, "mavlink dropped " + std::to_string(st.dropped()) + ": crc " + std::to_string(st.bad_crc) +
                                       " trunc " + std::to_string(st.truncated) + " malf " + std::to_string(st.malformed) +
                                       " unk " + std::to_string(st.unknown_message));
    }
  }

  const auto g = frame.to_geodetic(est.pos_ned_m);
  const double amsl_m = frame.home().alt_m + est.alt_m();
  const double hdg_deg = std::fmod(est.yaw_rad * 180.0 / std::numbers::pi + 360.0, 360.0);
  if (due(next_fast, t, 50.0)) {
    msg::GlobalPositionInt gp;
    gp.time_boot_ms = boot_ms;
    gp.lat = clamp_to<std::int32_t>(g.lat_deg * 1e7), gp.lon = clamp_to<std::int32_t>(g.lon_deg * 1e7);
    gp.alt = clamp_to<std::int32_t>(amsl_m * 1000), gp.relative_alt = clamp_to<std::int32_t>(est.alt_m() * 1000);
    gp.vx = clamp_to<std::int16_t>(est.vel_ned_mps.x() * 100), gp.vy = clamp_to<std::int16_t>(est.vel_ned_mps.y() * 100);
    gp.vz = clamp_to<std::int16_t>(est.vel_ned_mps.z() * 100);
    gp.hdg = clamp_to<std::uint16_t>(hdg_deg * 100);
    ch.send(gp);

    msg::LocalPositionNed lp;
    lp.time_boot_ms = boot_ms;
    lp.x = static_cast<float>(est.pos_ned_m.x()), lp.y = static_cast<float>(est.pos_ned_m.y());
    lp.z = static_cast<float>(est.pos_ned_m.z());
    lp.vx = static_cast<float>(est.vel_ned_mps.x()), lp.vy = static_cast<float>(est.vel_ned_mps.y());
    lp.vz = static_cast<float>(est.vel_ned_mps.z());
    ch.send(lp);

    msg::Attitude at;
    at.time_boot_ms = boot_ms;
    at.roll = static_cast<float>(est.roll_rad), at.pitch = static_cast<float>(est.pitch_rad);
    at.yaw = static_cast<float>(est.yaw_rad);
    ch.send(at);
  }
  if (due(next_gps, t, 5.0)) {
    msg::GpsRawInt gr;
    gr.time_usec = static_cast<std::uint64_t>(std::max(0.0, t) * 1e6);
    const bool fix = !status.gps_age_s || *status.gps_age_s < 2.0;
    gr.fix_type = fix ? 3 : 0;
    gr.lat = clamp_to<std::int32_t>(g.lat_deg * 1e7), gr.lon = clamp_to<std::int32_t>(g.lon_deg * 1e7);
    gr.alt = clamp_to<std::int32_t>(amsl_m * 1000);
    gr.eph = 100, gr.epv = 150;
    gr.vel = clamp_to<std::uint16_t>(est.vel_ned_mps.head<2>().norm() * 100);
    gr.cog = clamp_to<std::uint16_t>(std::fmod(std::atan2(est.vel_ned_mps.y(), est.vel_ned_mps.x()) * 180 / std::numbers::pi + 360, 360) * 100);
    gr.satellites_visible = fix ? 12 : 0;
    ch.send(gr);
  }
  if (due(next_ext, t, 2.0)) {
    msg::ExtendedSysState es;
    const auto intent = this->intent();
    es.landed_state = est.on_ground ? mp::kLandedOnGround
                      : intent == mp::Intent::kTakeoff ? mp::kLandedTakeoff
                      : intent == mp::Intent::kLand    ? mp::kLandedLanding
                                                       : mp::kLandedInAir;
    ch.send(es);
  }
  if (guided && due(next_target, t, 10.0)) {
    if (target.global && target.pos_ned_m) {
      msg::PositionTargetGlobalInt pt;
      const auto tg = frame.to_geodetic(*target.pos_ned_m);
      pt.time_boot_ms = boot_ms, pt.coordinate_frame = mp::kFrameGlobalRelativeAltInt;
      pt.lat_int = clamp_to<std::int32_t>(tg.lat_deg * 1e7), pt.lon_int = clamp_to<std::int32_t>(tg.lon_deg * 1e7);
      pt.alt = static_cast<float>(tg.alt_m);
      pt.type_mask = mp::kIgnoreVelocity | mp::kIgnoreAccel | mp::kIgnoreYawRate;
      ch.send(pt);
    } else {
      msg::PositionTargetLocalNed pt;
      pt.time_boot_ms = boot_ms, pt.coordinate_frame = mp::kFrameLocalNed;
      std::uint16_t mask = mp::kIgnoreYawRate;
      if (target.pos_ned_m) pt.x = float(target.pos_ned_m->x()), pt.y = float(target.pos_ned_m->y()), pt.z = float(target.pos_ned_m->z());
      else mask |= mp::kIgnorePosition;
      if (target.vel_ned_mps) pt.vx = float(target.vel_ned_mps->x()), pt.vy = float(target.vel_ned_mps->y()), pt.vz = float(target.vel_ned_mps->z());
      else mask |= mp::kIgnoreVelocity;
      if (target.accel_ned_mps2) pt.afx = float(target.accel_ned_mps2->x()), pt.afy = float(target.accel_ned_mps2->y()), pt.afz = float(target.accel_ned_mps2->z());
      else mask |= mp::kIgnoreAccel;
      if (target.yaw_rad) pt.yaw = float(*target.yaw_rad);
      else mask |= mp::kIgnoreYaw;
      pt.type_mask = mask;
      ch.send(pt);
    }
  }
  for (auto s : reached) {
    msg::MissionItemReached r;
    r.seq = s;
    ch.send(r);
  }
  reached.clear();
  if (const std::string n = missions.take_notice(); !n.empty()) notice(mp::kSeverityInfo, n);
  for (const auto& [sev, text] : notices) ch.send(status_text(sev, text));
  notices.clear();
}

}  // namespace kestrel::kernel::mavlink_io
