// Command ids between clients and a flight node. Clients choose their own ids, so two clients may
// both send command 7; the flight node must see ids that are unique across clients, and a client
// told that its command was superseded must learn whose command did it. CommandIds issues
// server-wide ids for the node and translates the node's reply lines back: the client's own id,
// and "superseded by command N" as "superseded by command 7 of client 2" or "... 8 (yours)".
// Not thread-safe: one thread (the control loop's) issues and translates.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "kestrel/kernel/server/command_server.hpp"

namespace kestrel::kernel::server {

class CommandIds {
 public:
  /// The node-side id for `client`'s command `id`.
  int64_t issue(ClientId client, int64_t id);
  /// The reply line `line` (from the node, with a node-side id) as the client `to` must see it.
  /// Once a final status (anything but "accepted") has gone, the command is forgotten; lines that
  /// are not a status of an issued command pass unchanged.
  std::string translate(const std::string& line, ClientId to);
  /// Commands issued and not finished.
  std::size_t live() const { return live_.size(); }
  /// Whether `line` is a status of a command issued and not finished (a reply to pass on).
  bool issued(const std::string& line) const;
  /// Ends every command issued and not finished: a "failed" line with `reason` for each (to its
  /// client, with the client's own id), in issue order; they are forgotten.
  std::vector<std::pair<ClientId, std::string>> fail_all(std::string_view reason);

 private:
  struct Origin {
    ClientId client = 0;
    int64_t id = 0;
  };
  int64_t next_ = 1;
  std::unordered_map<int64_t, Origin> live_;
};

}  // namespace kestrel::kernel::server
