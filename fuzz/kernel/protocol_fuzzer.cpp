// Fuzzes the flight command protocol's line parser and the server's authentication defences: any
// bytes must give a ParsedLine, never a crash; accepted commands must satisfy the parser's limits
// (points, path length, altitudes, speeds); the token comparison must agree with ==; the attempt
// limiter must never let more failed attempts through than its buckets hold.
//
// Inputs are also read a second way, to reach the path limits past the short run's 4 KiB inputs:
// the first two bytes give a count N (0..1499) and the rest one [lat,lon,alt] step, and the fuzzer
// builds a follow_path of N points walking by that step.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "kestrel/kernel/server/auth_limiter.hpp"
#include "kestrel/kernel/server/protocol.hpp"

namespace {
using namespace kestrel::kernel::server;

double path_length_m(const Command& c) {
  constexpr double kRad = 3.14159265358979323846 / 180, kEarth_m = 6371008.8;
  double sum = 0;
  for (size_t i = 1; i < c.points.size(); ++i) {
    const auto &a = c.points[i - 1], &b = c.points[i];
    const double dlat = (b[0] - a[0]) * kRad, dlon = (b[1] - a[1]) * kRad;
    const double h = std::sin(dlat / 2) * std::sin(dlat / 2) +
                     std::cos(a[0] * kRad) * std::cos(b[0] * kRad) * std::sin(dlon / 2) * std::sin(dlon / 2);
    sum += std::hypot(2 * kEarth_m * std::asin(std::min(1.0, std::sqrt(h))), b[2] - a[2]);
  }
  return sum;
}

void check_command(const ParsedLine& p) {
  if (p.kind == ParsedLine::Kind::kError && p.error.empty()) std::abort();
  if (p.kind != ParsedLine::Kind::kCommand) return;
  const Command& c = p.command;
  if (c.alt_m && !(std::isfinite(*c.alt_m) && *c.alt_m >= 0.5 && *c.alt_m <= kMaxAltitude_m)) std::abort();
  if (c.speed_mps && !(*c.speed_mps > 0 && *c.speed_mps <= kMaxSpeed_mps)) std::abort();
  if (c.lat && std::abs(*c.lat) > 90) std::abort();
  if (c.points.size() > kMaxPathPoints) std::abort();
  for (const auto& q : c.points)
    if (!(q[2] >= 0.5 && q[2] <= kMaxAltitude_m)) std::abort();
  if (path_length_m(c) > kMaxPathLength_m * 1.001) std::abort();
  (void)reply_status(c.id, "accepted");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  check_command(parse_line(text));

  // A generated path of up to 1,499 points.
  if (size >= 2) {
    const unsigned n = ((data[0] << 8) | data[1]) % 1500;
    double step[3] = {0, 0, 0};
    std::memcpy(step, data + 2, std::min<size_t>(size - 2, sizeof step));
    std::string line = R"({"id":1,"cmd":"follow_path","points":[)";
    char buf[96];
    for (unsigned i = 0; i < n; ++i) {
      std::snprintf(buf, sizeof buf, "%s[%.9g,%.9g,%.9g]", i ? "," : "", 58 + std::fmod(i * step[0], 30.0),
                    15 + std::fmod(i * step[1], 100.0), 20 + std::fmod(std::abs(i * step[2]), 5000.0));
      line += buf;
    }
    line += "]}";
    ParsedLine p = parse_line(line);
    check_command(p);
    if (n > kMaxPathPoints && p.kind == ParsedLine::Kind::kCommand) std::abort();
  }

  // The token comparison agrees with ==.
  const std::string_view a = text.substr(0, size / 2), b = text.substr(size / 2);
  if (token_equals(a, b) != (a == b && !b.empty())) std::abort();
  if (!b.empty() && !token_equals(b, b)) std::abort();

  // The limiter: the input is a script of failed attempts (peer byte, time step byte). Over the
  // whole script, evaluated failures never exceed what the global bucket allows.
  AuthLimits lim;
  lim.max_peers = 8;
  AuthLimiter l(lim);
  double t = 0;
  int evaluated = 0;
  for (size_t i = 0; i + 1 < size; i += 2) {
    t += data[i + 1] / 64.0;
    const std::string peer(1, static_cast<char>(data[i] % 16));
    if (l.wait_s(peer, t) == 0) {
      l.failed(peer, t);
      ++evaluated;
    }
    if (l.peers() > lim.max_peers) std::abort();
  }
  if (evaluated > lim.global_burst + t * lim.global_refill_per_s + 1e-9) std::abort();

  Telemetry tel;
  tel.mode = std::string(text.substr(0, 64));
  (void)telemetry_line(tel);
  return 0;
}
