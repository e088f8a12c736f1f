// A vehicle's side of the fleet bus. publish() never waits for the network: it stamps the message
// with the next sequence number and puts it on a bounded queue that the publisher's own thread drains
// into the MQTT client (libmosquitto). That thread connects with a last will (status offline,
// retained), announces status online (retained), reconnects with exponential backoff whenever the
// broker goes away, and resends what the broker had not acknowledged. While the broker is down the
// queue holds what is published: when it is full a QoS 0 message (telemetry) is dropped first — the
// oldest queued one makes room for a QoS >= 1 message — and only a queue full of QoS >= 1 messages
// refuses a new one; both are counted. The caller's clock is the only time in a payload (t_s).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kestrel/fleet/topics.hpp"

namespace kestrel::fleet {

struct PublisherOptions {
  BrokerAddress broker;
  std::string fleet = "default";
  std::string vehicle = "uav";
  /// Tells this run's messages from an earlier run's of the same vehicle (the subscriber dedups per
  /// session): any string of valid_name characters; empty picks a random one.
  std::string session;
  std::size_t queue_capacity = 8192;  ///< messages waiting for the network thread
  int max_inflight = 64;              ///< messages handed to the client and not yet acknowledged
  int keepalive_s = 5;                ///< MQTT keep-alive: a silent broker is given up after 1.5x this
  double reconnect_min_s = 0.05;      ///< first wait after a failed connection; doubles up to ...
  double reconnect_max_s = 2.0;       ///< ... this
  double close_timeout_s = 5;         ///< how long close() waits (real time) for the queue to drain
};

struct PublisherStats {
  std::uint64_t published = 0;     ///< accepted by publish()
  std::uint64_t sent = 0;          ///< handed to the broker (QoS 0) or acknowledged by it (QoS >= 1)
  std::uint64_t dropped = 0;       ///< QoS 0 messages dropped: the queue was full, or the connection died under them
  std::uint64_t refused = 0;       ///< QoS >= 1 messages refused because the queue was full of them
  std::uint64_t resent = 0;        ///< messages sent again after a lost connection
  std::uint64_t connects = 0;      ///< successful connections (CONNACK accepted)
  std::uint64_t connect_failures = 0;
  std::size_t queued = 0;          ///< waiting now
  bool connected = false;
  /// For each connection, the sequence number of the first message handed to the broker on it (0:
  /// none): every exactly-once message with seq >= first_seq[k] was acknowledged on connection k or later.
  std::vector<std::uint64_t> first_seq;
};

class Publisher {
 public:
  /// Starts the network thread; returns at once (the broker may be down: it is retried).
  /// Throws std::invalid_argument on an invalid fleet, vehicle or session name.
  explicit Publisher(PublisherOptions options);
  /// close(), then the thread is gone.
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Queues one message of `kind` at the caller's time `t_s`; `data_json` must be a JSON object's
  /// text (not checked here: the payload embeds it as given). Thread-safe, wait-free of the network.
  /// Returns false when the message was refused or dropped (queue full, or closed).
  bool publish(Kind kind, double t_s, std::string data_json);

  /// Waits up to close_timeout_s for the queue and the unacknowledged messages to drain, publishes
  /// status offline (retained), disconnects cleanly and stops the thread. Idempotent.
  void close();

  PublisherStats stats() const;
  const std::string& session() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::fleet
