// A MAVLink waypoint mission as the flight node flies it: uploaded items (MISSION_ITEM_INT) checked
// and grouped into legs, each one flight command — a take-off, a path through consecutive
// waypoints (one follow_path), a landing, a return to launch. Supported items: NAV_WAYPOINT,
// NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH, DO_CHANGE_SPEED, in the global frames (heights
// relative to home, or AMSL, converted with home's altitude). Internal to the kernel.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/mavlink/messages.hpp"

namespace kestrel::kernel::mavlink_io {

struct MissionLeg {
  server::Command command;            ///< takeoff, follow_path, land or return_home
  std::vector<std::uint16_t> seqs;    ///< the items it flies, in order
  std::vector<Eigen::Vector3d> points_ned_m;  ///< follow_path: each waypoint (for MISSION_ITEM_REACHED)
};

/// Why an item cannot be flown (MAV_MISSION_RESULT and a message), or nothing when all can.
struct MissionProblem {
  std::uint8_t result;
  std::string message;
};
std::optional<MissionProblem> check_item(const mavlink::msg::MissionItemInt& item);

/// The legs of a checked mission flown from `home`. A mission that does not start with a take-off
/// gets one to its first waypoint's height (at least 5 m) when the vehicle is on the ground.
std::vector<MissionLeg> plan_legs(const std::vector<mavlink::msg::MissionItemInt>& items, const gis::LatLonAlt& home,
                                  bool on_ground);

}  // namespace kestrel::kernel::mavlink_io
