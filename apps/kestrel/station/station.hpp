// The ground station's core (kestrel station), without sockets: the live state of the flight (each
// UAV's position, trail, footprint, chart state, battery, failsafes, violations; coverage; bodies;
// events), the viewers and their bounded outboxes, the requests (plan, fly) and the flight itself: the
// default two-UAV search-and-rescue mission (tasks::run_sar_mission) on the operator's area, flown in
// lockstep on a worker thread. The flight thread only formats a message and pushes it into each
// viewer's outbox (outbox.hpp): it never waits for a socket. Clocks are injected (StationConfig).
// With StationConfig::mqtt it also subscribes to the fleet bus and shows its vehicles (bus.hpp).
// The HTTP/WebSocket front (server.hpp) calls in here; docs/STATION.md has the messages.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "kestrel/core/input_error.hpp"
#include "outbox.hpp"

namespace kestrel::station {

struct StationConfig {
  std::filesystem::path chart;      ///< the mission chart (push_button_mission.scxml)
  std::filesystem::path model_dir;  ///< the learned detector's models (unused by the default thesis detector)
  std::filesystem::path web_dir;    ///< index.html, station.js, station.css
  std::filesystem::path leaflet_dir = "/usr/share/javascript/leaflet";  ///< Debian's libjs-leaflet
  std::string token;                ///< needed by anything that commands
  std::optional<std::filesystem::path> run_dir;  ///< a finished run folder to replay
  std::optional<std::filesystem::path> roads;    ///< GeoJSON drawn as the base map (else a grid)
  double speed = 10;                ///< simulated seconds per wall second; 0: as fast as the machine goes
  double step_period_s = 0.1;       ///< simulated seconds between steps (trail points, footprints)
  /// Wall seconds between telemetry messages at most (0: one per step). The steps in between are not
  /// lost: a message carries every trail point and a footprint per simulated second since the last one.
  double publish_interval_s = 0.05;
  std::size_t max_telemetry_queued = 4, max_queued = 4096;  ///< per viewer (outbox.hpp)
  std::function<double()> wall_ms;  ///< Unix time in ms (stamps: the page measures latency against it)
  std::function<double()> steady_s; ///< a monotonic clock in seconds (pacing at `speed`)
  std::function<void(double)> sleep_s;  ///< sleeps that long (pacing)
  /// The MQTT fleet bus (docs/FLEET.md) as a second source: HOST:PORT of the broker (empty: none),
  /// the fleet ("+": every fleet) and an optional client id (a persistent session). bus.hpp.
  std::string mqtt, fleet = "+", mqtt_client_id;
  /// Optional: the calling thread's CPU time in seconds (what a flight's own thread used: the benchmark).
  std::function<double()> thread_cpu_s;
};

/// A viewer's end of the station: its outbox, and a way to wake its socket (called from any thread;
/// must not block).
class Viewer {
 public:
  explicit Viewer(std::size_t max_telemetry, std::size_t max_total) : outbox(max_telemetry, max_total) {}
  virtual ~Viewer() = default;
  virtual void wake() = 0;
  /// Called when the outbox overflowed (a viewer too slow to keep): close it.
  virtual void overflow() = 0;
  Outbox outbox;
};

/// A request refused because a mission already flies (HTTP 409).
struct BusyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Bus;

class Station {
 public:
  explicit Station(StationConfig config);
  ~Station();  ///< stops a flight in progress and joins it
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;

  const StationConfig& config() const { return cfg_; }
  bool authorised(const std::string& token) const;

  void attach(const std::shared_ptr<Viewer>& v);
  void detach(const std::shared_ptr<Viewer>& v);
  std::size_t viewers() const;
  /// Forgets every viewer (the server's shutdown).
  void detach_all();

  /// GET /api/state: {"uavs": [...], "events": [...], "running", "coverage", "bodies", "t", "fleet"}:
  /// the flight's UAVs and events first, then the fleet bus's (source "bus"); "fleet" null without it.
  std::string state_json() const;
  /// The first message a new viewer gets: {"type":"snapshot", ...} with the plan and the trails.
  std::string snapshot_message() const;
  /// POST /api/plan: the area (request JSON, see docs/STATION.md) split among the UAVs and each one's
  /// path. Throws core::InputError on a bad request.
  std::string plan_json(const std::string& request) const;
  /// POST /api/mission: plans and starts the flight on the worker thread; returns {"run": N, ...}.
  /// Throws core::InputError (bad request) or BusyError (a flight is in progress).
  std::string start_mission(const std::string& request);
  /// GET /api/replay: the run folder (--run) as one JSON document; empty without --run.
  const std::string& replay_json() const { return replay_; }
  /// GET /api/roads: the base map's GeoJSON; empty without --roads.
  const std::string& roads_json() const { return roads_; }

  bool running() const { return running_.load(); }
  /// Waits for the flight in progress (if any) to end.
  void wait();
  /// Runs started so far, messages published, telemetry dropped for slow viewers (over all viewers).
  int runs() const { return runs_.load(); }
  std::size_t published() const { return published_.load(); }
  /// CPU seconds the last finished flight's thread used (0 without StationConfig::thread_cpu_s).
  double last_flight_cpu_s() const { return flight_cpu_s_.load(); }

  /// Sends `m` to every viewer (any thread; never blocks on a socket). With a fan-out waker set (the
  /// server's), it only queues `m` and wakes the I/O thread, whatever the number of viewers.
  void publish(const Text& m, bool telemetry);
  /// The server's hook: called from a publishing thread when messages wait; it must arrange, without
  /// blocking, for fan_out() to run soon on its own thread. Null: publish() fans out itself.
  void set_fan_out_waker(std::function<void()> wake);
  /// Moves the waiting messages into every viewer's outbox (the server's I/O thread).
  void fan_out();

 private:
  struct Live;
  /// /api/state (and, with `snapshot`, the snapshot message) as JSON.
  nlohmann::json state(bool snapshot) const;
  void fly(int run, std::shared_ptr<const void> config);
  StationConfig cfg_;
  std::string replay_, roads_;
  mutable std::mutex viewers_m_;
  std::set<std::shared_ptr<Viewer>> viewers_;
  struct Pending {
    Text text;
    bool telemetry;
  };
  std::mutex pending_m_;
  std::vector<Pending> pending_;         ///< published, not yet in the outboxes (at most kMaxPending)
  std::function<void()> waker_;
  std::atomic<bool> fan_pending_{false};
  mutable std::mutex live_m_;
  std::unique_ptr<Live> live_;
  std::atomic<bool> running_{false}, stop_{false};
  std::atomic<int> runs_{0};
  std::atomic<std::size_t> published_{0};
  std::atomic<double> flight_cpu_s_{0};
  std::thread flight_;
  std::unique_ptr<Bus> bus_;  ///< the fleet bus subscriber (StationConfig::mqtt), or null
};

}  // namespace kestrel::station
