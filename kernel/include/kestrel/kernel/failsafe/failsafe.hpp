// Failsafe monitor: watches battery, GPS, geofence and links once per control period and turns
// threshold crossings into chart events (edge-triggered: one event per crossing). What the vehicle
// does about them is the chart's business (kernel/charts/flight_modes.scxml): battery.low -> return
// home and land, battery.critical -> land here, gps.lost -> hover on inertial data then land,
// geofence.breach -> return home, link.ground_lost -> hover then return home after a timeout,
// link.node_lost -> hover then land.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kestrel/kernel/failsafe/geofence.hpp"

namespace kestrel::kernel {

struct FailsafeConfig {
  bool battery = true;
  bool gps = true;
  bool geofence = true;
  bool ground_link = false;       ///< on for the command server: losing every client is a lost link
  bool node_link = false;         ///< on when the node has a link to a peer node
  double gps_timeout_s = 1.0;     ///< no accepted fix for this long = GPS lost
  double ground_grace_s = 2.0;    ///< no authenticated client for this long = ground link lost
};

struct FailsafeInputs {
  double t_s = 0;
  std::optional<double> battery_pct;  ///< absent without a battery model
  double battery_low_pct = 25, battery_critical_pct = 10;
  std::optional<double> gps_age_s;    ///< absent without GPS (point mass)
  Eigen::Vector3d pos_ned_m = Eigen::Vector3d::Zero();
  bool airborne = false;
  bool ground_link_up = false;
  bool node_link_up = true;
};

class FailsafeMonitor {
 public:
  FailsafeMonitor(FailsafeConfig c, const Geofence* fence) : c_(c), fence_(fence) {}
  /// Appends the events of this period to `events`.
  void update(const FailsafeInputs& in, std::vector<std::string>& events);
  bool gps_ok() const { return gps_ok_; }
  bool fence_inside() const { return inside_; }
  /// Where the vehicle last was inside the fence while airborne (home before): where a breach goes back to.
  const Eigen::Vector3d& last_inside_ned_m() const { return last_inside_; }
  bool ground_lost() const { return ground_lost_; }
  /// Every event raised so far, with its time (for reports and tests).
  const std::vector<std::pair<double, std::string>>& history() const { return history_; }
  const FailsafeConfig& config() const { return c_; }

 private:
  void raise(double t, const char* e, std::vector<std::string>& out);
  FailsafeConfig c_;
  const Geofence* fence_;
  bool low_ = false, critical_ = false, gps_ok_ = true, inside_ = true, ground_lost_ = false, node_up_ = true;
  std::optional<double> ground_down_since_;
  Eigen::Vector3d last_inside_ = Eigen::Vector3d::Zero();
  std::vector<std::pair<double, std::string>> history_;
};

}  // namespace kestrel::kernel
