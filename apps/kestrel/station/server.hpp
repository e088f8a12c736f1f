// The station's HTTP and WebSocket front (Boost.Beast, confined to server.cpp): the page and its
// files (Leaflet from Debian's libjs-leaflet), the JSON API and the live feed at /ws, on one I/O
// thread. Bound to 127.0.0.1 unless told otherwise. See docs/STATION.md for the routes.
#pragma once

#include <memory>
#include <string>

#include "station.hpp"

namespace kestrel::station {

/// Largest request body accepted (413 past it) and request header (431 past it).
inline constexpr std::size_t kMaxBody = 1 << 20, kMaxHeader = 16 << 10;

class Server {
 public:
  /// Binds and listens (port 0: any free port); throws std::runtime_error when it cannot, or
  /// core::InputError when the page's files are missing.
  Server(Station& station, const std::string& address, unsigned short port);
  ~Server();  ///< stops the I/O thread, closes every connection
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  unsigned short port() const;
  /// Starts the I/O thread (returns at once).
  void start();
  void stop();

  struct Impl;  ///< server.cpp's (its sessions reach it)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::station
