// Command server over Boost.Asio (see command_server.hpp). Everything here runs on the one I/O
// thread except the public calls, which post to it.
#include "kestrel/kernel/server/command_server.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <future>
#include <optional>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp needs std::exchange
#include <boost/asio.hpp>
#include <deque>
#include <map>
#include <thread>

namespace kestrel::kernel::server {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

/// Shared by the sessions (written on the I/O thread, read by the control loop).
struct LinkCounters {
  std::atomic<size_t> plain_clients{0}, heartbeat_clients{0};
  std::atomic<uint64_t> beats{0};
};

/// What every session of one server shares (I/O thread only, except `link`).
struct Shared {
  const ServerOptions& opt;
  CommandSink& sink;
  ServerStats& stats;
  LinkCounters& link;
  AuthLimiter& limiter;
  const Clock& clock;
  std::function<size_t()> authenticated;  // authenticated sessions now
  std::function<void(ClientId)> on_close;
  double now_s() const { return to_seconds(clock.now()); }
};

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket s, ClientId id, Shared& sh) : socket_(std::move(s)), id_(id), sh_(sh) {
    boost::system::error_code ec;
    auto ep = socket_.remote_endpoint(ec);
    peer_ = ec ? std::string("?") : ep.address().to_string();
    connected_s_ = sh_.now_s();
  }

  void start() {
    boost::system::error_code ec;
    socket_.set_option(asio::socket_base::keep_alive(true), ec);
    socket_.set_option(tcp::no_delay(true), ec);
    read();
  }
  void send(std::string line, bool droppable) {
    if (closed_) return;
    if (droppable && backlog_ > sh_.opt.telemetry_drop_bytes) {
      ++sh_.stats.telemetry_dropped;
      return;
    }
    if (backlog_ + line.size() + 1 > sh_.opt.max_backlog_bytes) {
      ++sh_.stats.disconnected_slow;
      return close();
    }
    if (droppable) ++sh_.stats.telemetry_sent;
    line += '\n';
    if (out_.empty()) progress_s_ = sh_.now_s();
    backlog_ += line.size();
    out_.push_back(std::move(line));
    if (out_.size() == 1) write();
  }
  void offer_telemetry(const Telemetry& t, const std::string& line) {
    if (!authed_ || closing_ || rate_hz_ <= 0) return;
    if (next_due_ && t.t_s + 1e-9 < *next_due_) return;
    next_due_ = (next_due_ && t.t_s - *next_due_ < 1.0 / rate_hz_) ? *next_due_ + 1.0 / rate_hz_ : t.t_s + 1.0 / rate_hz_;
    send(line, true);
  }
  void close() {
    if (closed_) return;
    closed_ = true;
    if (authed_) --(heartbeat_mode_ ? sh_.link.heartbeat_clients : sh_.link.plain_clients);
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    sh_.on_close(id_);
  }
  /// Answers `line` and closes once it is written; nothing more is read from this connection.
  void refuse(std::string line) {
    closing_ = true;
    closing_s_ = sh_.now_s();
    line_.clear();
    send(std::move(line), false);
  }
  /// The periodic look at this session's deadlines (injected time).
  void sweep(double now_s) {
    if (closed_) return;
    if (closing_) {
      if (now_s - closing_s_ > 1.0) close();  // the peer does not take its last reply
    } else if (!authed_) {
      if (now_s - connected_s_ >= sh_.opt.auth_timeout_s) {
        ++sh_.stats.auth_failures;
        ++sh_.stats.auth_timeouts;
        refuse(reply_not_ok("authentication timed out after " + seconds_text(sh_.opt.auth_timeout_s) + " s"));
      }
    } else if (!out_.empty() && now_s - progress_s_ > sh_.opt.write_stall_s) {
      ++sh_.stats.disconnected_slow;
      close();  // writes stalled
    }
  }
  bool authed() const { return authed_; }
  bool pending_auth() const { return !authed_ && !closing_ && !closed_; }
  /// Waiting to authenticate and has sent nothing yet: no byte read, none waiting in the socket.
  bool silent() const {
    if (!pending_auth() || !line_.empty()) return false;
    boost::system::error_code ec;
    return socket_.available(ec) == 0 && !ec;
  }
  ClientId id() const { return id_; }

 private:
  void read() {
    if (closed_ || closing_ || reading_) return;
    if (backlog_ > sh_.opt.pause_reading_bytes) return;  // resumed by write()
    reading_ = true;
    socket_.async_read_some(asio::buffer(buf_), [self = shared_from_this()](boost::system::error_code ec, size_t n) {
      self->reading_ = false;
      if (ec || self->closed_) return self->close();
      self->consume(n);
      self->read();
    });
  }
  void consume(size_t n) {
    for (size_t i = 0; i < n && !closed_ && !closing_; ++i) {
      char c = buf_[i];
      if (c == '\n') {
        if (skipping_) {
          skipping_ = false;
          ++sh_.stats.errors;
          send(reply_error("line too long (limit 65536 bytes)"), false);
        } else {
          handle(line_);
        }
        line_.clear();
      } else if (!skipping_) {
        line_ += c;
        if (line_.size() > kMaxLineBytes) {
          if (!authed_) {
            ++sh_.stats.auth_failures;
            return refuse(reply_not_ok("authentication required: first line must be {\"auth\":\"TOKEN\"}"));
          }
          skipping_ = true;
          line_.clear();
          line_.shrink_to_fit();
        }
      }
    }
  }
  void authenticate(const ParsedLine& p) {
    if (p.kind != ParsedLine::Kind::kAuth) {
      ++sh_.stats.auth_failures;
      return refuse(reply_not_ok("authentication required: first line must be {\"auth\":\"TOKEN\"}"));
    }
    const double now = sh_.now_s();
    if (double wait = sh_.limiter.wait_s(peer_, now); wait > 0) {
      ++sh_.stats.auth_rate_limited;
      return refuse(reply_not_ok("too many failed authentication attempts from " + peer_ + ": retry in " +
                                 seconds_text(wait + 0.05) + " s"));
    }
    if (!token_equals(p.token, sh_.opt.token)) {
      ++sh_.stats.auth_failures;
      sh_.limiter.failed(peer_, now);
      return refuse(reply_not_ok("authentication failed"));
    }
    if (sh_.authenticated() >= sh_.opt.max_clients) {
      ++sh_.stats.refused_full;
      return refuse(reply_error("too many clients"));
    }
    authed_ = true;
    ++sh_.link.plain_clients;
    ++sh_.stats.authenticated;
    send(reply_ok(), false);
  }
  void handle(const std::string& line) {
    ++sh_.stats.lines;
    if (line.empty() || line == "\r") return;
    ParsedLine p = parse_line(line);
    if (!authed_) return authenticate(p);
    switch (p.kind) {
      case ParsedLine::Kind::kAuth:
        send(reply_ok(), false);
        break;
      case ParsedLine::Kind::kError:
        ++sh_.stats.errors;
        send(reply_error(p.error), false);
        break;
      case ParsedLine::Kind::kReject:
        ++sh_.stats.errors;
        send(reply_status(*p.id, "rejected", p.error), false);
        break;
      case ParsedLine::Kind::kSubscribe:
        rate_hz_ = p.rate_hz;
        next_due_.reset();
        break;
      case ParsedLine::Kind::kUnsubscribe:
        rate_hz_ = 0;
        break;
      case ParsedLine::Kind::kHeartbeat:
        if (!heartbeat_mode_) {
          heartbeat_mode_ = true;
          --sh_.link.plain_clients;
          ++sh_.link.heartbeat_clients;
        }
        ++sh_.stats.heartbeats;
        ++sh_.link.beats;
        break;
      case ParsedLine::Kind::kCommand: {
        ++sh_.stats.commands;
        int64_t id = p.command.id;
        if (!sh_.sink.submit(id_, std::move(p.command))) {
          ++sh_.stats.busy;
          send(reply_status(id, "rejected", "busy: too many commands of this client waiting"), false);
        }
        break;
      }
    }
  }
  void write() {
    asio::async_write(socket_, asio::buffer(out_.front()), [self = shared_from_this()](boost::system::error_code ec, size_t) {
      if (ec || self->closed_) return self->close();
      self->backlog_ -= self->out_.front().size();
      self->out_.pop_front();
      self->progress_s_ = self->sh_.now_s();
      if (!self->out_.empty()) self->write();
      else if (self->closing_) return self->close();
      self->read();
    });
  }

  tcp::socket socket_;
  ClientId id_;
  Shared& sh_;
  std::string peer_;
  double connected_s_ = 0, progress_s_ = 0, closing_s_ = 0;
  bool heartbeat_mode_ = false;
  std::array<char, 8192> buf_{};
  std::string line_;
  bool skipping_ = false, authed_ = false, closed_ = false, closing_ = false, reading_ = false;
  std::deque<std::string> out_;
  size_t backlog_ = 0;
  double rate_hz_ = 0;
  std::optional<double> next_due_;
};

}  // namespace

