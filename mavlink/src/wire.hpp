// Little-endian field access for the generated message code (internal to the module).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace kestrel::mavlink::wire {

template <class T>
void put(std::uint8_t* out, T v) {
  static_assert(std::endian::native == std::endian::little, "MAVLink codec assumes a little-endian host");
  std::memcpy(out, &v, sizeof v);
}

template <class T>
T get(const std::uint8_t* in) {
  T v;
  std::memcpy(&v, in, sizeof v);
  return v;
}

/// The payload copied into a buffer of N bytes, zero after `len` (MAVLink v2 truncates trailing zeros).
template <std::size_t N>
std::array<std::uint8_t, N> zero_extend(const std::uint8_t* payload, std::size_t len) {
  std::array<std::uint8_t, N> a{};
  std::memcpy(a.data(), payload, len < N ? len : N);
  return a;
}

}  // namespace kestrel::mavlink::wire
