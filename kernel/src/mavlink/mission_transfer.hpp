// The MAVLink mission protocol, vehicle side: upload (MISSION_COUNT, then MISSION_REQUEST_INT /
// MISSION_ITEM_INT item by item, MISSION_ACK), download (MISSION_REQUEST_LIST, MISSION_COUNT,
// MISSION_REQUEST_INT / MISSION_ITEM_INT), MISSION_CLEAR_ALL. Items are checked as they arrive
// (mission_plan.hpp); an unsupported one ends the upload with its MISSION_ACK result and the mission
// held before stays. A request unanswered for `retry_s` (the caller's real time) is sent again, up to
// 5 times. Only mission_type MISSION: fences and rally points are answered with an empty list
// (download) or MAV_MISSION_UNSUPPORTED (upload). Internal to the kernel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kestrel/mavlink/frame.hpp"
#include "mavlink/channel.hpp"

namespace kestrel::kernel::mavlink_io {

class MissionTransfer {
 public:
  explicit MissionTransfer(Channel& channel, double retry_s = 1.5) : ch_(channel), retry_s_(retry_s) {}
  /// Handles a mission-protocol frame (false when the frame is not one). `locked`: a mission is
  /// being flown, so uploads and clears are refused (MAV_MISSION_DENIED).
  bool handle(const mavlink::Frame& f, double now_s, bool locked);
  /// Re-sends an unanswered item request; call every tick.
  void update(double now_s);
  const std::vector<mavlink::msg::MissionItemInt>& items() const { return items_; }
  /// Counts a new mission each time one is accepted (upload or clear).
  std::uint64_t version() const { return version_; }
  /// The last event worth a STATUSTEXT ("mission: 5 items received"), taken once.
  std::string take_notice();

 private:
  void request(double now_s);
  void ack(std::uint8_t result, std::uint8_t type = 0);

  Channel& ch_;
  double retry_s_;
  std::vector<mavlink::msg::MissionItemInt> items_, incoming_;
  bool uploading_ = false;
  std::uint16_t expected_ = 0, count_ = 0;
  std::uint8_t peer_sys_ = 0, peer_comp_ = 0;
  double requested_s_ = 0;
  int retries_ = 0;
  std::uint64_t version_ = 0;
  std::string notice_;
};

}  // namespace kestrel::kernel::mavlink_io
