// A viewer's bounded queue of outgoing messages (kestrel station). The flight thread pushes, the
// viewer's socket drains; neither waits for the other beyond a short lock. Telemetry supersedes
// itself: past `max_telemetry` queued, the oldest telemetry message is dropped (the viewer sees the
// newest state, with a gap in its trail). Events (bodies, failsafes, violations, runs) are never
// dropped; past `max_total` queued the viewer is too slow to keep and push() says so.
#pragma once

#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

namespace kestrel::station {

using Text = std::shared_ptr<const std::string>;

class Outbox {
 public:
  explicit Outbox(std::size_t max_telemetry = 4, std::size_t max_total = 4096)
      : max_telemetry_(max_telemetry), max_total_(max_total) {}
  /// Queues `m`; false when the queue is over max_total (the caller closes the viewer).
  bool push(Text m, bool telemetry);
  /// The oldest queued message, or null when empty.
  Text pop();
  std::size_t size() const;
  /// Telemetry messages dropped so far (coalesced away).
  std::size_t dropped() const;

 private:
  struct Item {
    Text text;
    bool telemetry;
  };
  mutable std::mutex m_;
  std::deque<Item> q_;
  std::size_t telemetry_ = 0, dropped_ = 0;
  std::size_t max_telemetry_, max_total_;
};

}  // namespace kestrel::station
