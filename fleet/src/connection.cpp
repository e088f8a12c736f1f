// The connection loop behind Publisher and Subscriber (connection.hpp).
#include "connection.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>

#include <mosquitto.h>

namespace kestrel::fleet::detail {

namespace {

void init_library() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

Connection* self(void* obj) { return static_cast<Connection*>(obj); }

}  // namespace

Connection::Connection(ConnectionConfig config, ConnectionHooks hooks) : cfg_(std::move(config)), hooks_(std::move(hooks)) {
  init_library();
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::runtime_error("fleet: cannot create an eventfd");
}

Connection::~Connection() {
  stop(false);
  join();
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void Connection::start() { thread_ = std::thread([this] { run(); }); }

void Connection::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
}

void Connection::stop(bool graceful) {
  (graceful ? stop_soft_ : stop_hard_) = true;
  wake();
}

void Connection::join() {
  if (thread_.joinable()) thread_.join();
}

void Connection::wait_s(double s) {
  pollfd p{wake_fd_, POLLIN, 0};
  ::poll(&p, 1, static_cast<int>(std::lround(s * 1000)));
  std::uint64_t drain;
  [[maybe_unused]] auto n = ::read(wake_fd_, &drain, sizeof drain);
}

void Connection::run() {
  double backoff = cfg_.reconnect_min_s;
  while (!stop_hard_) {
    // Stopping while disconnected: done once nothing waits to be sent (else keep trying until stop(false)).
    if (stop_soft_ && (!hooks_.drained || hooks_.drained())) break;
    mosquitto* m = mosquitto_new(cfg_.client_id.empty() ? nullptr : cfg_.client_id.c_str(), cfg_.clean_session, this);
    if (!m) {
      wait_s(backoff);
      continue;
    }
    mosquitto_int_option(m, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
    // Small acknowledgements must not wait for Nagle's algorithm (acknowledgements stall behind delayed ACKs).
    mosquitto_int_option(m, MOSQ_OPT_TCP_NODELAY, 1);
    mosquitto_max_inflight_messages_set(m, static_cast<unsigned>(cfg_.max_inflight));
    mosquitto_connect_callback_set(m, [](mosquitto*, void* obj, int rc) {
      auto* c = self(obj);
      if (rc == 0) {
        c->connected_ = true;
      } else {
        c->refused_ = true;
      }
    });
    mosquitto_disconnect_callback_set(m, [](mosquitto*, void* obj, int) { self(obj)->connected_ = false; });
    mosquitto_publish_callback_set(m, [](mosquitto*, void* obj, int mid) {
      if (self(obj)->hooks_.published) self(obj)->hooks_.published(mid);
    });
    mosquitto_message_callback_set(m, [](mosquitto*, void* obj, const mosquitto_message* msg) {
      if (msg && self(obj)->hooks_.message) self(obj)->hooks_.message(*msg);
    });
    if (cfg_.will)
      mosquitto_will_set(m, cfg_.will->topic.c_str(), static_cast<int>(cfg_.will->payload.size()),
                         cfg_.will->payload.data(), cfg_.will->qos, cfg_.will->retain);
    connected_ = refused_ = false;
    bool end = false;
    const bool had = mosquitto_connect(m, cfg_.broker.host.c_str(), cfg_.broker.port, cfg_.keepalive_s) == MOSQ_ERR_SUCCESS;
    if (had) end = session(m);
    const bool was_up = had && !refused_;
    mosquitto_destroy(m);
    if (end) break;
    if (was_up && hooks_.lost) hooks_.lost();
    if (!was_up && hooks_.failed) hooks_.failed();
    if (was_up) backoff = cfg_.reconnect_min_s;
    if (stop_hard_) break;
    wait_s(backoff);
    backoff = std::min(cfg_.reconnect_max_s, backoff * 2);
  }
  if (hooks_.ended) hooks_.ended();
}

bool Connection::session(mosquitto* m) {
  bool announced = false;  // the connected hook has run for this connection
  while (!stop_hard_) {
    if (connected_ && !announced) {
      announced = true;
      if (hooks_.connected) hooks_.connected(m);
    }
    if (announced && !connected_) return false;  // the broker said goodbye
    if (refused_) return false;
    if (stop_soft_ && announced && (!hooks_.drained || hooks_.drained())) {
      if (hooks_.closing) hooks_.closing(m);
      // Flush what closing() queued, then say goodbye (no last will on a clean disconnect).
      for (int i = 0; i < 50 && mosquitto_want_write(m); ++i)
        if (mosquitto_loop_write(m, 1) != MOSQ_ERR_SUCCESS) break;
      mosquitto_disconnect(m);
      mosquitto_loop_write(m, 1);
      return true;
    }
    if (announced && hooks_.pump) hooks_.pump(m);
    const int sock = mosquitto_socket(m);
    if (sock < 0) return false;
    pollfd p[2] = {{sock, static_cast<short>(POLLIN | (mosquitto_want_write(m) ? POLLOUT : 0)), 0},
                   {wake_fd_, POLLIN, 0}};
    if (::poll(p, 2, 100) < 0) continue;
    if (p[1].revents & POLLIN) {
      std::uint64_t drain;
      [[maybe_unused]] auto n = ::read(wake_fd_, &drain, sizeof drain);
    }
    if (p[0].revents & (POLLIN | POLLERR | POLLHUP))
      if (mosquitto_loop_read(m, 1) != MOSQ_ERR_SUCCESS) return false;
    if (mosquitto_want_write(m))
      if (mosquitto_loop_write(m, 1) != MOSQ_ERR_SUCCESS) return false;
    if (mosquitto_loop_misc(m) != MOSQ_ERR_SUCCESS) return false;
  }
  return true;
}

}  // namespace kestrel::fleet::detail
