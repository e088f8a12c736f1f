// Attackers of the flight command server, for the load test (sim_server_hardening_test.cpp) and the
// jitter tool (bench/kernel/attack_jitter.cpp), all on loopback and bounded in count and time:
//
//   flood       one authenticated client writing command and garbage lines as fast as it can,
//               never reading a reply
//   lock-out    twelve clients that connect and never authenticate, reconnecting at once when closed
//   brute force four clients guessing tokens, a new connection per guess
//
// and the operator: an authenticated client that sends one command at a time and times each answer.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "server_test_client.hpp"

namespace kestrel::kernel::testing {

struct AttackCounts {
  std::atomic<uint64_t> flood_lines{0}, squatter_connects{0}, guesses{0};
};

class Attack {
 public:
  Attack(uint16_t port, std::string token) : port_(port), token_(std::move(token)) {}
  ~Attack() { stop(); }
  void start() {
    threads_.emplace_back([this] { flood(); });
    for (int i = 0; i < 12; ++i) threads_.emplace_back([this] { squat(); });
    for (int i = 0; i < 4; ++i) threads_.emplace_back([this, i] { guess(i); });
  }
  void stop() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  const AttackCounts& counts() const { return counts_; }

 private:
  void flood() {
    Client c(port_);
    timeval tv{0, 200000};  // a blocked write gives up after 0.2 s, so stop() is never stuck
    ::setsockopt(c.fd(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    c.send(R"({"auth":")" + token_ + R"("})");
    std::string burst;
    for (int i = 0; i < 200; ++i)
      burst += i % 2 ? std::string("{\"id\":") + std::to_string(i) + ",\"cmd\":\"hover\"}\n" : std::string("{garbage\n");
    size_t off = 0;
    while (!stop_) {
      // Blocks (0.2 s at most) when the server pauses reading: the flood throttles itself.
      ssize_t n = ::send(c.fd(), burst.data() + off, burst.size() - off, MSG_NOSIGNAL);
      if (n <= 0) continue;
      for (ssize_t k = 0; k < n; ++k) counts_.flood_lines += burst[off + static_cast<size_t>(k)] == '\n';
      off = (off + static_cast<size_t>(n)) % burst.size();
    }
  }
  void squat() {
    while (!stop_) {
      Client c(port_);
      ++counts_.squatter_connects;
      c.line(500);  // until evicted or timed out
    }
  }
  void guess(int k) {
    for (uint64_t i = 0; !stop_; ++i) {
      Client c(port_);
      c.send(R"({"auth":"guess-)" + std::to_string(k) + "-" + std::to_string(i) + R"("})");
      c.line(500);
      ++counts_.guesses;
    }
  }

  uint16_t port_;
  std::string token_;
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
  AttackCounts counts_;
};

/// Reply latencies of an operator's commands, in milliseconds, sorted.
struct Latencies {
  std::vector<double> ms;
  double quantile(double q) const {
    if (ms.empty()) return 0;
    return ms[std::min(ms.size() - 1, static_cast<size_t>(q * static_cast<double>(ms.size())))];
  }
  double max() const { return ms.empty() ? 0 : ms.back(); }
};

/// Sends `n` commands made by `make(id)`, each after the previous one's first reply, `gap_ms` apart;
/// returns the time from each send to its first reply (a missing reply counts as `timeout_ms`).
template <class MakeCommand>
Latencies operator_session(Client& op, int n, int gap_ms, int timeout_ms, MakeCommand make) {
  Latencies l;
  for (int i = 0; i < n; ++i) {
    const std::string id = "\"id\":" + std::to_string(100000 + i) + ",";
    auto t0 = std::chrono::steady_clock::now();
    op.send(make(100000 + i));
    std::string line;
    do line = op.line(timeout_ms);
    while (!line.empty() && line != "<closed>" && line.find(id) == std::string::npos);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    l.ms.push_back(line.find(id) == std::string::npos ? timeout_ms : ms);
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
  }
  std::sort(l.ms.begin(), l.ms.end());
  return l;
}

}  // namespace kestrel::kernel::testing
