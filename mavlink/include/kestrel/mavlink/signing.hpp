// MAVLink v2 message signing: a 13-byte trailer (link id, 48-bit timestamp in 10 µs units since
// 2015-01-01 UTC, and the first 6 bytes of SHA-256(secret key ‖ header ‖ payload ‖ CRC ‖ link id ‖
// timestamp)). The key is 32 bytes; ground stations (Mission Planner, node-mavlink) derive it as the
// SHA-256 of a pass phrase, which `key_from_passphrase` does. SHA-256 is OpenSSL's libcrypto.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace kestrel::mavlink {

using SigningKey = std::array<std::uint8_t, 32>;

/// SHA-256 of the pass phrase (the convention of Mission Planner and node-mavlink).
SigningKey key_from_passphrase(std::string_view passphrase);

/// SHA-256 of `len` bytes.
std::array<std::uint8_t, 32> sha256(const std::uint8_t* data, std::size_t len);

/// The 6-byte signature of a frame: `frame` holds the frame from the start byte through the CRC and
/// the link id and timestamp (frame_len - 6 bytes are hashed: everything but the signature itself).
std::array<std::uint8_t, 6> frame_signature(const SigningKey& key, const std::uint8_t* frame, std::size_t signed_len);

/// 10 µs units since 2015-01-01 00:00:00 UTC, from Unix time in seconds (the caller's clock).
std::uint64_t signing_timestamp(double unix_time_s);

}  // namespace kestrel::mavlink
