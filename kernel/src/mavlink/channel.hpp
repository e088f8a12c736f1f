// One MAVLink endpoint on UDP: the socket, the encoder (our system and component ids) and the parser.
// The peer is fixed (the backend talks to one autopilot), or peers are learnt: every address a valid
// frame came from (the last kMaxPeers; a ground station and a companion computer at once, as an
// autopilot's UDP link serves them) gets everything sent. Internal to the kernel.
#pragma once

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/mavlink/frame.hpp"
#include "kestrel/mavlink/parser.hpp"
#include "mavlink/udp_socket.hpp"

namespace kestrel::kernel::mavlink_io {

class Channel {
 public:
  Channel(const std::string& address, std::uint16_t port, std::uint8_t sysid, std::uint8_t compid,
          mavlink::ParserOptions parser = {}, std::optional<Endpoint> peer = std::nullopt)
      : socket_(address, port), encoder_(sysid, compid), parser_(std::move(parser)), fixed_peer_(peer.has_value()) {
    if (peer) peers_.push_back(*peer);
  }
  static constexpr std::size_t kMaxPeers = 4;

  /// Sends `m` to the peers (nothing before a peer is known).
  template <class M>
  void send(const M& m) {
    if (peers_.empty()) return;
    buf_.clear();
    encoder_.encode(m, buf_);
    for (const auto& p : peers_)
      if (socket_.send_to(buf_.data(), buf_.size(), p)) ++sent_;
  }
  /// Hands every valid frame received since the last call to `fn(const Frame&)`.
  template <class F>
  void poll(F&& fn) {
    socket_.poll([&](const std::uint8_t* data, std::size_t len, const Endpoint& from) {
      if (fixed_peer_ && !(from == peers_.front())) return;  // not our autopilot
      frames_.clear();
      parser_.feed_datagram(data, len, [this](const mavlink::Frame& f) { frames_.push_back(f); });
      if (!fixed_peer_ && !frames_.empty() && std::find(peers_.begin(), peers_.end(), from) == peers_.end()) {
        if (peers_.size() == kMaxPeers) peers_.erase(peers_.begin());
        peers_.push_back(from);
      }
      for (const auto& f : frames_) fn(f);
    });
  }
  const mavlink::ParserStats& stats() const { return parser_.stats(); }
  mavlink::Encoder& encoder() { return encoder_; }
  std::uint16_t port() const { return socket_.port(); }
  bool has_peer() const { return !peers_.empty(); }
  std::uint64_t sent() const { return sent_; }

 private:
  UdpSocket socket_;
  mavlink::Encoder encoder_;
  mavlink::Parser parser_;
  bool fixed_peer_;
  std::vector<Endpoint> peers_;
  std::vector<std::uint8_t> buf_;
  std::vector<mavlink::Frame> frames_;
  std::uint64_t sent_ = 0;
};

/// The parser of a signed link: with a key, signatures checked and unsigned frames refused.
inline mavlink::ParserOptions signed_link(const std::optional<mavlink::SigningKey>& key) {
  mavlink::ParserOptions p;
  p.key = key;
  p.require_signed = key.has_value();
  return p;
}

/// `text` in a STATUSTEXT (cut to its 50 characters).
mavlink::msg::StatusText status_text(std::uint8_t severity, std::string_view text);

}  // namespace kestrel::kernel::mavlink_io
