// A vehicle flown through a MAVLink autopilot (PX4, ArduPilot Copter, or Kestrel's own `sim serve
// --mavlink`), with Kestrel as its companion computer: the flight node's set-points go out as
// guided/offboard SET_POSITION_TARGET_LOCAL_NED (velocity, acceleration feed-forward, yaw), and the
// autopilot's telemetry comes in as the vehicle's state and status.
//
// The flight node only sends set-points; the backend turns them into the autopilot's procedure:
//   on the ground, disarmed, asked to climb  -> COMMAND_LONG ARM_DISARM(1), then NAV_TAKEOFF to
//                                               `takeoff_alt_m` above home
//   airborne at that height                  -> the guided mode (SET_MODE; PX4 OFFBOARD, Copter GUIDED),
//                                               then every control period's set-point
//   on the ground again, not asked to climb  -> ARM_DISARM(0)
// Every request is repeated each second until the autopilot's HEARTBEAT shows it done. When the
// autopilot leaves the guided mode on its own (its failsafe: battery, geofence, lost set-points, a
// pilot), the backend stops commanding and reports the chart event `autopilot.failsafe`
// (take_events()); `autopilot.link_lost` when its HEARTBEATs stop for `link_timeout_s`. Its
// battery (BATTERY_STATUS / SYS_STATUS) is the vehicle's, so Kestrel's own battery failsafes apply.
//
// Besides the Vehicle interface, the same commands are there to call directly (arm, takeoff, land,
// return to launch, a mode, a position target). Time: advance(dt_s) — the control period — is the
// only clock; connect() waits on the caller's clock. docs/MAVLINK.md.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/mavlink/modes.hpp"
#include "kestrel/kernel/vehicle.hpp"
#include "kestrel/mavlink/signing.hpp"

namespace kestrel::kernel {

struct MavlinkVehicleOptions {
  std::string host = "127.0.0.1";  ///< the autopilot's UDP address and port
  std::uint16_t port = 14550;
  std::string name = "uav";
  std::uint8_t sysid = 1, compid = mavlink_proto::kCompOnboardComputer;  ///< ours: a companion of system 1
  std::uint8_t target_sysid = 1, target_compid = mavlink_proto::kCompAutopilot;
  double max_speed_mps = 10;
  double takeoff_alt_m = 3;     ///< NAV_TAKEOFF height above home, before guided control
  double setpoint_rate_hz = 50; ///< set-points sent at most this often (control-period time)
  double link_timeout_s = 3;
  std::optional<mavlink::SigningKey> key;  ///< sign what is sent, accept only signed frames
};

/// Where the backend is in the autopilot's procedure (see the file comment).
enum class MavlinkPhase { kIdle, kArming, kTakingOff, kEnteringGuided, kGuided, kDisarming, kAutopilot };

class MavlinkVehicle final : public Vehicle {
 public:
  /// Binds an ephemeral UDP port toward host:port (throws std::runtime_error when it cannot).
  explicit MavlinkVehicle(MavlinkVehicleOptions options);
  ~MavlinkVehicle() override;

  /// Sends HEARTBEATs and takes in telemetry until the autopilot's HEARTBEAT and position have come
  /// (home: its first position on the ground). False after `timeout_s` of `clock`'s time.
  bool connect(Clock& clock, double timeout_s);

  const std::string& name() const override;
  gis::LatLonAlt home() const override;
  double max_speed_mps() const override;
  const VehicleState& state() const override;
  VehicleStatus status() const override;
  void send(const Setpoint& sp) override;
  void advance(double dt_s) override;
  std::vector<std::string> take_events() override;

  // Direct commands (each one COMMAND_LONG / SET_MODE / SET_POSITION_TARGET, sent at once).
  void arm(bool on);
  void takeoff(double height_m);
  void land();
  void return_to_launch();
  void set_mode(mavlink_proto::Intent intent);
  void position_target(const Eigen::Vector3d& pos_ned_m, std::optional<double> yaw_rad = std::nullopt);

  MavlinkPhase phase() const;
  bool armed() const;
  /// The autopilot's mode, when its custom_mode is one of the known intents.
  std::optional<mavlink_proto::Intent> mode() const;
  /// The autopilot's STATUSTEXTs so far (the last 100).
  const std::vector<std::string>& status_texts() const;
  /// The last COMMAND_ACK result of a command (MAV_RESULT), if one came.
  std::optional<std::uint8_t> last_ack(std::uint16_t command) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel
