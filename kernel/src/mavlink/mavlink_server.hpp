// The vehicle side of MAVLink (`kestrel sim serve --mavlink PORT`): the flight node of a simulated
// vehicle as MAVLink system 1, component 1, on UDP, sending to every station that spoke (the last 4).
//
//   out  HEARTBEAT 1 Hz, SYS_STATUS 1 Hz, BATTERY_STATUS 1 Hz, EXTENDED_SYS_STATE 2 Hz, GPS_RAW_INT 5 Hz,
//        GLOBAL_POSITION_INT / LOCAL_POSITION_NED / ATTITUDE 50 Hz, MISSION_CURRENT 1 Hz, POSITION_TARGET_*
//        10 Hz in guided mode, STATUSTEXT on events; rates in the simulation's (virtual) time
//   in   COMMAND_LONG (ARM_DISARM, NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH, MISSION_START, DO_SET_MODE)
//        answered by COMMAND_ACK; SET_MODE (answered by COMMAND_ACK with command 11, as ArduPilot does);
//        the mission protocol (mission_transfer.hpp); SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT,
//        flown in guided mode; HEARTBEAT of a ground station (the ground link while it keeps coming)
//
// Commands become flight commands of the node (the same checks as the JSON protocol's); the uploaded
// mission is flown leg by leg (mission_plan.hpp). Dropped frames are counted by the parser and
// reported in SYS_STATUS (errors_comm: all dropped; errors_count1..4: wrong CRC, truncated, malformed,
// unknown message) and in a STATUSTEXT when the count grows (at most once a second). Internal to the
// kernel; SimServer owns one when SimServerOptions::mavlink_port is set. docs/MAVLINK.md.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/mavlink/parser.hpp"
#include "kestrel/mavlink/signing.hpp"

namespace kestrel::kernel {
class FlightNode;
}

namespace kestrel::kernel::mavlink_io {

class OffboardVehicle;

struct MavlinkServerOptions {
  std::string address = "127.0.0.1";
  std::uint16_t port = 14550;
  std::uint8_t sysid = 1;
  /// Virtual seconds per real second (1 in real time; the sim's --speed); retries and the ground
  /// station's heartbeat timeout are in real time.
  double speed = 1;
  double gcs_timeout_s = 3;               ///< real seconds without a ground-station HEARTBEAT: link lost
  std::optional<mavlink::SigningKey> key; ///< sign what is sent and accept only signed frames
};

class MavlinkServer {
 public:
  /// Binds the port (throws std::runtime_error when it cannot). `node` flies `offboard`.
  MavlinkServer(MavlinkServerOptions options, FlightNode& node, OffboardVehicle& offboard);
  ~MavlinkServer();
  std::uint16_t port() const;
  /// Before the node's tick at `now`: takes in what arrived, hands commands to the node, sets the
  /// guided set-point.
  void receive(Time now);
  /// After the tick: telemetry due at `now`, mission progress.
  void publish(Time now);
  /// A ground station's HEARTBEAT arrived within the timeout (real time from `now`).
  bool ground_station_up(Time now) const;
  const mavlink::ParserStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel::mavlink_io
