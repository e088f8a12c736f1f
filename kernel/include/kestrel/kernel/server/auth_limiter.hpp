// Rate limiting of authentication attempts for the command server: a token bucket per peer address
// and one for all peers together. A failed attempt takes a token from both; while either is empty,
// further attempts are refused without the token being compared (so a brute-force run learns
// nothing from them) and told when to retry. Successful attempts take nothing. Time is the caller's
// (the server's injected clock), in seconds; the state is bounded (at most `max_peers` addresses are
// remembered, full buckets are forgotten first). Not thread-safe: the server calls it from its I/O
// thread only.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>

namespace kestrel::kernel::server {

struct AuthLimits {
  double peer_burst = 5;             ///< failed attempts a peer may make in a row
  double peer_refill_per_s = 1.0;    ///< then this many per second
  double global_burst = 20;          ///< failed attempts of all peers together in a row
  double global_refill_per_s = 4.0;  ///< then this many per second
  std::size_t max_peers = 4096;      ///< addresses remembered (memory bound)
};

class AuthLimiter {
 public:
  explicit AuthLimiter(AuthLimits limits = {});
  /// 0 when an attempt from `peer` may be evaluated at `now_s`; otherwise the seconds until one may.
  double wait_s(const std::string& peer, double now_s);
  /// Records a failed attempt from `peer` at `now_s`.
  void failed(const std::string& peer, double now_s);
  std::size_t peers() const { return peers_.size(); }

 private:
  struct Bucket {
    double tokens = 0, t_s = 0;
  };
  void refill(Bucket& b, double burst, double rate, double now_s) const;
  Bucket& peer(const std::string& p, double now_s);

  AuthLimits lim_;
  Bucket global_;
  std::unordered_map<std::string, Bucket> peers_;
};

/// Compares a client's token with the expected one in time that depends only on the length of the
/// expected token, never on where the two first differ.
bool token_equals(std::string_view given, std::string_view expected);

}  // namespace kestrel::kernel::server
