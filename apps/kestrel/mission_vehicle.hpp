// `kestrel mission run --vehicle SPEC`: which vehicle flies the one-UAV mission. "sim" (the default)
// is the built-in simulator; "mavlink:udp:HOST:PORT" a MAVLink autopilot at that UDP address
// (kernel/include/kestrel/kernel/mavlink/mavlink_vehicle.hpp; docs/MAVLINK.md), with Kestrel as its
// companion computer. The mission then runs in real time (or `--sim-speed` times faster, for an
// autopilot that is itself a simulation at that speed) from the autopilot's home.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/mavlink/mavlink_vehicle.hpp"
#include "kestrel/tasks/mission.hpp"

namespace kestrel::cli {

struct MissionVehicle {
  std::unique_ptr<kernel::MavlinkVehicle> mavlink;  ///< null: the built-in simulator
  std::unique_ptr<kernel::Clock> clock;             ///< the clock the mission must run on (null: caller's)
};

/// Parses the spec (UsageError when malformed); for a MAVLink autopilot, connects (std::runtime_error
/// when none answers within 10 s), sets cfg.home to its home and cfg.flown_vehicle to it.
MissionVehicle mission_vehicle(const std::string& spec, double sim_speed, tasks::MissionConfig& cfg);

}  // namespace kestrel::cli
