// --vehicle for kestrel mission run (mission_vehicle.hpp).
#include "mission_vehicle.hpp"

#include <cstdio>
#include <stdexcept>

#include "cli.hpp"
#include "kestrel/kernel/exec/executive.hpp"

namespace kestrel::cli {

MissionVehicle mission_vehicle(const std::string& spec, double sim_speed, tasks::MissionConfig& cfg) {
  MissionVehicle v;
  if (spec == "sim") return v;
  const std::string prefix = "mavlink:udp:";
  const auto colon = spec.rfind(':');
  if (spec.rfind(prefix, 0) != 0 || colon <= prefix.size())
    throw UsageError("--vehicle expects sim or mavlink:udp:HOST:PORT, got '" + spec + "'");
  kernel::MavlinkVehicleOptions o;
  o.host = spec.substr(prefix.size(), colon - prefix.size());
  const std::string port = spec.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end || p < 1 || p > 65535) throw UsageError("--vehicle: bad UDP port '" + port + "'");
  o.port = static_cast<std::uint16_t>(p);
  o.max_speed_mps = cfg.vehicle.airframe.max_horiz_speed_mps;
  try {
    v.mavlink = std::make_unique<kernel::MavlinkVehicle>(o);
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string("--vehicle: ") + e.what());
  }
  kernel::SteadyClock wall;
  if (!v.mavlink->connect(wall, 10.0))
    throw std::runtime_error("no MAVLink autopilot (HEARTBEAT and position) on " + o.host + ":" + port + " within 10 s");
  cfg.home = v.mavlink->home();
  cfg.home->alt_m = 0;
  cfg.flown_vehicle = v.mavlink.get();
  std::fprintf(stderr, "kestrel mission: flying the MAVLink autopilot at %s:%s, home %.7f,%.7f\n", o.host.c_str(),
               port.c_str(), cfg.home->lat_deg, cfg.home->lon_deg);
  v.clock = std::make_unique<kernel::ScaledClock>(sim_speed);
  return v;
}

}  // namespace kestrel::cli
