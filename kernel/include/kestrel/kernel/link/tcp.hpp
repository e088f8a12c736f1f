// TCP transports for links between node processes (Boost.Asio, one I/O thread per transport).
// The listening side accepts one peer at a time (a new connection replaces the old one); the
// connecting side retries every `retry_s` while the peer is not there. Buffers are bounded: beyond
// 4 MiB of unsent or unread bytes new data is dropped and the frame decoder resynchronises.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "kestrel/kernel/link/link.hpp"

namespace kestrel::kernel::link {

/// Binds `address:port` (port 0 = ephemeral; see bound_port()).
class TcpListenTransport;
std::unique_ptr<Transport> tcp_listen(const std::string& address, uint16_t port, uint16_t* bound_port = nullptr);
std::unique_ptr<Transport> tcp_connect(const std::string& host, uint16_t port, double retry_s = 0.2);

}  // namespace kestrel::kernel::link