struct CommandServer::Impl {
  ServerOptions opt;
  std::unique_ptr<SteadyClock> own_clock;  // only when none was handed in
  asio::io_context io;
  tcp::acceptor acceptor{io};
  asio::steady_timer sweeper{io};  // a wake-up only: deadlines are read from the injected clock
  std::map<ClientId, std::shared_ptr<Session>> sessions;  // I/O thread only; ids grow with age
  ClientId next_id = 1;
  ServerStats stats;                                      // written on the I/O thread
  LinkCounters link;
  AuthLimiter limiter;
  std::optional<Shared> shared;
  std::thread thread;
  uint16_t port = 0;

  Impl(ServerOptions o, CommandSink& sink) : opt(std::move(o)), limiter(opt.auth_limits) {
    if (!opt.clock) own_clock = std::make_unique<SteadyClock>();
    const Clock& clock = opt.clock ? *opt.clock : *own_clock;
    shared.emplace(Shared{opt, sink, stats, link, limiter, clock, [this] { return authenticated(); },
                          [this](ClientId c) { sessions.erase(c); }});
  }

  size_t authenticated() const {
    size_t n = 0;
    for (const auto& [id, s] : sessions) n += s->authed();
    return n;
  }

  void refuse_socket(tcp::socket& s, const std::string& line) {
    boost::system::error_code ec;
    std::string msg = line + "\n";
    s.non_blocking(true, ec);
    asio::write(s, asio::buffer(msg), ec);  // a fresh socket's buffer takes a line; never blocks
    s.close(ec);
  }

