// One simulated vehicle served over the flight command protocol: the flight node (rigid body, EKF,
// flight-mode chart, failsafes) on a 100 Hz loop of the periodic executive, and the command server
// (Boost.Asio thread) feeding it. Time runs as a multiple of real time (`speed`), or in lockstep,
// where it advances only when a client sends {"id":N,"cmd":"step","seconds":S} — then runs are
// deterministic. This is what `kestrel sim serve` runs; tests drive it in-process the same way.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

namespace kestrel::hcsm {
class TraceSink;
}

namespace kestrel::kernel {

class FlightNode;

struct SimServerOptions {
  std::string address = "127.0.0.1";
  uint16_t port = 0;
  std::string token;
  double speed = 1.0;          ///< multiple of real time (ignored in lockstep)
  bool lockstep = false;
  double control_rate_hz = 100;
  sim::VehicleParams vehicle = sim::rmax_params();
  gis::LatLonAlt home{58.3950, 15.5780, 0};  ///< Linköping: the UASTechLab's home
  std::optional<Geofence> geofence;          ///< default: 1 km circle, 120 m ceiling
  std::filesystem::path chart;               ///< flight_modes.scxml
  double ground_lost_rth_s = 20, gps_hold_s = 10, node_lost_land_s = 5, rth_speed_mps = 5;
  bool ground_link_failsafe = true;
  /// A client that has sent {"cmd":"heartbeat"} keeps the ground link up only while heartbeats keep
  /// coming: silent for this long (real time; virtual time in lockstep) counts as the link lost.
  double ground_heartbeat_timeout_s = 3;
  /// Real time: run the 100 Hz control loop under SCHED_FIFO (needs root or CAP_SYS_NICE; ignored
  /// without). On a 2-core machine with the other core busy this is what keeps p99 jitter < 1 ms.
  bool realtime_priority = false;
  /// Execution-monitoring rules on the flight node (flight_node.hpp): violations are the chart events
  /// monitor.<rule> and go to the trace.
  std::vector<MonitorRule> monitors;
  /// MAVLink v2 on UDP `address:mavlink_port` as system 1 (docs/MAVLINK.md; 0: any free port); none
  /// without. A ground station's HEARTBEATs keep the ground link up as a JSON client does.
  std::optional<uint16_t> mavlink_port;
  /// With a pass phrase: MAVLink frames are signed (key: its SHA-256) and unsigned ones refused.
  std::optional<std::string> mavlink_passphrase;
};

class SimServer {
 public:
  /// Loads the chart, binds the server; throws on a bad chart (hcsm::LoadError) or a busy port.
  SimServer(SimServerOptions options, hcsm::TraceSink* trace = nullptr);
  ~SimServer();
  uint16_t port() const;
  /// The MAVLink UDP port (0 without MAVLink).
  uint16_t mavlink_port() const;
  /// Serves until `stop` is set (from another thread or a signal handler).
  void run(const std::atomic<bool>& stop);
  /// The execution-monitoring violations so far (first 10,000) and their count.
  const std::vector<MonitorViolation>& violations() const;
  std::uint64_t violation_count() const;
  /// Called after every control period with the virtual time (for logging; may be empty).
  void on_tick(std::function<void(Time, const FlightNode&)> fn);
  const JitterStats& loop_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel
