// MAVLink frames: the decoded header and payload of one packet, and the encoder that writes them.
//
//   v2: 0xFD len incompat compat seq sysid compid msgid(3, LE) payload[len] crc(2) [signature(13)]
//   v1: 0xFE len seq sysid compid msgid(1) payload[len] crc(2)
//
// The CRC (crc.hpp) covers everything after the start byte plus the message's CRC_EXTRA. A v2 sender
// drops the payload's trailing zero bytes (at least one byte stays); the receiver zero-extends.
// Encoder writes v2 only (signed when it has a key); the parser (parser.hpp) reads both.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "kestrel/mavlink/messages.hpp"
#include "kestrel/mavlink/signing.hpp"

namespace kestrel::mavlink {

inline constexpr std::uint8_t kStxV1 = 0xFE, kStxV2 = 0xFD;
inline constexpr std::uint8_t kIncompatSigned = 0x01;
inline constexpr std::size_t kMaxFrameBytes = 10 + 255 + 2 + 13;

struct Signature {
  std::uint8_t link_id = 0;
  std::uint64_t timestamp = 0;  ///< 10 µs units since 2015 (48 bits)
  std::array<std::uint8_t, 6> bytes{};
};

/// One frame as received: header, payload (as sent: possibly truncated) and the signature if signed.
struct Frame {
  int version = 2;
  std::uint8_t seq = 0, sysid = 0, compid = 0, incompat_flags = 0, compat_flags = 0;
  std::uint32_t msgid = 0;
  std::uint8_t len = 0;
  std::array<std::uint8_t, 255> payload{};
  std::optional<Signature> signature;

  /// Decodes the payload as message M (its kId must be msgid: checked by the caller).
  template <class M>
  M as() const {
    M m;
    msg::decode(payload.data(), len, m);
    return m;
  }
};

/// Who signs: the key and the link id put in each signature.
struct SigningConfig {
  SigningKey key{};
  std::uint8_t link_id = 0;
};

class Encoder {
 public:
  Encoder(std::uint8_t sysid, std::uint8_t compid) : sysid_(sysid), compid_(compid) {}
  /// Sign every frame from now on. Timestamps come from set_time(); each frame's is at least one more
  /// than the last, as the specification asks.
  void enable_signing(const SigningConfig& cfg) { signing_ = cfg; }
  /// The caller's clock, Unix seconds (time is injected; signing needs it).
  void set_time(double unix_time_s) { unix_time_s_ = unix_time_s; }

  /// Appends one v2 frame carrying `m` to `out`; returns its size in bytes.
  template <class M>
  std::size_t encode(const M& m, std::vector<std::uint8_t>& out) {
    std::array<std::uint8_t, M::kMaxLength> payload{};
    msg::encode(m, payload.data());
    return encode_raw(M::kId, M::kCrcExtra, payload.data(), M::kMaxLength, out);
  }
  /// The same for a payload already serialised (any message id; `crc_extra` from its definition).
  std::size_t encode_raw(std::uint32_t msgid, std::uint8_t crc_extra, const std::uint8_t* payload, std::size_t len,
                         std::vector<std::uint8_t>& out);
  std::uint8_t sysid() const { return sysid_; }
  std::uint8_t compid() const { return compid_; }

 private:
  std::uint8_t sysid_, compid_, seq_ = 0;
  std::optional<SigningConfig> signing_;
  double unix_time_s_ = 0;
  std::uint64_t last_timestamp_ = 0;
};

}  // namespace kestrel::mavlink
