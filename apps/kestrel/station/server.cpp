// The station's HTTP and WebSocket front (server.hpp). One io_context on one thread runs the
// acceptor and every connection; the flight thread reaches a viewer only through its outbox and a
// posted wake-up, so no socket ever blocks the flight. Requests are parsed by Beast (header and
// body limits: 431, 413; anything malformed: 400) and their JSON bodies by nlohmann.
#include "server.hpp"

#include "replay.hpp"

#include <atomic>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

namespace kestrel::station {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;

struct File {
  std::string type, body;
};

std::string slurp(const std::filesystem::path& p) {
  return read_text(p, "a readable file (the station's page; is libjs-leaflet installed?)");
}

std::string content_type(const std::filesystem::path& p) {
  const auto e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".png") return "image/png";
  return "application/octet-stream";
}

/// The page's files, read once: the only paths served besides the API.
std::map<std::string, File> page_files(const StationConfig& c) {
  std::map<std::string, File> f;
  for (const char* n : {"index.html", "station.js", "fleet.js", "station.css"})
    f[std::string("/") + n] = {content_type(n), slurp(c.web_dir / n)};
  f["/"] = f["/index.html"];
  for (const char* n : {"leaflet.min.js", "leaflet.css"}) f[std::string("/leaflet/") + n] = {content_type(n), slurp(c.leaflet_dir / n)};
  for (const char* n : {"layers.png", "layers-2x.png", "marker-icon.png", "marker-icon-2x.png", "marker-shadow.png"})
    if (std::filesystem::exists(c.leaflet_dir / "images" / n))
      f[std::string("/leaflet/images/") + n] = {content_type(n), slurp(c.leaflet_dir / "images" / n)};
  return f;
}

/// The query parameter `name` of a request target ("/ws?token=abc").
std::string query_param(std::string_view target, std::string_view name) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const auto part = rest.substr(0, amp);
    if (part.size() > name.size() && part.substr(0, name.size()) == name && part[name.size()] == '=')
      return std::string(part.substr(name.size() + 1));
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return {};
}

std::string_view path_of(std::string_view target) { return target.substr(0, target.find('?')); }
std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }

std::string request_token(const http::request<http::string_body>& req) {
  if (auto a = req.find(http::field::authorization); a != req.end()) {
    const std::string_view v(a->value().data(), a->value().size());
    if (v.rfind("Bearer ", 0) == 0) return std::string(v.substr(7));
  }
  if (auto t = req.find("X-Kestrel-Token"); t != req.end()) return std::string(t->value());
  return {};
}

const char* kCsp =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; connect-src 'self'; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'";

class WsSession;

}  // namespace

struct Server::Impl {
  Impl(Station& s, const std::string& address, unsigned short port)
      : station(s), files(page_files(s.config())), acceptor(ioc) {
    const tcp::endpoint ep(asio::ip::make_address(address), port);
    acceptor.open(ep.protocol());
    acceptor.set_option(asio::socket_base::reuse_address(true));
    acceptor.bind(ep);
    acceptor.listen();
  }
  void accept();
  Station& station;
  std::map<std::string, File> files;
  asio::io_context ioc;
  tcp::acceptor acceptor;
  std::thread io;
};

