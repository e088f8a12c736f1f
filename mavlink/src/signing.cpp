// MAVLink v2 signing on OpenSSL's SHA-256 (see signing.hpp).
#include "kestrel/mavlink/signing.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <stdexcept>

namespace kestrel::mavlink {

std::array<std::uint8_t, 32> sha256(const std::uint8_t* data, std::size_t len) {
  std::array<std::uint8_t, 32> out{};
  unsigned int n = 0;
  if (EVP_Digest(data, len, out.data(), &n, EVP_sha256(), nullptr) != 1 || n != out.size())
    throw std::runtime_error("mavlink: SHA-256 failed in libcrypto");
  return out;
}

SigningKey key_from_passphrase(std::string_view passphrase) {
  return sha256(reinterpret_cast<const std::uint8_t*>(passphrase.data()), passphrase.size());
}

std::array<std::uint8_t, 6> frame_signature(const SigningKey& key, const std::uint8_t* frame, std::size_t signed_len) {
  // key ‖ frame: at most 32 + 10 + 255 + 2 + 7 bytes.
  std::array<std::uint8_t, 32 + 280> buf{};
  const std::size_t n = std::min(signed_len, buf.size() - key.size());
  std::copy(key.begin(), key.end(), buf.begin());
  std::copy(frame, frame + n, buf.begin() + key.size());
  const auto h = sha256(buf.data(), key.size() + n);
  std::array<std::uint8_t, 6> sig{};
  std::copy(h.begin(), h.begin() + 6, sig.begin());
  return sig;
}

std::uint64_t signing_timestamp(double unix_time_s) {
  constexpr double kEpoch2015_s = 1420070400.0;
  const double t = (unix_time_s - kEpoch2015_s) * 1e5;
  return t <= 0 ? 0 : static_cast<std::uint64_t>(t);
}

}  // namespace kestrel::mavlink
