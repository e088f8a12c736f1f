// The MAVLink vocabulary of Kestrel's vehicle side (`kestrel sim serve --mavlink`) and of its MAVLink
// vehicle backend: the standard enum values used (from common.xml, as numbers) and Kestrel's own
// custom modes (HEARTBEAT.custom_mode with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED; the autopilot field is
// MAV_AUTOPILOT_GENERIC). PX4's and ArduPilot's custom modes for the same intents are here too, for
// the backend talking to a real autopilot (docs/MAVLINK.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace kestrel::kernel::mavlink_proto {

// MAV_MODE_FLAG
inline constexpr std::uint8_t kFlagCustomMode = 1, kFlagGuided = 8, kFlagAuto = 4, kFlagStabilize = 16,
                              kFlagArmed = 128;
// MAV_AUTOPILOT, MAV_TYPE, MAV_STATE, MAV_COMPONENT
inline constexpr std::uint8_t kAutopilotGeneric = 0, kAutopilotArdupilot = 3, kAutopilotInvalid = 8, kAutopilotPx4 = 12;
inline constexpr std::uint8_t kTypeHelicopter = 4, kTypeGcs = 6, kTypeOnboardController = 18;
inline constexpr std::uint8_t kStateStandby = 3, kStateActive = 4, kStateCritical = 5;
inline constexpr std::uint8_t kCompAutopilot = 1, kCompOnboardComputer = 191;
// MAV_CMD
inline constexpr std::uint16_t kCmdNavWaypoint = 16, kCmdNavRtl = 20, kCmdNavLand = 21, kCmdNavTakeoff = 22,
                               kCmdDoSetMode = 176, kCmdDoChangeSpeed = 178, kCmdMissionStart = 300,
                               kCmdArmDisarm = 400;
// MAV_RESULT
inline constexpr std::uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1, kResultDenied = 2,
                              kResultUnsupported = 3, kResultFailed = 4, kResultInProgress = 5;
// MAV_MISSION_RESULT, MAV_MISSION_TYPE, MAV_FRAME
inline constexpr std::uint8_t kMissionAccepted = 0, kMissionError = 1, kMissionUnsupportedFrame = 2,
                              kMissionUnsupported = 3, kMissionInvalidSequence = 13, kMissionDenied = 14;
inline constexpr std::uint8_t kMissionTypeMission = 0;
inline constexpr std::uint8_t kFrameGlobal = 0, kFrameLocalNed = 1, kFrameGlobalRelativeAlt = 3, kFrameGlobalInt = 5,
                              kFrameGlobalRelativeAltInt = 6;
// MAV_LANDED_STATE, MAV_SEVERITY
inline constexpr std::uint8_t kLandedOnGround = 1, kLandedInAir = 2, kLandedTakeoff = 3, kLandedLanding = 4;
inline constexpr std::uint8_t kSeverityCritical = 2, kSeverityWarning = 4, kSeverityNotice = 5, kSeverityInfo = 6;
// POSITION_TARGET_TYPEMASK: bits set = ignored
inline constexpr std::uint16_t kIgnorePosition = 0x7, kIgnoreVelocity = 0x38, kIgnoreAccel = 0x1C0, kIgnoreYaw = 0x400,
                               kIgnoreYawRate = 0x800;

/// What a mode is for, whoever numbers it.
enum class Intent { kHold, kMission, kGuided, kReturn, kLand, kTakeoff };

/// Kestrel's custom modes (`kestrel sim serve --mavlink`).
enum class KestrelMode : std::uint32_t { kHold = 1, kMission = 2, kGuided = 3, kReturn = 4, kLand = 5, kTakeoff = 6 };

std::string_view intent_name(Intent i);
/// custom_mode of an intent for an autopilot (MAV_AUTOPILOT: Kestrel's generic, PX4, ArduPilot Copter).
std::uint32_t custom_mode(Intent i, std::uint8_t autopilot);
/// The intent of a custom mode, when known for that autopilot.
std::optional<Intent> intent_of(std::uint32_t custom_mode, std::uint8_t autopilot);

}  // namespace kestrel::kernel::mavlink_proto
