// Fault injection for simulated runs (see faults.hpp).
#include "kestrel/kernel/sim/faults.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "kestrel/kernel/sim/simulated_vehicle.hpp"

namespace kestrel::kernel::sim {

namespace {
/// The whole of `s` as a finite number, or throws.
double number(const std::string& s, const std::string& spec, const char* what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size() || !std::isfinite(v))
    throw std::invalid_argument("fault '" + spec + "': expected " + what + ", got '" + s + "'");
  return v;
}
}  // namespace

Fault parse_fault(const std::string& spec) {
  const char* expected =
      "battery:PCT@T, gps-off@T[-T2] or link-off@T[-T2] (percent and simulated seconds)";
  const auto at = spec.find('@');
  if (at == std::string::npos) throw std::invalid_argument("fault '" + spec + "': expected " + expected);
  const std::string head = spec.substr(0, at), when = spec.substr(at + 1);
  Fault f;
  if (head.rfind("battery:", 0) == 0) {
    f.kind = Fault::Kind::kBatteryPct;
    f.value = number(head.substr(8), spec, "a charge in percent after 'battery:'");
    if (f.value < 0 || f.value > 100) throw std::invalid_argument("fault '" + spec + "': the charge must be in 0..100 %");
    f.at_s = number(when, spec, "a time in seconds after '@'");
  } else if (head == "gps-off" || head == "link-off") {
    f.kind = head == "gps-off" ? Fault::Kind::kGpsOff : Fault::Kind::kLinkOff;
    const auto dash = when.find('-', 1);
    f.at_s = number(when.substr(0, dash), spec, "a start time in seconds after '@'");
    if (dash != std::string::npos) {
      f.until_s = number(when.substr(dash + 1), spec, "an end time in seconds after '-'");
      if (f.until_s <= f.at_s) throw std::invalid_argument("fault '" + spec + "': the end must come after the start");
    }
  } else {
    throw std::invalid_argument("fault '" + spec + "': unknown fault '" + head + "' (expected " + expected + ")");
  }
  if (f.at_s < 0) throw std::invalid_argument("fault '" + spec + "': times are seconds from the start, not negative");
  return f;
}

std::string to_string(const Fault& f) {
  char buf[96];
  if (f.kind == Fault::Kind::kBatteryPct) {
    std::snprintf(buf, sizeof buf, "battery:%g@%g", f.value, f.at_s);
  } else {
    const char* name = f.kind == Fault::Kind::kGpsOff ? "gps-off" : "link-off";
    if (std::isinf(f.until_s)) std::snprintf(buf, sizeof buf, "%s@%g", name, f.at_s);
    else std::snprintf(buf, sizeof buf, "%s@%g-%g", name, f.at_s, f.until_s);
  }
  return buf;
}

bool FaultSchedule::apply(double t_s, SimulatedVehicle& v) {
  bool gps_fault = false, gps_off = false, link_up = true;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    const bool active = t_s >= f.at_s && t_s < f.until_s;
    switch (f.kind) {
      case Fault::Kind::kBatteryPct:
        if (t_s >= f.at_s && !done_[i]) v.body().battery().set_percent(f.value), done_[i] = true;
        break;
      case Fault::Kind::kGpsOff:
        gps_fault = true;
        gps_off = gps_off || active;
        break;
      case Fault::Kind::kLinkOff:
        link_up = link_up && !active;
        break;
    }
  }
  if (gps_fault) v.sensors().set_gps_available(!gps_off);
  return link_up;
}

}  // namespace kestrel::kernel::sim
