// The MAVLink checksum: CRC-16/MCRF4XX ("X.25" in the MAVLink sources), seeded 0xFFFF, over the frame
// from the length byte to the end of the payload and then the message's CRC_EXTRA byte.
#pragma once

#include <cstddef>
#include <cstdint>

namespace kestrel::mavlink {

inline std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = byte ^ static_cast<std::uint8_t>(crc & 0xff);
  tmp ^= static_cast<std::uint8_t>(tmp << 4);
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

inline std::uint16_t crc_x25(const std::uint8_t* data, std::size_t len, std::uint16_t crc = 0xffff) {
  for (std::size_t i = 0; i < len; ++i) crc = crc_accumulate(data[i], crc);
  return crc;
}

}  // namespace kestrel::mavlink
