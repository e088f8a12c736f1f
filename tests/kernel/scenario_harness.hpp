// Test harness: a flight node with the flight-modes chart flying a simulated UAV (the rigid-body
// airframe under Kestrel's flight stack), stepped in virtual time at 100 Hz, commanded with protocol
// lines exactly as a client would send them.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "kestrel/hcsm/trace.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"

namespace kestrel::kernel::testing {

inline const gis::LatLonAlt kHome{58.3950, 15.5780, 0};

/// The node's configuration and the simulated vehicle it flies (at kHome).
struct ScenarioConfig : FlightNodeConfig {
  sim::VehicleParams vehicle = sim::rmax_params();
};

inline ScenarioConfig scenario_config(const sim::VehicleParams& p = sim::rmax_params()) {
  ScenarioConfig fc;
  fc.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
  fc.vehicle = p;
  fc.geofence = Geofence::circle(1000, 120);
  fc.parameters = {{"rth_speed_mps", 5}, {"ground_lost_rth_s", 10}, {"gps_hold_s", 5}, {"node_lost_land_s", 3}};
  return fc;
}

class Rig {
 public:
  explicit Rig(const ScenarioConfig& fc, bool trace = false)
      : uav_(fc.vehicle, kHome, "uav"), sink_(trace_), node_(fc, uav_.vehicle(), trace ? &sink_ : nullptr) {
    node_.start(t_);
  }
  FlightNode& node() { return node_; }
  sim::SimulatedVehicle& sim() { return uav_.airframe(); }
  double t_s() const { return to_seconds(t_); }
  const std::vector<std::string>& replies() const { return replies_; }
  std::string trace() const { return trace_.str(); }

  /// Sends one protocol line (must parse as a command).
  void send(const std::string& line) {
    auto p = server::parse_line(line);
    ASSERT_EQ(p.kind, server::ParsedLine::Kind::kCommand) << line << ": " << p.error;
    node_.submit(p.command, [this](const std::string& r) { replies_.push_back(r); });
  }
  /// Advances `seconds` of virtual time; `each` is called after every tick.
  void run(double seconds, const std::function<void()>& each = {}) {
    long n = std::lround(seconds * 100);
    for (long i = 0; i < n; ++i) {
      t_ += std::chrono::milliseconds(10);
      node_.tick(t_, 0.01);
      if (each) each();
    }
  }
  /// The last status replied for command `id` (accepted/done/rejected/failed), or "".
  std::string status(int id) const {
    std::string want = "{\"id\":" + std::to_string(id) + ",";
    std::string st;
    for (const auto& r : replies_)
      if (r.rfind(want, 0) == 0) {
        auto p = r.find("\"status\":\"");
        st = r.substr(p + 10, r.find('"', p + 10) - p - 10);
      }
    return st;
  }
  std::string error(int id) const {
    std::string want = "{\"id\":" + std::to_string(id) + ",";
    for (auto it = replies_.rbegin(); it != replies_.rend(); ++it)
      if (it->rfind(want, 0) == 0) {
        auto p = it->find("\"error\":\"");
        if (p != std::string::npos) return it->substr(p + 9);
      }
    return "";
  }
  /// Runs until command `id` reaches a final status or `max_s` passes; returns that status.
  std::string wait(int id, double max_s, const std::function<void()>& each = {}) {
    for (double t = 0; t < max_s; t += 0.1) {
      auto st = status(id);
      if (st == "done" || st == "failed" || st == "rejected") return st;
      run(0.1, each);
    }
    return status(id);
  }
  bool wait_until(const std::function<bool()>& cond, double max_s) {
    for (double t = 0; t < max_s; t += 0.1) {
      if (cond()) return true;
      run(0.1);
    }
    return cond();
  }
  /// Latitude/longitude of a point `n_m` north and `e_m` east of home.
  static std::pair<double, double> ll(double n_m, double e_m) {
    gis::LocalFrame f(kHome);
    auto g = f.to_geodetic(gis::Ned{n_m, e_m, 0});
    return {g.lat_deg, g.lon_deg};
  }
  static std::string goto_line(int id, double n, double e, double alt, double speed) {
    auto [lat, lon] = ll(n, e);
    std::ostringstream os;
    os.precision(12);
    os << "{\"id\":" << id << ",\"cmd\":\"goto\",\"lat\":" << lat << ",\"lon\":" << lon << ",\"alt_m\":" << alt
       << ",\"speed_mps\":" << speed << "}";
    return os.str();
  }

 private:
  sim::SimulatedUav uav_;
  std::ostringstream trace_;
  hcsm::JsonlTraceSink sink_;
  FlightNode node_;
  Time t_{0};
  std::vector<std::string> replies_;
};

}  // namespace kestrel::kernel::testing
