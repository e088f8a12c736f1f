// Token buckets for authentication attempts and the constant-time token comparison (see
// auth_limiter.hpp).
#include "kestrel/kernel/server/auth_limiter.hpp"

#include <algorithm>
#include <iterator>

namespace kestrel::kernel::server {

AuthLimiter::AuthLimiter(AuthLimits limits) : lim_(limits) { global_.tokens = lim_.global_burst; }

void AuthLimiter::refill(Bucket& b, double burst, double rate, double now_s) const {
  if (now_s > b.t_s) b.tokens = std::min(burst, b.tokens + (now_s - b.t_s) * rate);
  b.t_s = std::max(b.t_s, now_s);
}

AuthLimiter::Bucket& AuthLimiter::peer(const std::string& p, double now_s) {
  auto it = peers_.find(p);
  if (it != peers_.end()) {
    refill(it->second, lim_.peer_burst, lim_.peer_refill_per_s, now_s);
    return it->second;
  }
  if (peers_.size() >= lim_.max_peers) {
    // Forget the peers whose bucket has refilled (they are as good as new); if none has, the one
    // closest to full. Either way the map stays bounded.
    for (auto i = peers_.begin(); i != peers_.end();) {
      refill(i->second, lim_.peer_burst, lim_.peer_refill_per_s, now_s);
      i = i->second.tokens >= lim_.peer_burst ? peers_.erase(i) : std::next(i);
    }
    if (peers_.size() >= lim_.max_peers) {
      auto fullest = peers_.begin();
      for (auto i = peers_.begin(); i != peers_.end(); ++i)
        if (i->second.tokens > fullest->second.tokens) fullest = i;
      peers_.erase(fullest);
    }
  }
  return peers_.emplace(p, Bucket{lim_.peer_burst, now_s}).first->second;
}

double AuthLimiter::wait_s(const std::string& p, double now_s) {
  refill(global_, lim_.global_burst, lim_.global_refill_per_s, now_s);
  double wait = global_.tokens >= 1 ? 0 : (1 - global_.tokens) / lim_.global_refill_per_s;
  auto it = peers_.find(p);
  if (it != peers_.end()) {
    refill(it->second, lim_.peer_burst, lim_.peer_refill_per_s, now_s);
    if (it->second.tokens < 1) wait = std::max(wait, (1 - it->second.tokens) / lim_.peer_refill_per_s);
  }
  return wait;
}

void AuthLimiter::failed(const std::string& p, double now_s) {
  refill(global_, lim_.global_burst, lim_.global_refill_per_s, now_s);
  Bucket& b = peer(p, now_s);
  global_.tokens = std::max(0.0, global_.tokens - 1);
  b.tokens = std::max(0.0, b.tokens - 1);
}

bool token_equals(std::string_view given, std::string_view expected) {
  // Every byte of `expected` is looked at, whatever `given` holds; the lengths take part in the
  // result, not in the loop.
  unsigned diff = given.size() == expected.size() ? 0u : 1u;
  const std::size_t n = given.size();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char g = n ? static_cast<unsigned char>(given[i % n]) : 0;
    diff |= g ^ static_cast<unsigned char>(expected[i]);
  }
  return diff == 0 && !expected.empty();
}

}  // namespace kestrel::kernel::server
