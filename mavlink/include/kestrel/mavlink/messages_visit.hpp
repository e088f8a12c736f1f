// Field visitors for the generated MAVLink messages (mavlink/tools/gen_messages.js — do not edit):
// visit_fields(m, f) calls f(name, field) for every field of m in wire order (std::array for arrays);
// with_message(id, f) calls f(M{}) for the message type of id. For tools and tests that handle every
// message alike (tests/mavlink/interop_tool.cpp); the codec itself does not use them.
#pragma once

#include <type_traits>

#include "kestrel/mavlink/messages.hpp"

namespace kestrel::mavlink::msg {

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, Heartbeat>
void visit_fields(M& m, F&& f) {
  f("custom_mode", m.custom_mode);
  f("type", m.type);
  f("autopilot", m.autopilot);
  f("base_mode", m.base_mode);
  f("system_status", m.system_status);
  f("mavlink_version", m.mavlink_version);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, SysStatus>
void visit_fields(M& m, F&& f) {
  f("onboard_control_sensors_present", m.onboard_control_sensors_present);
  f("onboard_control_sensors_enabled", m.onboard_control_sensors_enabled);
  f("onboard_control_sensors_health", m.onboard_control_sensors_health);
  f("load", m.load);
  f("voltage_battery", m.voltage_battery);
  f("current_battery", m.current_battery);
  f("drop_rate_comm", m.drop_rate_comm);
  f("errors_comm", m.errors_comm);
  f("errors_count1", m.errors_count1);
  f("errors_count2", m.errors_count2);
  f("errors_count3", m.errors_count3);
  f("errors_count4", m.errors_count4);
  f("battery_remaining", m.battery_remaining);
  f("onboard_control_sensors_present_extended", m.onboard_control_sensors_present_extended);
  f("onboard_control_sensors_enabled_extended", m.onboard_control_sensors_enabled_extended);
  f("onboard_control_sensors_health_extended", m.onboard_control_sensors_health_extended);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, SetMode>
void visit_fields(M& m, F&& f) {
  f("custom_mode", m.custom_mode);
  f("target_system", m.target_system);
  f("base_mode", m.base_mode);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, GpsRawInt>
void visit_fields(M& m, F&& f) {
  f("time_usec", m.time_usec);
  f("lat", m.lat);
  f("lon", m.lon);
  f("alt", m.alt);
  f("eph", m.eph);
  f("epv", m.epv);
  f("vel", m.vel);
  f("cog", m.cog);
  f("fix_type", m.fix_type);
  f("satellites_visible", m.satellites_visible);
  f("alt_ellipsoid", m.alt_ellipsoid);
  f("h_acc", m.h_acc);
  f("v_acc", m.v_acc);
  f("vel_acc", m.vel_acc);
  f("hdg_acc", m.hdg_acc);
  f("yaw", m.yaw);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, Attitude>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("roll", m.roll);
  f("pitch", m.pitch);
  f("yaw", m.yaw);
  f("rollspeed", m.rollspeed);
  f("pitchspeed", m.pitchspeed);
  f("yawspeed", m.yawspeed);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, LocalPositionNed>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, GlobalPositionInt>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("lat", m.lat);
  f("lon", m.lon);
  f("alt", m.alt);
  f("relative_alt", m.relative_alt);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("hdg", m.hdg);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionCurrent>
void visit_fields(M& m, F&& f) {
  f("seq", m.seq);
  f("total", m.total);
  f("mission_state", m.mission_state);
  f("mission_mode", m.mission_mode);
  f("mission_id", m.mission_id);
  f("fence_id", m.fence_id);
  f("rally_points_id", m.rally_points_id);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionRequestList>
void visit_fields(M& m, F&& f) {
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("mission_type", m.mission_type);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionCount>
void visit_fields(M& m, F&& f) {
  f("count", m.count);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("mission_type", m.mission_type);
  f("opaque_id", m.opaque_id);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionClearAll>
void visit_fields(M& m, F&& f) {
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("mission_type", m.mission_type);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionItemReached>
void visit_fields(M& m, F&& f) {
  f("seq", m.seq);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionAck>
void visit_fields(M& m, F&& f) {
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("type", m.type);
  f("mission_type", m.mission_type);
  f("opaque_id", m.opaque_id);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionRequestInt>
void visit_fields(M& m, F&& f) {
  f("seq", m.seq);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("mission_type", m.mission_type);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, MissionItemInt>
void visit_fields(M& m, F&& f) {
  f("param1", m.param1);
  f("param2", m.param2);
  f("param3", m.param3);
  f("param4", m.param4);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("seq", m.seq);
  f("command", m.command);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("frame", m.frame);
  f("current", m.current);
  f("autocontinue", m.autocontinue);
  f("mission_type", m.mission_type);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, CommandLong>
void visit_fields(M& m, F&& f) {
  f("param1", m.param1);
  f("param2", m.param2);
  f("param3", m.param3);
  f("param4", m.param4);
  f("param5", m.param5);
  f("param6", m.param6);
  f("param7", m.param7);
  f("command", m.command);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("confirmation", m.confirmation);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, CommandAck>
void visit_fields(M& m, F&& f) {
  f("command", m.command);
  f("result", m.result);
  f("progress", m.progress);
  f("result_param2", m.result_param2);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, SetPositionTargetLocalNed>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("afx", m.afx);
  f("afy", m.afy);
  f("afz", m.afz);
  f("yaw", m.yaw);
  f("yaw_rate", m.yaw_rate);
  f("type_mask", m.type_mask);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("coordinate_frame", m.coordinate_frame);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, PositionTargetLocalNed>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("afx", m.afx);
  f("afy", m.afy);
  f("afz", m.afz);
  f("yaw", m.yaw);
  f("yaw_rate", m.yaw_rate);
  f("type_mask", m.type_mask);
  f("coordinate_frame", m.coordinate_frame);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, SetPositionTargetGlobalInt>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("lat_int", m.lat_int);
  f("lon_int", m.lon_int);
  f("alt", m.alt);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("afx", m.afx);
  f("afy", m.afy);
  f("afz", m.afz);
  f("yaw", m.yaw);
  f("yaw_rate", m.yaw_rate);
  f("type_mask", m.type_mask);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("coordinate_frame", m.coordinate_frame);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, PositionTargetGlobalInt>
void visit_fields(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("lat_int", m.lat_int);
  f("lon_int", m.lon_int);
  f("alt", m.alt);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("afx", m.afx);
  f("afy", m.afy);
  f("afz", m.afz);
  f("yaw", m.yaw);
  f("yaw_rate", m.yaw_rate);
  f("type_mask", m.type_mask);
  f("coordinate_frame", m.coordinate_frame);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, BatteryStatus>
void visit_fields(M& m, F&& f) {
  f("current_consumed", m.current_consumed);
  f("energy_consumed", m.energy_consumed);
  f("temperature", m.temperature);
  f("voltages", m.voltages);
  f("current_battery", m.current_battery);
  f("id", m.id);
  f("battery_function", m.battery_function);
  f("type", m.type);
  f("battery_remaining", m.battery_remaining);
  f("time_remaining", m.time_remaining);
  f("charge_state", m.charge_state);
  f("voltages_ext", m.voltages_ext);
  f("mode", m.mode);
  f("fault_bitmask", m.fault_bitmask);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, ExtendedSysState>
void visit_fields(M& m, F&& f) {
  f("vtol_state", m.vtol_state);
  f("landed_state", m.landed_state);
}

template <class M, class F>
  requires std::is_same_v<std::remove_const_t<M>, StatusText>
void visit_fields(M& m, F&& f) {
  f("severity", m.severity);
  f("text", m.text);
  f("id", m.id);
  f("chunk_seq", m.chunk_seq);
}

/// Calls f(M{}) for the message type M with id `id`; false when Kestrel does not know it.
template <class F>
bool with_message(std::uint32_t id, F&& f) {
  switch (id) {
    case Heartbeat::kId: f(Heartbeat{}); return true;
    case SysStatus::kId: f(SysStatus{}); return true;
    case SetMode::kId: f(SetMode{}); return true;
    case GpsRawInt::kId: f(GpsRawInt{}); return true;
    case Attitude::kId: f(Attitude{}); return true;
    case LocalPositionNed::kId: f(LocalPositionNed{}); return true;
    case GlobalPositionInt::kId: f(GlobalPositionInt{}); return true;
    case MissionCurrent::kId: f(MissionCurrent{}); return true;
    case MissionRequestList::kId: f(MissionRequestList{}); return true;
    case MissionCount::kId: f(MissionCount{}); return true;
    case MissionClearAll::kId: f(MissionClearAll{}); return true;
    case MissionItemReached::kId: f(MissionItemReached{}); return true;
    case MissionAck::kId: f(MissionAck{}); return true;
    case MissionRequestInt::kId: f(MissionRequestInt{}); return true;
    case MissionItemInt::kId: f(MissionItemInt{}); return true;
    case CommandLong::kId: f(CommandLong{}); return true;
    case CommandAck::kId: f(CommandAck{}); return true;
    case SetPositionTargetLocalNed::kId: f(SetPositionTargetLocalNed{}); return true;
    case PositionTargetLocalNed::kId: f(PositionTargetLocalNed{}); return true;
    case SetPositionTargetGlobalInt::kId: f(SetPositionTargetGlobalInt{}); return true;
    case PositionTargetGlobalInt::kId: f(PositionTargetGlobalInt{}); return true;
    case BatteryStatus::kId: f(BatteryStatus{}); return true;
    case ExtendedSysState::kId: f(ExtendedSysState{}); return true;
    case StatusText::kId: f(StatusText{}); return true;
    default: return false;
  }
}

}  // namespace kestrel::mavlink::msg
