// TCP transports over Boost.Asio (see tcp.hpp).
#include "kestrel/kernel/link/tcp.hpp"

#include <array>
#include <atomic>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp needs std::exchange
#include <boost/asio.hpp>
#include <deque>
#include <thread>

namespace kestrel::kernel::link {

namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
constexpr size_t kMaxBuffered = 4u << 20;

/// Shared machinery: one socket at a time, a write queue, a receive buffer, an I/O thread.
class TcpTransportBase : public Transport {
 public:
  TcpTransportBase() : work_(asio::make_work_guard(io_)) {}
  ~TcpTransportBase() override { stop(); }

  void start_thread() {
    thread_ = std::thread([this] { io_.run(); });
  }
  void stop() {
    if (!thread_.joinable()) return;
    asio::post(io_, [this] {
      closing_ = true;
      close_socket();
      on_stop();
    });
    work_.reset();
    io_.stop();
    thread_.join();
  }

  void send(std::vector<uint8_t> bytes) override {
    asio::post(io_, [this, b = std::move(bytes)]() mutable {
      if (!socket_ || !socket_->is_open()) return;  // no peer: the frame is lost, as on a cut line
      if (queued_ + b.size() > kMaxBuffered) return;
      queued_ += b.size();
      out_.push_back(std::move(b));
      if (out_.size() == 1) write_next();
    });
  }
  void receive(std::vector<uint8_t>& into) override {
    std::lock_guard lk(mu_);
    into.insert(into.end(), in_.begin(), in_.end());
    in_.clear();
  }
  bool connected() const override { return connected_.load(); }

 protected:
  virtual void on_disconnect() = 0;
  virtual void on_stop() {}

  void adopt(std::unique_ptr<tcp::socket> s) {
    close_socket();
    socket_ = std::move(s);
    boost::system::error_code ec;
    socket_->set_option(tcp::no_delay(true), ec);
    socket_->set_option(asio::socket_base::keep_alive(true), ec);
    connected_ = true;
    read_next();
  }
  void close_socket() {
    if (socket_) {
      boost::system::error_code ec;
      socket_->close(ec);
    }
    out_.clear();
    queued_ = 0;
    connected_ = false;
  }

  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  std::unique_ptr<tcp::socket> socket_;
  bool closing_ = false;

 private:
  void write_next() {
    auto* sock = socket_.get();
    asio::async_write(*sock, asio::buffer(out_.front()), [this, sock](boost::system::error_code ec, size_t) {
      if (sock != socket_.get()) return;
      if (ec) return fail();
      queued_ -= out_.front().size();
      out_.pop_front();
      if (!out_.empty()) write_next();
    });
  }
  void read_next() {
    auto* sock = socket_.get();
    sock->async_read_some(asio::buffer(rbuf_), [this, sock](boost::system::error_code ec, size_t n) {
      if (sock != socket_.get()) return;
      if (ec) return fail();
      {
        std::lock_guard lk(mu_);
        if (in_.size() + n <= kMaxBuffered) in_.insert(in_.end(), rbuf_.begin(), rbuf_.begin() + static_cast<long>(n));
      }
      read_next();
    });
  }
  void fail() {
    close_socket();
    socket_.reset();
    if (!closing_) on_disconnect();
  }

  std::thread thread_;
  std::mutex mu_;
  std::vector<uint8_t> in_;
  std::deque<std::vector<uint8_t>> out_;
  size_t queued_ = 0;
  std::array<uint8_t, 16384> rbuf_{};
  std::atomic<bool> connected_{false};
};

class ListenTransport final : public TcpTransportBase {
 public:
  ListenTransport(const std::string& address, uint16_t port) : acceptor_(io_) {
    tcp::endpoint ep(asio::ip::make_address(address), port);
    acceptor_.open(ep.protocol());
    acceptor_.set_option(tcp::acceptor::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
    accept_next();
    start_thread();
  }
  ~ListenTransport() override { stop(); }
  uint16_t port() const { return port_; }

 private:
  void accept_next() {
    acceptor_.async_accept([this](boost::system::error_code ec, tcp::socket s) {
      if (ec) {
        if (ec != asio::error::operation_aborted) accept_next();
        return;
      }
      adopt(std::make_unique<tcp::socket>(std::move(s)));
      accept_next();
    });
  }
  void on_disconnect() override {}
  void on_stop() override {
    boost::system::error_code ec;
    acceptor_.close(ec);
  }
  tcp::acceptor acceptor_;
  uint16_t port_ = 0;
};

class ConnectTransport final : public TcpTransportBase {
 public:
  ConnectTransport(std::string host, uint16_t port, double retry_s)
      : host_(std::move(host)), port_(port), retry_(std::chrono::milliseconds(static_cast<long>(retry_s * 1000))),
        timer_(io_) {
    asio::post(io_, [this] { try_connect(); });
    start_thread();
  }
  ~ConnectTransport() override { stop(); }

 private:
  void try_connect() {
    if (closing_) return;
    auto s = std::make_shared<tcp::socket>(io_);
    boost::system::error_code ec;
    auto addr = asio::ip::make_address(host_, ec);
    if (ec) return;  // bad address: never connects (validated by the caller)
    s->async_connect(tcp::endpoint(addr, port_), [this, s](boost::system::error_code ec2) {
      if (ec2) return schedule_retry();
      adopt(std::make_unique<tcp::socket>(std::move(*s)));
    });
  }
  void schedule_retry() {
    if (closing_) return;
    timer_.expires_after(retry_);
    timer_.async_wait([this](boost::system::error_code ec) {
      if (!ec) try_connect();
    });
  }
  void on_disconnect() override { schedule_retry(); }
  void on_stop() override { timer_.cancel(); }
  std::string host_;
  uint16_t port_;
  std::chrono::milliseconds retry_;
  asio::steady_timer timer_;
};

}  // namespace

std::unique_ptr<Transport> tcp_listen(const std::string& address, uint16_t port, uint16_t* bound_port) {
  auto t = std::make_unique<ListenTransport>(address, port);
  if (bound_port) *bound_port = t->port();
  return t;
}

std::unique_ptr<Transport> tcp_connect(const std::string& host, uint16_t port, double retry_s) {
  return std::make_unique<ConnectTransport>(host, port, retry_s);
}

}  // namespace kestrel::kernel::link