namespace {

using Response = http::response<http::string_body>;

Response reply(unsigned version, bool keep_alive, http::status s, std::string body, const std::string& type) {
  Response r{s, version};
  r.set(http::field::server, "kestrel-station");
  r.set(http::field::content_type, type);
  r.set(http::field::cache_control, "no-store");
  r.set("X-Content-Type-Options", "nosniff");
  r.set("Content-Security-Policy", kCsp);
  r.keep_alive(keep_alive);
  r.body() = std::move(body);
  r.prepare_payload();
  return r;
}

Response json_reply(unsigned version, bool keep_alive, http::status s, std::string body) {
  return reply(version, keep_alive, s, std::move(body), "application/json");
}

Response error_reply(unsigned version, bool keep_alive, http::status s, const std::string& message) {
  return json_reply(version, keep_alive, s, json_text(json{{"error", message}}));
}

/// One WebSocket viewer: watches always; commands only with the token (query ?token= or in the message).
class WsSession final : public Viewer, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, Station& st, bool authorised)
      : Viewer(st.config().max_telemetry_queued, st.config().max_queued), ws_(std::move(socket)), st_(st),
        authorised_(authorised) {}

  void run(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();
    // A small kernel buffer per viewer: a slow one fills it soon, and its outbox then keeps only the
    // newest telemetry instead of megabytes of stale state queued in the kernel.
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().set_option(asio::socket_base::send_buffer_size(64 << 10), ignored);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(64 << 10);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  void wake() override {
    if (wake_pending_.exchange(true)) return;
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      self->wake_pending_ = false;
      self->pump();
    });
  }

  void overflow() override {
    asio::post(ws_.get_executor(), [self = shared_from_this()] { self->close(websocket::close_code::try_again_later); });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    outbox.push(std::make_shared<const std::string>(
                    json_text(json{{"type", "hello"}, {"can_command", authorised_}, {"viewers", st_.viewers() + 1}})),
                false);
    outbox.push(std::make_shared<const std::string>(st_.snapshot_message()), false);
    st_.attach(shared_from_this());
    pump();
    read();
  }

  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) return finish();
    const std::string text = beast::buffers_to_string(in_.data());
    in_.consume(in_.size());
    json m = json::parse(text, nullptr, false);
    const std::string type = m.is_object() && m.contains("type") && m["type"].is_string() ? m["type"].get<std::string>() : "";
    if (type == "fly") {
      const bool ok = authorised_ || (m.contains("token") && m["token"].is_string() && st_.authorised(m["token"].get<std::string>()));
      if (!ok) return close(websocket::close_code::policy_error);  // a command without the token
      m.erase("type");
      m.erase("token");
      json ack = {{"type", "ack"}, {"command", "fly"}};
      try {
        ack["ok"] = true;
        ack["reply"] = json::parse(st_.start_mission(json_text(m)));
      } catch (const core::InputError& e) {
        ack["ok"] = false, ack["error"] = e.what();
      } catch (const BusyError& e) {
        ack["ok"] = false, ack["error"] = e.what();
      }
      send(json_text(ack));
    } else if (type == "ping") {
      send(json_text(json{{"type", "pong"}}));
    } else {
      send(json_text(json{{"type", "error"}, {"error", "expected a JSON object with \"type\": \"fly\" or \"ping\""}}));
    }
    read();
  }

  void send(std::string s) {
    outbox.push(std::make_shared<const std::string>(std::move(s)), false);
    pump();
  }

  void pump() {
    if (writing_ || done_) return;
    if (closing_) {
      writing_ = true;
      ws_.async_close(*closing_, [self = shared_from_this()](beast::error_code) { self->finish(); });
      return;
    }
    current_ = outbox.pop();
    if (!current_) return;
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(*current_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      self->current_.reset();
      if (ec) return self->finish();
      self->pump();
    });
  }

  void close(websocket::close_code code) {
    if (closing_ || done_) return;
    closing_ = code;
    pump();
  }

  void finish() {
    if (done_) return;
    done_ = true;
    st_.detach(shared_from_this());
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  websocket::stream<beast::tcp_stream> ws_;
  Station& st_;
  bool authorised_;
  beast::flat_buffer in_;
  std::atomic<bool> wake_pending_{false};
  bool writing_ = false, done_ = false;
  std::optional<websocket::close_code> closing_;
  Text current_;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket s, Server::Impl& srv) : stream_(std::move(s)), srv_(srv) {}
  void read() {
    parser_.emplace();
    parser_->body_limit(kMaxBody);
    parser_->header_limit(kMaxHeader);
    stream_.expires_after(std::chrono::seconds(30));  // the I/O thread's timer: a stalled client is dropped
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

 private:
  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == asio::error::eof ||
        ec == asio::error::connection_reset || ec == asio::error::operation_aborted)
      return close();
    if (ec == http::error::body_limit)
      return write(error_reply(11, false, http::status::payload_too_large,
                               "request body over " + std::to_string(kMaxBody) + " bytes"));
    if (ec == http::error::header_limit)
      return write(error_reply(11, false, http::status::request_header_fields_too_large, "request header too large"));
    if (ec) return write(error_reply(11, false, http::status::bad_request, "malformed HTTP request: " + ec.message()));
    auto req = parser_->release();
    if (websocket::is_upgrade(req) && path_of(sv(req.target())) == "/ws") {
      const bool auth = srv_.station.authorised(query_param(sv(req.target()), "token"));
      std::make_shared<WsSession>(stream_.release_socket(), srv_.station, auth)->run(std::move(req));
      return;
    }
    write(handle(req));
  }

  Response handle(const http::request<http::string_body>& req) {
    const unsigned v = req.version();
    const bool ka = req.keep_alive();
    const std::string path(path_of(sv(req.target())));
    const auto method = req.method();
    auto api = [&](const std::string& body) {
      return body.empty() ? error_reply(v, ka, http::status::not_found, "nothing here (see --run, --roads)")
                          : json_reply(v, ka, http::status::ok, body);
    };
    if (path == "/api/state" || path == "/api/replay" || path == "/api/roads") {
      if (method != http::verb::get) return error_reply(v, ka, http::status::method_not_allowed, "GET only");
      if (path == "/api/state") return json_reply(v, ka, http::status::ok, srv_.station.state_json());
      return api(path == "/api/replay" ? srv_.station.replay_json() : srv_.station.roads_json());
    }
    if (path == "/api/plan" || path == "/api/mission") {
      if (method != http::verb::post) return error_reply(v, ka, http::status::method_not_allowed, "POST only");
      try {
        if (path == "/api/plan") return json_reply(v, ka, http::status::ok, srv_.station.plan_json(req.body()));
        if (!srv_.station.authorised(request_token(req))) {
          auto r = error_reply(v, ka, http::status::unauthorized, "commanding needs the station's token");
          r.set(http::field::www_authenticate, "Bearer realm=\"kestrel-station\"");
          return r;
        }
        return json_reply(v, ka, http::status::accepted, srv_.station.start_mission(req.body()));
      } catch (const core::InputError& e) {
        return error_reply(v, ka, http::status::bad_request, e.what());
      } catch (const BusyError& e) {
        return error_reply(v, ka, http::status::conflict, e.what());
      }
    }
    const auto f = srv_.files.find(path);
    if (f == srv_.files.end()) return error_reply(v, ka, http::status::not_found, "no such page");
    if (method != http::verb::get && method != http::verb::head)
      return error_reply(v, ka, http::status::method_not_allowed, "GET only");
    auto r = reply(v, ka, http::status::ok, f->second.body, f->second.type);
    if (method == http::verb::head) r.body().clear();  // Content-Length stays the page's
    return r;
  }

  void write(Response r) {
    res_ = std::make_shared<Response>(std::move(r));
    http::async_write(stream_, *res_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec || !self->res_->keep_alive()) return self->close();
      self->read();
    });
  }

  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream_.close();
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  Server::Impl& srv_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<Response> res_;
};

}  // namespace

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket s) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) std::make_shared<HttpSession>(std::move(s), *this)->read();
    accept();
  });
}

Server::Server(Station& station, const std::string& address, unsigned short port)
    : impl_(std::make_unique<Impl>(station, address, port)) {}

Server::~Server() { stop(); }

unsigned short Server::port() const { return impl_->acceptor.local_endpoint().port(); }

void Server::start() {
  // The flight thread hands each message over once; this thread copies it into the viewers' outboxes.
  impl_->station.set_fan_out_waker([impl = impl_.get()] { asio::post(impl->ioc, [impl] { impl->station.fan_out(); }); });
  impl_->accept();
  impl_->io = std::thread([this] { impl_->ioc.run(); });
}

void Server::stop() {
  if (!impl_->io.joinable()) return;
  impl_->station.set_fan_out_waker(nullptr);
  impl_->ioc.stop();
  impl_->io.join();
  impl_->station.detach_all();
}

}  // namespace kestrel::station
