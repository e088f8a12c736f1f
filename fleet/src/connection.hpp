// Internal: one MQTT client connection kept up by its own thread — libmosquitto driven by an external
// poll loop (the client socket plus an eventfd that wake() signals), so the publisher's and the
// subscriber's hooks all run on that one thread. A failed or lost connection is retried after a wait
// that doubles from reconnect_min_s to reconnect_max_s (reset by a successful connection); every
// attempt uses a fresh client object, so nothing is resent behind the hooks' back.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include "kestrel/fleet/topics.hpp"

struct mosquitto;
struct mosquitto_message;

namespace kestrel::fleet::detail {

struct Will {
  std::string topic, payload;
  int qos = 1;
  bool retain = true;
};

struct ConnectionConfig {
  BrokerAddress broker;
  std::string client_id;
  bool clean_session = true;
  int keepalive_s = 5;
  double reconnect_min_s = 0.05, reconnect_max_s = 2.0;
  int max_inflight = 64;
  std::optional<Will> will;
};

struct ConnectionHooks {
  std::function<void(mosquitto*)> connected;                 ///< CONNACK accepted
  std::function<void()> lost;                                ///< a connection that was up went down
  std::function<void(int mid)> published;                    ///< QoS 0 written, QoS 1 PUBACK, QoS 2 PUBCOMP
  std::function<void(const mosquitto_message&)> message;     ///< a message arrived
  std::function<void(mosquitto*)> pump;                      ///< every pass of the loop while connected
  std::function<bool()> drained;                             ///< after stop(graceful): may it disconnect now?
  std::function<void(mosquitto*)> closing;                   ///< connected, about to disconnect cleanly
  std::function<void()> failed;                              ///< a connection attempt failed
  std::function<void()> ended;                               ///< the thread is about to return
};

class Connection {
 public:
  Connection(ConnectionConfig config, ConnectionHooks hooks);
  ~Connection();
  void start();
  /// Wakes the loop (new work for pump()); callable from any thread.
  void wake();
  /// graceful: keep running (and reconnecting) until drained(), then, if connected, closing() and a
  /// clean disconnect. Not graceful: stop at once. Both return at once; join() waits.
  void stop(bool graceful);
  void join();

 private:
  void run();
  bool session(mosquitto* m);  ///< one connected session; true when the loop should end
  void wait_s(double s);

  ConnectionConfig cfg_;
  ConnectionHooks hooks_;
  int wake_fd_ = -1;
  std::atomic<bool> stop_soft_{false}, stop_hard_{false};
  bool connected_ = false, refused_ = false;
  std::thread thread_;
};

}  // namespace kestrel::fleet::detail
