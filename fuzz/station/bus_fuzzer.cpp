// libFuzzer target: what the station makes of the fleet bus (apps/kestrel/station/bus.cpp, BusPicture)
// - the bytes any publisher on the broker chooses. The input is a sequence of messages separated by
// the byte 0x1e (record separator), each a topic up to its first newline and a payload after it. Each
// goes through fleet::decode (as the subscriber does) and, when it decodes, into one BusPicture with a
// growing arrival time. BusPicture::apply may refuse a message with core::InputError (counted as
// malformed by the station); anything else - a crash, a sanitizer report, another exception - is a
// bug. After every message the picture keeps its bounds and everything it would show serialises.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "bus.hpp"
#include "kestrel/core/input_error.hpp"
#include "kestrel/fleet/message.hpp"

namespace {
using namespace kestrel;

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "station bus fuzzer: %s\n", what);
  std::abort();
}

void check(station::BusPicture& p, double wall_ms, bool feed) {
  const auto vehicles = p.vehicles(true);
  require(vehicles.is_array() && vehicles.size() <= station::kMaxBusVehicles, "more vehicles than the cap");
  require(p.events().size() <= station::kMaxBusEvents, "more events than the cap");
  const auto bodies = p.bodies();
  require(bodies.size() <= station::kMaxBusBodies, "more bodies than the cap");
  for (const auto& v : vehicles)
    if (v.contains("trail")) require(v["trail"].size() <= station::kMaxBusTrail, "a trail longer than the cap");
  // What goes to the page and /api/state must serialise (invalid UTF-8 is replaced, never thrown).
  const auto h = nlohmann::json::error_handler_t::strict;
  try {
    (void)vehicles.dump(-1, ' ', false, h);
    (void)bodies.dump(-1, ' ', false, h);
    for (const auto& e : p.events()) (void)e.dump(-1, ' ', false, h);
    (void)p.counters().dump(-1, ' ', false, h);
    if (feed) (void)p.take_feed(wall_ms).dump(-1, ' ', false, h);
  } catch (const nlohmann::json::exception&) {
    require(false, "the picture holds text that does not serialise as UTF-8");
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  station::BusPicture picture;
  double wall_ms = 1.7e12;
  std::size_t start = 0, n = 0;
  while (start <= in.size() && n < 64) {
    const auto end = std::min(in.find('\x1e', start), in.size());
    const auto rec = in.substr(start, end - start);
    start = end + 1;
    ++n;
    const auto nl = rec.find('\n');
    if (nl == std::string_view::npos) continue;
    fleet::Message m;
    try {
      m = fleet::decode(rec.substr(0, nl), rec.substr(nl + 1));
    } catch (const fleet::PayloadError&) {
      continue;
    }
    wall_ms += 50;
    try {
      const auto out = picture.apply(m, wall_ms);
      for (const auto& e : out) require(e.is_object() && e.value("type", "") == "event", "a feed event that is not an event");
    } catch (const core::InputError& e) {
      require(!e.expected.empty(), "an InputError without what was expected");
    }
    check(picture, wall_ms, n % 3 == 0);
  }
  return 0;
}
