// Mode numbers per autopilot (modes.hpp). PX4: main mode in bits 16-23, sub mode in bits 24-31
// (px4_custom_mode.h); ArduPilot Copter: the flight mode number (mode.h).
#include "kestrel/kernel/mavlink/modes.hpp"

#include <array>
#include <utility>

namespace kestrel::kernel::mavlink_proto {

namespace {
constexpr std::uint32_t px4(std::uint32_t main, std::uint32_t sub = 0) { return (main << 16) | (sub << 24); }
struct Row {
  Intent intent;
  std::uint32_t kestrel, px4, ardupilot;
};
constexpr std::array<Row, 6> kModes{{
    {Intent::kHold, 1, px4(4, 3), 5},      // PX4 AUTO.LOITER, Copter LOITER
    {Intent::kMission, 2, px4(4, 4), 3},   // AUTO.MISSION, AUTO
    {Intent::kGuided, 3, px4(6), 4},       // OFFBOARD, GUIDED
    {Intent::kReturn, 4, px4(4, 5), 6},    // AUTO.RTL, RTL
    {Intent::kLand, 5, px4(4, 6), 9},      // AUTO.LAND, LAND
    {Intent::kTakeoff, 6, px4(4, 2), 4},   // AUTO.TAKEOFF, (Copter takes off in GUIDED)
}};
std::uint32_t pick(const Row& r, std::uint8_t autopilot) {
  return autopilot == kAutopilotPx4 ? r.px4 : autopilot == kAutopilotArdupilot ? r.ardupilot : r.kestrel;
}
}  // namespace

std::string_view intent_name(Intent i) {
  switch (i) {
    case Intent::kHold: return "hold";
    case Intent::kMission: return "mission";
    case Intent::kGuided: return "guided";
    case Intent::kReturn: return "return";
    case Intent::kLand: return "land";
    case Intent::kTakeoff: return "takeoff";
  }
  return "?";
}

std::uint32_t custom_mode(Intent i, std::uint8_t autopilot) {
  for (const auto& r : kModes)
    if (r.intent == i) return pick(r, autopilot);
  return 0;
}

std::optional<Intent> intent_of(std::uint32_t mode, std::uint8_t autopilot) {
  for (const auto& r : kModes)
    if (pick(r, autopilot) == mode) return r.intent;
  return std::nullopt;
}

}  // namespace kestrel::kernel::mavlink_proto
