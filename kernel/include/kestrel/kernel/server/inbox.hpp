// The thread-safe inbox between the command server's I/O thread and a control loop, with a bound
// per client: each client has its own queue of at most `per_client` commands, so a client that
// floods the server fills only its own queue and is told "busy" — never another client. take()
// hands commands out round-robin, one client's oldest command after another's, at most `max` at a
// time, so one client's backlog does not delay the others' commands either. A client that
// disconnects leaves its waiting commands to run (as a "land" sent just before hanging up should).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <utility>

#include "kestrel/kernel/server/command_server.hpp"

namespace kestrel::kernel::server {

class Inbox final : public CommandSink {
 public:
  static constexpr std::size_t kDefaultPerClient = 16;
  explicit Inbox(std::size_t per_client = kDefaultPerClient) : per_client_(per_client) {}

  /// False when this client already has `per_client` commands waiting (the server replies "busy").
  bool submit(ClientId client, Command command) override;
  /// Up to `max` commands, round-robin over the clients (lowest client id first in each round).
  std::deque<std::pair<ClientId, Command>> take(std::size_t max = std::numeric_limits<std::size_t>::max());
  /// As take(), but never waits for the lock: while the I/O thread holds it, nothing (the commands
  /// wait for the next call). For a real-time control loop, which must not wait on a thread that
  /// may be preempted while holding it (a priority inversion: issue 19's jitter tail).
  std::deque<std::pair<ClientId, Command>> try_take(std::size_t max = std::numeric_limits<std::size_t>::max());
  /// Waits up to `timeout` for a command to arrive (returns at once if one is waiting).
  void wait(std::chrono::milliseconds timeout);
  std::size_t size() const;
  std::size_t per_client() const { return per_client_; }

 private:
  std::deque<std::pair<ClientId, Command>> take_locked(std::size_t max);

  std::size_t per_client_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<ClientId, std::deque<Command>> queues_;  // only clients with something waiting
  std::size_t size_ = 0;
  ClientId next_ = 0;  // round-robin position: the client served next has an id >= next_
};

}  // namespace kestrel::kernel::server
