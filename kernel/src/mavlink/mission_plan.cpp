// Mission items to flight-command legs (mission_plan.hpp).
#include "mavlink/mission_plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "kestrel/kernel/home_frame.hpp"
#include "kestrel/kernel/mavlink/modes.hpp"

namespace kestrel::kernel::mavlink_io {

namespace mp = mavlink_proto;

namespace {
bool global_frame(std::uint8_t f) {
  return f == mp::kFrameGlobal || f == mp::kFrameGlobalRelativeAlt || f == mp::kFrameGlobalInt ||
         f == mp::kFrameGlobalRelativeAltInt;
}
double height_above_home(const mavlink::msg::MissionItemInt& it, const gis::LatLonAlt& home) {
  const bool amsl = it.frame == mp::kFrameGlobal || it.frame == mp::kFrameGlobalInt;
  return amsl ? it.z - home.alt_m : it.z;
}
}  // namespace

std::optional<MissionProblem> check_item(const mavlink::msg::MissionItemInt& it) {
  switch (it.command) {
    case mp::kCmdDoChangeSpeed:
      if (!(it.param2 > 0 && it.param2 <= server::kMaxSpeed_mps))
        return MissionProblem{mp::kMissionError, "DO_CHANGE_SPEED: speed must be in (0, 100] m/s"};
      return std::nullopt;
    case mp::kCmdNavRtl:
      return std::nullopt;
    case mp::kCmdNavWaypoint:
    case mp::kCmdNavTakeoff:
    case mp::kCmdNavLand:
      break;
    default:
      return MissionProblem{mp::kMissionUnsupported, "item command " + std::to_string(it.command) + " not supported"};
  }
  if (!global_frame(it.frame)) return MissionProblem{mp::kMissionUnsupportedFrame, "frame must be a global frame"};
  const bool no_position = it.command == mp::kCmdNavLand && it.x == 0 && it.y == 0;
  if (!no_position && (std::abs(it.x) > 900000000 || std::abs(it.y) > 1800000000))
    return MissionProblem{mp::kMissionError, "latitude/longitude out of range"};
  if (!(std::abs(it.z) <= server::kMaxAltitude_m)) return MissionProblem{mp::kMissionError, "altitude out of range"};
  return std::nullopt;
}

std::vector<MissionLeg> plan_legs(const std::vector<mavlink::msg::MissionItemInt>& items, const gis::LatLonAlt& home,
                                  bool on_ground) {
  const HomeFrame frame(home);
  std::vector<MissionLeg> legs;
  std::optional<double> speed;
  MissionLeg* path = nullptr;  // the follow_path leg being extended
  for (const auto& it : items) {
    const double lat = it.x * 1e-7, lon = it.y * 1e-7, h = height_above_home(it, home);
    if (it.command == mp::kCmdNavWaypoint) {
      if (!path) {
        legs.push_back({});
        path = &legs.back();
        path->command.name = "follow_path";
        path->command.speed_mps = speed;
      }
      path->command.points.push_back({lat, lon, h});
      path->points_ned_m.push_back(frame.to_ned(lat, lon, h));
      path->seqs.push_back(it.seq);
      continue;
    }
    path = nullptr;
    if (it.command == mp::kCmdDoChangeSpeed) {
      speed = it.param2;
      continue;
    }
    MissionLeg leg;
    leg.seqs.push_back(it.seq);
    if (it.command == mp::kCmdNavTakeoff) {
      leg.command.name = "takeoff";
      leg.command.alt_m = h;
    } else if (it.command == mp::kCmdNavLand) {
      leg.command.name = "land";
      if (it.x != 0 || it.y != 0) leg.command.lat = lat, leg.command.lon = lon;
    } else {
      leg.command.name = "return_home";
      leg.command.speed_mps = speed;
    }
    legs.push_back(std::move(leg));
  }
  if (on_ground && !legs.empty() && legs.front().command.name != "takeoff") {
    MissionLeg takeoff;
    takeoff.command.name = "takeoff";
    double h = 5;
    if (!legs.front().command.points.empty()) h = std::max(h, legs.front().command.points.front()[2]);
    takeoff.command.alt_m = h;
    legs.insert(legs.begin(), std::move(takeoff));
  }
  return legs;
}

}  // namespace kestrel::kernel::mavlink_io
