// The ground's side of the fleet bus, for the station, the traffic reasoning or `kestrel fleet
// watch`: subscribes to one fleet (or all), decodes every message, hands it to a callback on the
// subscriber's own thread, and reconnects with backoff (subscribing again) when the broker goes away.
// Messages of exactly-once kinds (topics.hpp) are handed on at most once per (fleet, vehicle, session,
// seq) however often the broker delivers them. A malformed message is reported to its own callback and
// dropped; nothing received can throw out of the subscriber or crash it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>

#include "kestrel/fleet/message.hpp"
#include "kestrel/fleet/topics.hpp"

namespace kestrel::fleet {

struct SubscriberOptions {
  BrokerAddress broker;
  std::string fleet = "+";  ///< one fleet, or "+" for every fleet
  /// Empty: a random client id and a clean session. Given: a persistent session — the broker keeps
  /// the subscription and queues QoS >= 1 messages while this subscriber is away (or restarts).
  std::string client_id;
  int keepalive_s = 5;
  double reconnect_min_s = 0.05, reconnect_max_s = 1.0;
  std::size_t dedup_window = 4096;  ///< exactly-once sequence numbers remembered per vehicle session ...
  std::size_t max_sessions = 1024;  ///< ... for this many sessions (beyond, one is forgotten per new one)
};

struct SubscriberCallbacks {
  std::function<void(const Message&)> message;
  std::function<void(const PayloadError&)> malformed;
  std::function<void(bool connected)> connection;
};

struct SubscriberStats {
  std::uint64_t received = 0;    ///< messages the broker delivered
  std::uint64_t delivered = 0;   ///< handed to the message callback
  std::uint64_t duplicates = 0;  ///< exactly-once messages seen before, dropped
  std::uint64_t malformed = 0;
  std::uint64_t sessions_forgotten = 0;  ///< dedup state dropped to stay within max_sessions
  std::uint64_t connects = 0;
  bool connected = false;
};

/// Which sequence numbers of one session were seen: exact within `window` of the highest, and
/// everything older than that counts as seen.
class SeenSet {
 public:
  explicit SeenSet(std::size_t window = 4096) : window_(window) {}
  /// True the first time `seq` is offered, false after (or when it is older than the window).
  bool insert(std::uint64_t seq);

 private:
  std::size_t window_;
  std::uint64_t floor_ = 0;  ///< every seq <= floor_ counts as seen
  std::set<std::uint64_t> seen_;
};

class Subscriber {
 public:
  /// Starts the client thread and returns at once; callbacks run on that thread (a callback that
  /// throws is caught and counted as malformed). Throws std::invalid_argument on an invalid fleet.
  Subscriber(SubscriberOptions options, SubscriberCallbacks callbacks);
  ~Subscriber();
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;
  SubscriberStats stats() const;
  /// Stops the thread (no callback runs after it returns). Idempotent.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::fleet
