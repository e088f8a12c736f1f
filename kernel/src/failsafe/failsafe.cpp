// Failsafe monitor (see failsafe.hpp).
#include "kestrel/kernel/failsafe/failsafe.hpp"

namespace kestrel::kernel {

void FailsafeMonitor::raise(double t, const char* e, std::vector<std::string>& out) {
  out.emplace_back(e);
  history_.emplace_back(t, e);
}

void FailsafeMonitor::update(const FailsafeInputs& in, std::vector<std::string>& out) {
  const double t = in.t_s;
  if (c_.battery && in.battery_pct) {
    if (!low_ && *in.battery_pct < in.battery_low_pct) low_ = true, raise(t, "battery.low", out);
    if (!critical_ && *in.battery_pct < in.battery_critical_pct) critical_ = true, raise(t, "battery.critical", out);
  }
  if (c_.gps && in.gps_age_s) {
    bool ok = *in.gps_age_s <= c_.gps_timeout_s;
    if (gps_ok_ && !ok) raise(t, "gps.lost", out);
    if (!gps_ok_ && ok) raise(t, "gps.restored", out);
    gps_ok_ = ok;
  }
  if (c_.geofence && fence_ && fence_->enabled()) {
    bool inside = fence_->contains(in.pos_ned_m);
    if (inside_ && !inside && in.airborne) raise(t, "geofence.breach", out);
    inside_ = inside || !in.airborne ? inside : false;
    if (inside && in.airborne) last_inside_ = in.pos_ned_m;
  }
  if (c_.ground_link) {
    if (in.ground_link_up) {
      ground_down_since_.reset();
      if (ground_lost_) ground_lost_ = false, raise(t, "link.ground_restored", out);
    } else {
      if (!ground_down_since_) ground_down_since_ = t;
      if (!ground_lost_ && in.airborne && t - *ground_down_since_ >= c_.ground_grace_s)
        ground_lost_ = true, raise(t, "link.ground_lost", out);
    }
  }
  if (c_.node_link) {
    if (node_up_ && !in.node_link_up) raise(t, "link.node_lost", out);
    if (!node_up_ && in.node_link_up) raise(t, "link.node_restored", out);
    node_up_ = in.node_link_up;
  }
}

}  // namespace kestrel::kernel
