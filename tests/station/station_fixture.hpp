// A station on a free loopback port for the tests (tests/station), and a small Beast client: real
// sockets, real requests.
#pragma once

#include <sys/socket.h>
#include <sys/time.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "server.hpp"
#include "station.hpp"

namespace kestrel::station::test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

inline StationConfig test_config() {
  StationConfig c;
  c.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  c.web_dir = std::string(KESTREL_SOURCE_DIR) + "/apps/kestrel/station/web";
  c.token = "s3cret-token";
  c.publish_interval_s = 0;  // a message every step: the most the viewers can be sent
  c.speed = 0;  // as fast as the machine goes
  c.wall_ms = [] {
    return std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  c.steady_s = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  c.sleep_s = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
  return c;
}

struct Running {
  explicit Running(StationConfig c = test_config()) : station(std::move(c)), server(station, "127.0.0.1", 0) { server.start(); }
  Station station;
  Server server;
  unsigned short port() const { return server.port(); }
};

struct Reply {
  int status = 0;
  std::string body;
  std::string header(const std::string& name) const {
    auto it = fields.find(name);
    return it == fields.end() ? "" : std::string(it->value());
  }
  http::fields fields;
};

inline Reply request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "",
                     const std::string& token = "") {
  asio::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  if (!body.empty()) req.set(http::field::content_type, "application/json");
  req.body() = body;
  req.prepare_payload();
  http::write(s, req);
  beast::flat_buffer b;
  http::response_parser<http::string_body> p;
  p.body_limit(64 << 20);
  http::read(s, b, p);
  Reply r;
  r.status = static_cast<int>(p.get().result_int());
  r.body = p.get().body();
  r.fields = p.get().base();
  return r;
}

/// Sends raw bytes and returns what comes back until the server closes (or 5 s pass).
inline std::string raw(unsigned short port, const std::string& bytes) {
  asio::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  timeval tv{5, 0};  // blocking reads give up after 5 s
  setsockopt(s.socket().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  beast::error_code ec;
  asio::write(s.socket(), asio::buffer(bytes), ec);
  s.socket().shutdown(tcp::socket::shutdown_send, ec);  // all sent: the server sees the end
  std::string out;
  char buf[4096];
  for (;;) {
    const auto n = s.socket().read_some(asio::buffer(buf), ec);
    if (ec) break;
    out.append(buf, n);
    if (out.size() > (1 << 20)) break;
  }
  return out;
}

/// A WebSocket viewer (blocking); `rcvbuf` shrinks its receive buffer (a slow viewer).
struct Ws {
  Ws(unsigned short port, const std::string& target, int rcvbuf = 0) : ws(ioc) {
    auto& sock = beast::get_lowest_layer(ws).socket();
    sock.open(tcp::v4());
    if (rcvbuf) sock.set_option(asio::socket_base::receive_buffer_size(rcvbuf));
    sock.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.handshake("127.0.0.1", target);
  }
  nlohmann::json next() {
    beast::flat_buffer b;
    ws.read(b);
    return nlohmann::json::parse(beast::buffers_to_string(b.data()));
  }
  void send(const nlohmann::json& j) { ws.write(asio::buffer(j.dump())); }
  asio::io_context ioc;
  websocket::stream<beast::tcp_stream> ws;
};

}  // namespace kestrel::station::test
