// The flight command protocol (JSON lines; the contract scripts rely on, issue 6):
//
//   client -> {"auth":"TOKEN"}                        server -> {"ok":true}   (anything else: closed)
//   client -> {"id":N,"cmd":NAME,...}                 server -> {"id":N,"status":"accepted"} ...
//                                                               {"id":N,"status":"done"}
//                                                     or        {"id":N,"status":"rejected"|"failed","error":".."}
//   client -> {"cmd":"subscribe","rate_hz":R}         server -> {"type":"telemetry","t":S,...} at R Hz
//   client -> {"cmd":"heartbeat"}                     (no reply) the client's ground-link heartbeat
//   malformed line                                    server -> {"status":"error","error":".."}
//
// NAME is takeoff(alt_m) | goto(lat,lon,alt_m[,speed_mps]) | follow_path(points[,speed_mps]) | hover |
// land([lat,lon]) | return_home([speed_mps]) | set_ptu(pan_deg,tilt_deg) | abort, plus step(seconds)
// when the simulator runs in lockstep. alt_m is the height above home. This file only parses and
// formats lines; checking a command against the vehicle and the geofence is the flight node's job.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kestrel::kernel::server {

// Limits on what one command may ask of the flight loop (docs/SECURITY.md): a command over them is
// rejected here, on the server's I/O thread, with the limit named in the reply.
inline constexpr size_t kMaxLineBytes = 64 * 1024;
inline constexpr size_t kMaxPathPoints = 1000;          ///< follow_path waypoints
inline constexpr double kMaxPathLength_m = 50'000;      ///< follow_path, through its waypoints
inline constexpr double kMaxAltitude_m = 10'000;        ///< alt_m of any command (above home)
inline constexpr double kMaxSpeed_mps = 100;            ///< speed_mps of any command

struct Command {
  int64_t id = 0;
  std::string name;
  std::optional<double> alt_m, lat, lon, speed_mps, pan_deg, tilt_deg, seconds;
  std::vector<std::array<double, 3>> points;  ///< lat, lon, alt_m
};

struct ParsedLine {
  enum class Kind { kAuth, kCommand, kSubscribe, kUnsubscribe, kHeartbeat, kError, kReject };
  Kind kind = Kind::kError;
  std::string token;         ///< kAuth
  Command command;           ///< kCommand
  double rate_hz = 0;        ///< kSubscribe
  std::optional<int64_t> id; ///< kReject (and kCommand)
  std::string error;         ///< kError / kReject
};

/// Never throws; any input gives a kind.
ParsedLine parse_line(std::string_view line);

/// The command as a protocol line again (parse_line(command_line(c)) gives c back); used to relay
/// commands over node links.
std::string command_line(const Command& c);

std::string reply_ok();
std::string reply_status(int64_t id, std::string_view status, std::string_view error = {});
std::string reply_error(std::string_view error);
/// {"ok":false,"error":ERROR}: the answer to a refused authentication (the connection then closes).
std::string reply_not_ok(std::string_view error);

struct Telemetry {
  double t_s = 0, lat_deg = 0, lon_deg = 0, alt_m = 0, vn = 0, ve = 0, vd = 0;
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0, battery_pct = 0;
  double pan_deg = 0, tilt_deg = 0;
  std::string mode;
  bool on_ground = true;
};
/// {"type":"telemetry",...}; fixed precision, so equal inputs give equal text.
std::string telemetry_line(const Telemetry& t);

}  // namespace kestrel::kernel::server
