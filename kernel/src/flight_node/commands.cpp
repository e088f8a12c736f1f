// Command validation on the flight node (see commands.hpp).
#include "commands.hpp"

namespace kestrel::kernel::detail {

std::string validate_command(PendingCommand& p, const CommandContext& ctx) {
  const auto& c = p.cmd;
  const auto& s = ctx.state;
  const bool airborne = !s.on_ground;
  const Eigen::Vector3d here = s.pos_ned_m;
  if (c.speed_mps && *c.speed_mps > ctx.max_speed_mps)
    return "speed_mps " + std::to_string(*c.speed_mps) + " exceeds the vehicle's " + std::to_string(ctx.max_speed_mps) +
           " m/s";
  std::vector<Eigen::Vector3d> check;
  if (c.name == "takeoff") {
    if (ctx.has_gps && !ctx.gps_ok) return "no GPS: take-off needs a position fix";
    check = {here, Eigen::Vector3d(here.x(), here.y(), -*c.alt_m)};
  } else if (c.name == "goto") {
    if (!airborne) return "on the ground: take off first";
    p.path_ned = {ctx.frame.to_ned(*c.lat, *c.lon, *c.alt_m)};
    check = {here, p.path_ned.back()};
  } else if (c.name == "follow_path") {
    if (!airborne) return "on the ground: take off first";
    for (const auto& q : c.points) p.path_ned.push_back(ctx.frame.to_ned(q[0], q[1], q[2]));
    check = {here};
    check.insert(check.end(), p.path_ned.begin(), p.path_ned.end());
  } else if (c.name == "land") {
    if (!airborne) return "already on the ground";
    if (c.lat) {
      Eigen::Vector3d t = ctx.frame.to_ned(*c.lat, *c.lon, 0.0);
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
    if (auto why = ctx.fence.check_path(check)) return *why;
  }
  return {};
}

std::string validate_ptu(const server::Command& cmd, const std::optional<GimbalState>& gimbal) {
  if (!gimbal) return "this vehicle has no pan-tilt unit";
  const auto& lim = gimbal->limits;
  if (*cmd.pan_deg < lim.pan_min_deg || *cmd.pan_deg > lim.pan_max_deg || *cmd.tilt_deg < lim.tilt_min_deg ||
      *cmd.tilt_deg > lim.tilt_max_deg)
    return "pan must be in [" + std::to_string(lim.pan_min_deg) + ", " + std::to_string(lim.pan_max_deg) +
           "] and tilt in [" + std::to_string(lim.tilt_min_deg) + ", " + std::to_string(lim.tilt_max_deg) + "] degrees";
  return {};
}

}  // namespace kestrel::kernel::detail
