// The flight command server (the thesis' "Helicopter Server" for task procedures): JSON lines over
// TCP (protocol.hpp), Boost.Asio on its own I/O thread. It binds 127.0.0.1 unless told otherwise and
// requires a token (docs/SECURITY.md has the threat model and every limit). It defends itself:
//
// - authentication: the first line must be {"auth":TOKEN}; anything else, or a wrong token, is
//   answered and the connection closed, the rest of what it sent unread. Failed attempts are rate
//   limited per peer address and over all peers (auth_limiter.hpp); the comparison is constant-time.
// - connections that have not authenticated have their own small budget (`max_unauthenticated`;
//   a new one evicts the oldest) and a short deadline (`auth_timeout_s`), so they can never take
//   the `max_clients` slots of authenticated clients.
// - lines over 64 KiB are answered with an error and skipped; reading pauses while a client has
//   more than `pause_reading_bytes` of replies unread (a flood is throttled by the flooder's own
//   backlog); telemetry is dropped for a slow reader; a client whose backlog exceeds
//   `max_backlog_bytes` or whose writes stall for `write_stall_s` is disconnected.
//
// Every deadline and rate is measured on the injected clock (`ServerOptions::clock`; in real time a
// SteadyClock); Asio's timer only wakes the server every `sweep_s` to look at it. Memory is bounded
// by these limits per client.
//
// Commands go to a CommandSink on the I/O thread (it must be thread-safe; inbox.hpp is the one the
// kernel uses); replies and telemetry come back through reply() and publish() from any thread.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/server/auth_limiter.hpp"
#include "kestrel/kernel/server/protocol.hpp"

namespace kestrel::kernel::server {

using ClientId = uint64_t;

class CommandSink {
 public:
  virtual ~CommandSink() = default;
  /// Returns false when the sink has no room for this client's command; the server then rejects it
  /// as busy.
  virtual bool submit(ClientId client, Command command) = 0;
};

struct ServerOptions {
  std::string address = "127.0.0.1";
  uint16_t port = 0;  ///< 0 = ephemeral (see CommandServer::port)
  std::string token;
  size_t max_clients = 8;          ///< authenticated connections at once
  size_t max_unauthenticated = 4;  ///< connections not yet authenticated, at once (their own budget)
  double auth_timeout_s = 2.0;     ///< an unauthenticated connection is closed after this long
  double write_stall_s = 10.0;
  size_t pause_reading_bytes = 64 * 1024;
  size_t telemetry_drop_bytes = 32 * 1024;
  size_t max_backlog_bytes = 512 * 1024;
  AuthLimits auth_limits;
  /// The time of every deadline and rate limit. Null: the server keeps its own SteadyClock.
  const Clock* clock = nullptr;
  double sweep_s = 0.05;  ///< how often deadlines are looked at (real time between wake-ups)
};

/// What the ground link looks like from the server: authenticated clients that never sent a heartbeat
/// count as a live link while connected; clients that did ({"cmd":"heartbeat"}) only while their
/// heartbeats keep coming — a link that dies without closing the connection (radio out of range,
/// half-open TCP) is found that way. `beats` counts heartbeats ever received.
struct LinkActivity {
  size_t plain_clients = 0, heartbeat_clients = 0;
  uint64_t beats = 0;
};

/// Decides from successive LinkActivity readings whether the ground link is up. Time is the caller's
/// (the control loop's clock, in seconds of real time for the timeout).
class GroundLinkMonitor {
 public:
  explicit GroundLinkMonitor(double heartbeat_timeout_s = 3.0) : timeout_s_(heartbeat_timeout_s) {}
  bool update(const LinkActivity& a, double now_s);

 private:
  double timeout_s_;
  uint64_t last_beats_ = 0;
  double last_beat_s_ = -1e300;
};

struct ServerStats {
  uint64_t connections = 0, authenticated = 0, auth_failures = 0, lines = 0, errors = 0, commands = 0,
           telemetry_sent = 0, telemetry_dropped = 0, disconnected_slow = 0, refused_full = 0, heartbeats = 0;
  uint64_t auth_rate_limited = 0;        ///< attempts refused unevaluated (peer or global budget spent)
  uint64_t auth_timeouts = 0;            ///< connections closed for not authenticating in time
  uint64_t evicted_unauthenticated = 0;  ///< closed to make room for a newer unauthenticated one
  uint64_t busy = 0;                     ///< commands the sink had no room for
};

class CommandServer {
 public:
  /// Binds and starts serving; throws std::runtime_error when the address cannot be bound.
  CommandServer(ServerOptions options, CommandSink& sink);
  ~CommandServer();
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  uint16_t port() const;
  /// Sends one line (without newline) to a client, if it is still connected.
  void reply(ClientId client, std::string line);
  /// Offers a telemetry sample at virtual time t_s to every subscriber whose rate makes one due.
  void publish(const Telemetry& t);
  /// Authenticated clients connected now.
  size_t authenticated_clients() const;
  /// The ground-link view (lock-free; callable from the control loop).
  LinkActivity link_activity() const;
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::kernel::server
