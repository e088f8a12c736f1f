// A UDP socket for MAVLink, polled from the control loop (no I/O thread): datagrams keep their
// boundaries (the parser counts a frame cut by a datagram's end as truncated), sends never block.
// Internal to the kernel; Boost.Asio stays in the .cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace kestrel::kernel::mavlink_io {

/// An IPv4 address and port, as text and number ("127.0.0.1", 14550).
struct Endpoint {
  std::string address;
  std::uint16_t port = 0;
  bool operator==(const Endpoint&) const = default;
};

class UdpSocket {
 public:
  /// Binds address:port (0: an ephemeral port). Throws std::runtime_error when it cannot.
  UdpSocket(const std::string& address, std::uint16_t port);
  ~UdpSocket();
  std::uint16_t port() const;
  /// Every datagram waiting (at most `max_datagrams`), handed to `fn(data, len, from)`.
  void poll(const std::function<void(const std::uint8_t*, std::size_t, const Endpoint&)>& fn,
            std::size_t max_datagrams = 256);
  /// Sends one datagram; false when the system refused it (the datagram is then lost, as on a radio).
  bool send_to(const std::uint8_t* data, std::size_t len, const Endpoint& to);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel::mavlink_io
