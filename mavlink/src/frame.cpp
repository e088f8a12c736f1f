// The v2 frame encoder (frame.hpp).
#include "kestrel/mavlink/frame.hpp"

#include <algorithm>

#include "kestrel/mavlink/crc.hpp"

namespace kestrel::mavlink {

std::size_t Encoder::encode_raw(std::uint32_t msgid, std::uint8_t crc_extra, const std::uint8_t* payload,
                                std::size_t len, std::vector<std::uint8_t>& out) {
  len = std::min<std::size_t>(len, 255);
  while (len > 1 && payload[len - 1] == 0) --len;  // v2 payload truncation; one byte always stays
  const std::size_t start = out.size();
  const bool sign = signing_.has_value();
  out.push_back(kStxV2);
  out.push_back(static_cast<std::uint8_t>(len));
  out.push_back(sign ? kIncompatSigned : 0);
  out.push_back(0);
  out.push_back(seq_++);
  out.push_back(sysid_);
  out.push_back(compid_);
  out.push_back(static_cast<std::uint8_t>(msgid & 0xff));
  out.push_back(static_cast<std::uint8_t>((msgid >> 8) & 0xff));
  out.push_back(static_cast<std::uint8_t>((msgid >> 16) & 0xff));
  out.insert(out.end(), payload, payload + len);
  std::uint16_t crc = crc_x25(out.data() + start + 1, out.size() - start - 1);
  crc = crc_accumulate(crc_extra, crc);
  out.push_back(static_cast<std::uint8_t>(crc & 0xff));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
  if (sign) {
    const std::uint64_t ts = std::max(signing_timestamp(unix_time_s_), last_timestamp_ + 1);
    last_timestamp_ = ts;
    out.push_back(signing_->link_id);
    for (int i = 0; i < 6; ++i) out.push_back(static_cast<std::uint8_t>((ts >> (8 * i)) & 0xff));
    const auto sig = frame_signature(signing_->key, out.data() + start, out.size() - start);
    out.insert(out.end(), sig.begin(), sig.end());
  }
  return out.size() - start;
}

}  // namespace kestrel::mavlink
