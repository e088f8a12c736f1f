// Private to the station: what it shows of the MQTT fleet bus (docs/FLEET.md, `kestrel station
// --mqtt`). BusPicture is the state without network or clock: fed one fleet::Message at a time (with
// the station's wall time of arrival), it keeps every bus vehicle's position, trail, altitude, mode and
// active chart states, online/offline/lost, bodies confirmed and withdrawn, and the traffic events — all
// bounded (the caps below) and every free-text field clipped — and says which feed events to send.
// Bus is the live part: a fleet::Subscriber whose callbacks (on the subscriber's thread) update the
// picture under a short lock and hand events to Station::publish (the viewers' outboxes: the
// subscriber never waits for a socket), and a feeder thread that sends the vehicles as one coalescable
// "fleet" message at most every StationConfig::publish_interval_s.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "station.hpp"

namespace kestrel::fleet {
struct Message;
class Subscriber;
}  // namespace kestrel::fleet

namespace kestrel::station {

/// The bounds on what the station keeps of the bus (docs/STATION.md, "The fleet bus").
inline constexpr std::size_t kMaxBusVehicles = 256;  ///< beyond, the vehicle heard from longest ago is forgotten
inline constexpr std::size_t kMaxBusTrail = 1000;    ///< points per vehicle; when full, every other one is dropped
inline constexpr std::size_t kMaxBusEvents = 1000;   ///< traffic, body and status events (oldest dropped)
inline constexpr std::size_t kMaxBusBodies = 2000;   ///< bodies (the oldest first seen is dropped)
inline constexpr std::size_t kMaxBusText = 128;      ///< bytes of any free-text field (cut at a UTF-8 boundary)
inline constexpr std::size_t kMaxBusStates = 32;     ///< active chart states shown per vehicle
inline constexpr std::size_t kMaxBusInvolved = 8;    ///< parameters shown per traffic event

/// `s` cut to at most `n` bytes without splitting a UTF-8 sequence ("…" appended when cut).
std::string clip(const std::string& s, std::size_t n = kMaxBusText);

class BusPicture {
 public:
  /// Applies `m` received at `wall_ms`; returns the feed events it makes ({"type":"event","source":"bus",
  /// "kind": "traffic"|"body_confirmed"|"body_withdrawn"|"bus_status", ...}), already kept in the
  /// picture's event list. Throws core::InputError (the topic, what was expected) for data the station
  /// cannot show: nothing of such a message is kept.
  std::vector<nlohmann::json> apply(const fleet::Message& m, double wall_ms);
  /// The feed's "fleet" message: every vehicle (as in vehicles()) with the trail points added since
  /// the previous call (`trail`), and the counters. Clears those deltas.
  nlohmann::json take_feed(double wall_ms);
  /// Every vehicle, newest trail included when `trails`.
  nlohmann::json vehicles(bool trails) const;
  const std::deque<nlohmann::json>& events() const { return events_; }
  nlohmann::json bodies() const;
  /// Counters: vehicles, vehicles_forgotten, events_dropped, bodies_dropped.
  nlohmann::json counters() const;
  bool dirty() const { return dirty_; }
  void touch() { dirty_ = true; }

 private:
  struct Vehicle {
    std::string fleet, vehicle, session;
    std::string status = "unknown";  ///< online, offline, lost, unknown
    nlohmann::json pose = nlohmann::json::object();  ///< lat, lon, alt, yaw, speed, on_ground
    std::string mode, event;
    std::vector<std::string> configuration;
    double t_s = 0, heard_ms = 0;
    std::uint64_t messages = 0, bodies = 0, traffic = 0;
    std::vector<std::array<double, 2>> trail, fresh;
    double spacing_m = 1;  ///< a new trail point at least this far from the last; doubles on each thinning
  };
  Vehicle& vehicle_of(const fleet::Message& m, double wall_ms);
  nlohmann::json entry(const Vehicle& v) const;
  /// A telemetry or state message's pose, checked; throws core::InputError.
  static nlohmann::json pose_of(const nlohmann::json& d, const std::string& topic);
  void position(Vehicle& v, const nlohmann::json& pose);
  nlohmann::json event(Vehicle& v, nlohmann::json e, double wall_ms);

  std::map<std::string, Vehicle> vehicles_;  ///< by "fleet/vehicle"
  std::deque<nlohmann::json> events_;
  std::map<std::string, nlohmann::json> bodies_;  ///< by "fleet/vehicle-id": its latest event
  std::deque<std::string> body_order_;
  std::uint64_t forgotten_ = 0, events_dropped_ = 0, bodies_dropped_ = 0;
  bool dirty_ = false;
};

class Bus {
 public:
  /// Subscribes to cfg.mqtt (fleet cfg.fleet) and starts the feeder; returns at once (the broker may be
  /// down: the subscriber retries). Throws core::InputError for a bad address, std::invalid_argument
  /// for a bad fleet.
  Bus(Station& station, const StationConfig& cfg);
  ~Bus();  ///< stops the subscriber, then the feeder
  /// Adds the bus to /api/state or the snapshot: its vehicles to "uavs" (with trails when `snapshot`),
  /// its events to "events", its bodies to "bodies", and "fleet": broker, fleet, connected, counters.
  void add_to(nlohmann::json& state, bool snapshot) const;

 private:
  void feed();
  Station& station_;
  const StationConfig& cfg_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  BusPicture picture_;
  std::uint64_t malformed_ = 0;
  std::string last_malformed_;
  bool stop_ = false;
  std::thread feeder_;
  std::unique_ptr<fleet::Subscriber> sub_;
};

}  // namespace kestrel::station
