// A link between two nodes: frames (frame.hpp) over a byte transport, with heartbeats and loss
// detection in injected time. The node's loop calls poll(now) every period: it delivers the events
// and signal samples received since the last call, sends a heartbeat when one is due and decides
// the link's state. The link is declared lost when nothing arrived for `lost_after_periods`
// heartbeat periods (2.5 by default, so a loss is detected within three periods) or at once when
// the transport reports the peer gone; it is up again as soon as a valid frame arrives.
//
// Transports: an in-memory pair for nodes that are threads of one process (make_local_pair) and
// TCP over Boost.Asio on loopback for separate processes (tcp_listen / tcp_connect, tcp.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/link/frame.hpp"

namespace kestrel::kernel::link {

/// Moves bytes. Implementations are thread-safe: send() from the node loop, I/O on their own thread.
class Transport {
 public:
  virtual ~Transport() = default;
  virtual void send(std::vector<uint8_t> bytes) = 0;
  /// Appends every byte received since the last call.
  virtual void receive(std::vector<uint8_t>& into) = 0;
  /// False once the peer is known to be gone (closed connection); a connecting transport retries.
  virtual bool connected() const = 0;
};

struct LinkOptions {
  double heartbeat_period_s = 0.1;
  double lost_after_periods = 2.5;
};

enum class LinkState { kWaiting, kUp, kLost };
const char* to_string(LinkState);

struct LinkStats {
  uint64_t frames_sent = 0, frames_received = 0, heartbeats_received = 0, losses = 0;
  DecoderStats decoder;
};

class LinkHandler {
 public:
  virtual ~LinkHandler() = default;
  virtual void on_event(const EventMsg&) {}
  virtual void on_sample(const SampleMsg&) {}
  /// kUp when the link comes up (first frame, or again after a loss), kLost when it is lost.
  virtual void on_state(LinkState) {}
};

class Link {
 public:
  Link(std::string name, std::unique_ptr<Transport> transport, LinkOptions options = {});
  const std::string& name() const { return name_; }
  void send_event(std::string name, std::string data_json = "null");
  void send_sample(std::string name, double t_s, std::vector<double> values);
  void poll(Time now, LinkHandler& handler);
  LinkState state() const { return state_; }
  const LinkStats& stats() const { return stats_; }
  /// When the last frame arrived (poll time), or nullopt before the first.
  std::optional<Time> last_receive() const { return last_rx_; }

 private:
  void send(Message m);
  std::string name_;
  std::unique_ptr<Transport> transport_;
  LinkOptions opt_;
  FrameDecoder decoder_;
  uint32_t seq_ = 0, last_seq_rx_ = 0;
  LinkState state_ = LinkState::kWaiting;
  std::optional<Time> last_rx_, next_heartbeat_;
  Time now_{0};
  LinkStats stats_;
  std::vector<uint8_t> rx_;
  std::vector<Frame> frames_;
};

/// Two connected in-memory transports (for nodes running as threads of one process). `cut()` on
/// the returned control severs them both ways (a simulated cable cut, for tests).
struct LocalPair {
  std::unique_ptr<Transport> a, b;
  std::function<void(bool cut)> set_cut;
};
LocalPair make_local_pair();

}  // namespace kestrel::kernel::link
