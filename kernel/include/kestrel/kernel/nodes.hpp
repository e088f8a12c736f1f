// The control kernel's nodes, as in the thesis' distributed kernel (PFC, IPC, DRC): the flight node
// (vehicle, EKF, flight-mode chart, failsafes, 100 Hz), the deliberative node (the flight command
// server for task procedures and its own chart, 10 Hz) and the vision node (pan-tilt unit pointing,
// and with a scene configured the vision services: synthetic thermal frames, body detection,
// geolocation, the saliency map; its own chart, 25 Hz; vision_node.hpp). They talk over links (link/link.hpp): commands
// and replies as events, telemetry as typed signal samples. Each side's chart gets link.<peer>_up /
// link.<peer>_lost events; the flight node's failsafe hovers and lands when its deliberative link is
// lost. The nodes run as threads of one process (in-memory links) or as separate processes (TCP on
// loopback), as a kernel config file says (examples/kernel/*.json):
//
//   {"vehicle": "../vehicles/rmax.json", "home": [58.395, 15.578], "speed": 1,
//    "heartbeat_s": 0.1, "processes": true,
//    "server": {"port": 0, "token": "secret"},
//    "vision": true}           (or "vision": {"scene": "scene.json", ...}: vision_node.hpp)
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/link/link.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

namespace kestrel::kernel {

struct VisionServicesConfig;  // vision_node.hpp

struct KernelConfig {
  std::filesystem::path source;  ///< the config file (relative paths resolve against its folder)
  sim::VehicleParams vehicle = sim::rmax_params();
  gis::LatLonAlt home{58.3950, 15.5780, 0};
  double speed = 1.0;
  double heartbeat_s = 0.1;
  bool processes = true;   ///< separate processes (TCP or UDP links) or threads (in-memory links)
  bool udp = false;        ///< links between processes over UDP instead of TCP ("transport":"udp")
  bool vision = true;
  /// The vision services of the vision node ("vision": {...}); null: the node only points the PTU.
  std::shared_ptr<const VisionServicesConfig> vision_services;
  uint16_t server_port = 0;
  std::string token = "kestrel";
  std::filesystem::path chart_dir;  ///< where flight_modes.scxml and the node charts live
  double node_lost_land_s = 5, ground_lost_rth_s = 20, gps_hold_s = 10, rth_speed_mps = 5;
  double ground_heartbeat_timeout_s = 3;  ///< see SimServerOptions::ground_heartbeat_timeout_s
  bool realtime_priority = false;         ///< the flight node's loop under SCHED_FIFO (see SimServerOptions)
};

/// Reads a kernel config; throws sim::ConfigError "file:line: message".
KernelConfig load_kernel_config(const std::filesystem::path& file, const std::filesystem::path& chart_dir);

/// Writes one JSON line per notable thing (status, link changes) for the operator; thread-safe.
using NodeLog = std::function<void(const std::string& json_line)>;

/// Runs one node until `stop`. `links` are already made: the flight node gets "deliberative" and
/// (optionally) "vision"; the others get "flight".
void run_flight_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_deliberative,
                     std::unique_ptr<link::Transport> to_vision, const std::atomic<bool>& stop, const NodeLog& log);
void run_deliberative_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_flight,
                           const std::atomic<bool>& stop, const NodeLog& log);
/// The vision node (kernel/src/vision_node.cpp).
void run_vision_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_flight,
                     const std::atomic<bool>& stop, const NodeLog& log);

}  // namespace kestrel::kernel
