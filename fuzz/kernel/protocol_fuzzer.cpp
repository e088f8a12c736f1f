// Fuzzes the flight command protocol's line parser: any bytes must give a ParsedLine, never a crash;
// accepted commands must satisfy the parser's own range promises.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "kestrel/kernel/server/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kestrel::kernel::server;
  ParsedLine p = parse_line(std::string_view(reinterpret_cast<const char*>(data), size));
  if (p.kind == ParsedLine::Kind::kCommand) {
    const Command& c = p.command;
    if (c.alt_m && !(std::isfinite(*c.alt_m) && *c.alt_m >= 0.5)) std::abort();
    if (c.lat && std::abs(*c.lat) > 90) std::abort();
    if (c.points.size() > kMaxPathPoints) std::abort();
    (void)reply_status(c.id, "accepted");
  }
  if (p.kind == ParsedLine::Kind::kError && p.error.empty()) std::abort();
  Telemetry t;
  t.mode = p.error;
  (void)telemetry_line(t);
  return 0;
}
