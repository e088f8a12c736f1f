// The polled UDP socket (udp_socket.hpp) on Boost.Asio.
#include "mavlink/udp_socket.hpp"

#include <array>
#include <stdexcept>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp needs std::exchange
#include <boost/asio.hpp>

namespace kestrel::kernel::mavlink_io {

namespace asio = boost::asio;
using udp = asio::ip::udp;

struct UdpSocket::Impl {
  asio::io_context io;
  udp::socket socket{io};
  std::array<std::uint8_t, 65536> buf{};
};

UdpSocket::UdpSocket(const std::string& address, std::uint16_t port) : impl_(std::make_unique<Impl>()) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error("MAVLink: bad address '" + address + "': " + ec.message());
  const udp::endpoint local(addr, port);
  impl_->socket.open(local.protocol(), ec);
  if (!ec) impl_->socket.bind(local, ec);
  if (!ec) impl_->socket.non_blocking(true, ec);
  if (ec) throw std::runtime_error("MAVLink: cannot bind UDP " + address + ":" + std::to_string(port) + ": " + ec.message());
}

UdpSocket::~UdpSocket() = default;

std::uint16_t UdpSocket::port() const { return impl_->socket.local_endpoint().port(); }

void UdpSocket::poll(const std::function<void(const std::uint8_t*, std::size_t, const Endpoint&)>& fn,
                     std::size_t max_datagrams) {
  for (std::size_t i = 0; i < max_datagrams; ++i) {
    udp::endpoint from;
    boost::system::error_code ec;
    const std::size_t n = impl_->socket.receive_from(asio::buffer(impl_->buf), from, 0, ec);
    if (ec == asio::error::would_block || ec == asio::error::try_again) return;
    if (ec) continue;  // e.g. ICMP port unreachable from an earlier send: not data
    fn(impl_->buf.data(), n, Endpoint{from.address().to_string(), from.port()});
  }
}

bool UdpSocket::send_to(const std::uint8_t* data, std::size_t len, const Endpoint& to) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address(to.address, ec);
  if (ec) return false;
  impl_->socket.send_to(asio::buffer(data, len), udp::endpoint(addr, to.port), 0, ec);
  return !ec;
}

}  // namespace kestrel::kernel::mavlink_io
