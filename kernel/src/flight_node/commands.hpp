// Command validation on the flight node: a command of the flight command protocol is checked at once,
// before anything moves, against the vehicle's envelope, its state and the geofence on the command's
// whole path, and its target or path is resolved into the vehicle's NED frame. The chart then decides
// whether to accept it in the current mode (flight_node.cpp).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/kernel/vehicle.hpp"

namespace kestrel::kernel::detail {

struct PendingCommand {
  server::Command cmd;
  ReplyFn reply;
  std::vector<Eigen::Vector3d> path_ned;  ///< resolved target / path in the local frame
};

/// What a command is checked against.
struct CommandContext {
  const VehicleState& state;   ///< the estimate
  double max_speed_mps;
  bool has_gps;
  bool gps_ok;
  const Geofence& fence;
  const HomeFrame& frame;
};

/// Checks `p.cmd` (any command but set_ptu) and fills p.path_ned. Returns the reason to reject it, or "".
std::string validate_command(PendingCommand& p, const CommandContext& c);

/// Checks a set_ptu command against the vehicle's pan-tilt unit (absent: the vehicle has none).
std::string validate_ptu(const server::Command& cmd, const std::optional<GimbalState>& gimbal);

}  // namespace kestrel::kernel::detail
