// MavlinkServer's state, shared by its two files: mavlink_server.cpp (what comes in: commands, modes,
// guided set-points, the mission being flown) and mavlink_telemetry.cpp (what goes out).
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/mavlink/modes.hpp"
#include "mavlink/channel.hpp"
#include "mavlink/mavlink_server.hpp"
#include "mavlink/mission_plan.hpp"
#include "mavlink/mission_transfer.hpp"
#include "mavlink/offboard_vehicle.hpp"

namespace kestrel::kernel::mavlink_io {

/// A guided-mode target (SET_POSITION_TARGET_*): what is not ignored by its type mask.
struct GuidedTarget {
  std::optional<Eigen::Vector3d> pos_ned_m, vel_ned_mps, accel_ned_mps2;
  std::optional<double> yaw_rad;
  double t_s = -1e300;  ///< virtual time it arrived
  bool global = false;  ///< came as SET_POSITION_TARGET_GLOBAL_INT
};

struct MavlinkServer::Impl {
  Impl(MavlinkServerOptions o, FlightNode& n, OffboardVehicle& v);

  MavlinkServerOptions opt;
  FlightNode& node;
  OffboardVehicle& offboard;
  HomeFrame frame;
  Channel ch;
  MissionTransfer missions;
  std::int64_t next_id = 1'000'000'000;  // flight-command ids, apart from the JSON clients'

  bool armed = false, flew_since_arm = false;
  double armed_at_s = 0;
  bool guided = false;
  /// Guided control ended on the ground with the chart still in an airborne state (a companion that
  /// landed the vehicle): the rotor is held at rest until the next flight command.
  bool landed_hold = false;
  GuidedTarget target;
  double now_s = 0;                     // virtual
  double gcs_beat_real_s = -1e300;

  // The mission being flown.
  bool mission_running = false;
  std::vector<MissionLeg> legs;
  std::size_t leg = 0, leg_point = 0;
  std::uint16_t current_seq = 0;
  std::vector<std::uint16_t> reached;   // to announce (MISSION_ITEM_REACHED)

  // Telemetry schedule (virtual seconds of the next message of each stream) and reporting.
  double next_fast = 0, next_gps = 0, next_ext = 0, next_slow = 0, next_target = 0, next_drop_note = 0;
  std::uint64_t reported_drops = 0;
  std::string last_mode;
  std::vector<std::pair<std::uint8_t, std::string>> notices;  // STATUSTEXT to send

  double real_s(double virtual_s) const { return virtual_s / opt.speed; }
  bool on_ground() const { return node.estimate().on_ground; }
  bool in_failsafe() const { return node.mode().rfind("fs_", 0) == 0; }
  mavlink_proto::Intent intent() const;
  void notice(std::uint8_t severity, std::string text) { notices.emplace_back(severity, std::move(text)); }

  void handle(const mavlink::Frame& f);
  void command_long(const mavlink::Frame& f);
  void set_mode(mavlink_proto::Intent intent, std::uint16_t ack_command, std::uint8_t to_sys, std::uint8_t to_comp);
  void set_target(const mavlink::Frame& f);
  void ack(std::uint16_t command, std::uint8_t result, std::uint8_t to_sys, std::uint8_t to_comp);
  /// Submits a flight command; `on_status(status, error)` gets each reply of the node.
  void submit(server::Command c, std::function<void(const std::string&, const std::string&)> on_status);
  /// Submits a command and answers COMMAND_ACK from the node's first reply.
  void submit_acked(server::Command c, std::uint16_t command, std::uint8_t to_sys, std::uint8_t to_comp);
  void start_mission(std::uint16_t ack_command, std::uint8_t to_sys, std::uint8_t to_comp);
  void run_leg();
  void end_guided(const std::string& why);
  /// After guided control: hold where it is (the chart's hover), or stay landed on the ground.
  void hold_after_guided();
  /// The guided set-point, or the landed hold, or nothing (the chart's law flies).
  void update_override();
  void update_guided();
  void update_mission();
  void update_arming();

  void publish(double t_s);
};

}  // namespace kestrel::kernel::mavlink_io
