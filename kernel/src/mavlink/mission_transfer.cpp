// The mission protocol, vehicle side (mission_transfer.hpp).
#include "mavlink/mission_transfer.hpp"

#include "kestrel/kernel/mavlink/modes.hpp"
#include "mavlink/mission_plan.hpp"

namespace kestrel::kernel::mavlink_io {

namespace mp = mavlink_proto;
namespace msg = mavlink::msg;

namespace {
constexpr std::uint16_t kMaxItems = 1000;
constexpr std::uint8_t kMissionNoSpace = 4;
}  // namespace

std::string MissionTransfer::take_notice() {
  std::string n;
  n.swap(notice_);
  return n;
}

void MissionTransfer::ack(std::uint8_t result, std::uint8_t type) {
  msg::MissionAck a;
  a.target_system = peer_sys_, a.target_component = peer_comp_, a.type = result, a.mission_type = type;
  ch_.send(a);
}

void MissionTransfer::request(double now_s) {
  msg::MissionRequestInt r;
  r.target_system = peer_sys_, r.target_component = peer_comp_, r.seq = expected_;
  ch_.send(r);
  requested_s_ = now_s;
}

void MissionTransfer::update(double now_s) {
  if (!uploading_ || now_s - requested_s_ < retry_s_) return;
  if (++retries_ > 5) {
    uploading_ = false;
    notice_ = "mission upload abandoned: item " + std::to_string(expected_) + " never came";
    return ack(mp::kMissionError);
  }
  request(now_s);
}

bool MissionTransfer::handle(const mavlink::Frame& f, double now_s, bool locked) {
  switch (f.msgid) {
    case msg::MissionCount::kId: {
      const auto c = f.as<msg::MissionCount>();
      peer_sys_ = f.sysid, peer_comp_ = f.compid;
      if (c.mission_type != mp::kMissionTypeMission) return ack(mp::kMissionUnsupported, c.mission_type), true;
      if (locked) return notice_ = "mission upload refused: a mission is being flown", ack(mp::kMissionDenied), true;
      if (c.count > kMaxItems) return ack(kMissionNoSpace), true;
      if (c.count == 0) {
        items_.clear(), ++version_, uploading_ = false;
        return ack(mp::kMissionAccepted), true;
      }
      uploading_ = true, count_ = c.count, expected_ = 0, retries_ = 0;
      incoming_.clear();
      request(now_s);
      return true;
    }
    case msg::MissionItemInt::kId: {
      const auto it = f.as<msg::MissionItemInt>();
      if (!uploading_ || f.sysid != peer_sys_) return true;  // not part of an upload: ignored
      if (it.seq != expected_) {
        if (it.seq > expected_) request(now_s);  // one was lost: ask again for the expected one
        return true;
      }
      if (const auto problem = check_item(it)) {
        uploading_ = false;
        notice_ = "mission item " + std::to_string(it.seq) + ": " + problem->message;
        return ack(problem->result), true;
      }
      incoming_.push_back(it);
      retries_ = 0;
      if (++expected_ < count_) return request(now_s), true;
      uploading_ = false;
      items_ = std::move(incoming_);
      ++version_;
      notice_ = "mission: " + std::to_string(items_.size()) + " items received";
      return ack(mp::kMissionAccepted), true;
    }
    case msg::MissionRequestList::kId: {
      const auto r = f.as<msg::MissionRequestList>();
      msg::MissionCount c;
      c.target_system = f.sysid, c.target_component = f.compid, c.mission_type = r.mission_type;
      c.count = r.mission_type == mp::kMissionTypeMission ? static_cast<std::uint16_t>(items_.size()) : 0;
      ch_.send(c);
      return true;
    }
    case msg::MissionRequestInt::kId: {
      const auto r = f.as<msg::MissionRequestInt>();
      peer_sys_ = f.sysid, peer_comp_ = f.compid;
      if (r.mission_type != mp::kMissionTypeMission || r.seq >= items_.size())
        return ack(mp::kMissionInvalidSequence, r.mission_type), true;
      msg::MissionItemInt it = items_[r.seq];
      it.target_system = f.sysid, it.target_component = f.compid, it.current = 0;
      ch_.send(it);
      return true;
    }
    case msg::MissionClearAll::kId: {
      const auto c = f.as<msg::MissionClearAll>();
      peer_sys_ = f.sysid, peer_comp_ = f.compid;
      if (c.mission_type != mp::kMissionTypeMission) return ack(mp::kMissionAccepted, c.mission_type), true;
      if (locked) return ack(mp::kMissionDenied), true;
      items_.clear(), ++version_, uploading_ = false;
      return ack(mp::kMissionAccepted), true;
    }
    case msg::MissionAck::kId:
      return true;  // the end of a download
    default:
      return false;
  }
}

}  // namespace kestrel::kernel::mavlink_io