  void accept() {
    acceptor.async_accept([this](boost::system::error_code ec, tcp::socket s) {
      if (ec) {
        if (ec != asio::error::operation_aborted) accept();
        return;
      }
      ++stats.connections;
      if (authenticated() >= opt.max_clients) {
        ++stats.refused_full;
        refuse_socket(s, reply_error("too many clients"));
        return accept();
      }
      // The unauthenticated budget is separate: a newcomer evicts the oldest connection still
      // waiting to authenticate, so silent connections cannot keep the operator out — and among
      // those, the silent ones first: an operator whose auth line has arrived but is not read yet
      // (the I/O thread busy accepting a storm of reconnects) keeps its place.
      std::vector<std::shared_ptr<Session>> waiting;
      for (const auto& [id, sess] : sessions)  // ids grow: oldest first
        if (sess->pending_auth()) waiting.push_back(sess);
      std::stable_partition(waiting.begin(), waiting.end(), [](const auto& w) { return w->silent(); });
      if (opt.max_unauthenticated == 0) {
        refuse_socket(s, reply_not_ok("no unauthenticated connections accepted"));
        return accept();
      }
      for (size_t i = 0; i + opt.max_unauthenticated <= waiting.size(); ++i) {
        ++stats.evicted_unauthenticated;
        waiting[i]->refuse(reply_not_ok("closed: too many unauthenticated connections (limit " +
                                        std::to_string(opt.max_unauthenticated) + ")"));
      }
      ClientId id = next_id++;
      auto sess = std::make_shared<Session>(std::move(s), id, *shared);
      sessions[id] = sess;
      sess->start();
      accept();
    });
  }

  void sweep() {
    sweeper.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(opt.sweep_s)));
    sweeper.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      const double now = shared->now_s();
      auto copy = sessions;
      for (auto& [id, s] : copy) s->sweep(now);
      sweep();
    });
  }
};

CommandServer::CommandServer(ServerOptions options, CommandSink& sink)
    : impl_(std::make_unique<Impl>(std::move(options), sink)) {
  auto& m = *impl_;
  boost::system::error_code ec;
  auto addr = asio::ip::make_address(m.opt.address, ec);
  if (ec) throw std::runtime_error("command server: bad address '" + m.opt.address + "'");
  tcp::endpoint ep(addr, m.opt.port);
  m.acceptor.open(ep.protocol(), ec);
  if (!ec) m.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(ep, ec);
  if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("command server: cannot listen on " + m.opt.address + ":" + std::to_string(m.opt.port) +
                             ": " + ec.message());
  m.port = m.acceptor.local_endpoint().port();
  m.accept();
  m.sweep();
  m.thread = std::thread([this] { impl_->io.run(); });
}

CommandServer::~CommandServer() {
  auto& m = *impl_;
  asio::post(m.io, [&m] {
    boost::system::error_code ec;
    m.acceptor.close(ec);
    m.sweeper.cancel();
    auto copy = m.sessions;
    for (auto& [id, s] : copy) s->close();
  });
  // Let the closes run, then stop.
  asio::post(m.io, [&m] { m.io.stop(); });
  m.thread.join();
}

uint16_t CommandServer::port() const { return impl_->port; }

void CommandServer::reply(ClientId client, std::string line) {
  asio::post(impl_->io, [this, client, l = std::move(line)]() mutable {
    auto it = impl_->sessions.find(client);
    if (it == impl_->sessions.end()) return;
    auto keep = it->second;  // send() may close and erase the session
    keep->send(std::move(l), false);
  });
}

void CommandServer::publish(const Telemetry& t) {
  asio::post(impl_->io, [this, t] {
    if (impl_->sessions.empty()) return;
    std::string line = telemetry_line(t);
    auto copy = impl_->sessions;
    for (auto& [id, s] : copy) s->offer_telemetry(t, line);
  });
}

size_t CommandServer::authenticated_clients() const {
  return impl_->link.plain_clients.load() + impl_->link.heartbeat_clients.load();
}

LinkActivity CommandServer::link_activity() const {
  return {impl_->link.plain_clients.load(), impl_->link.heartbeat_clients.load(), impl_->link.beats.load()};
}

bool GroundLinkMonitor::update(const LinkActivity& a, double now_s) {
  if (a.beats != last_beats_) {
    last_beats_ = a.beats;
    last_beat_s_ = now_s;
  }
  if (a.plain_clients > 0) return true;
  return a.heartbeat_clients > 0 && now_s - last_beat_s_ <= timeout_s_;
}

ServerStats CommandServer::stats() const {
  std::promise<ServerStats> p;
  auto f = p.get_future();
  asio::post(impl_->io, [this, &p] { p.set_value(impl_->stats); });
  return f.get();
}

}  // namespace kestrel::kernel::server
