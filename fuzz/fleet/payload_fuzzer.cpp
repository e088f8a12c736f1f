// Fuzzes the fleet bus's payload decoder (fleet/src/message.cpp), what a subscriber runs on every
// message a broker delivers: any topic and payload bytes must give a Message or a PayloadError, never
// a crash, a hang or another exception. A decoded message must satisfy what decode() promises (its
// topic's kind, fleet and vehicle, a valid session, seq >= 1, finite t_s, an object "data"), and
// encoding it again must decode to the same message (the codec is its own inverse on what it accepts).
// A decoded `track` message goes on through decode_track: a fix or a PayloadError, and an accepted fix
// satisfies what decode_track promises and survives track_data/decode_track unchanged.
//
// Input: the topic up to the first newline, the payload after it; without a newline the whole input
// is the payload of kestrel/v1/f/v/transition.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "kestrel/fleet/message.hpp"
#include "kestrel/fleet/track.hpp"

namespace {
using namespace kestrel::fleet;

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fleet payload fuzzer: %s\n", what);
  std::abort();
}
void check_track(const Message& m) {
  TrackFix f;
  try {
    f = decode_track(m);
  } catch (const PayloadError& e) {
    require(!e.expected.empty(), "a track PayloadError without what was expected");
    return;
  }
  require(std::isfinite(f.t_s) && f.lat_deg >= -90 && f.lat_deg <= 90 && f.lon_deg >= -180 && f.lon_deg <= 180,
          "decode_track accepted a fix out of range");
  require(!f.track_id.empty() && f.track_id.size() <= 64 && f.track_id.find_first_of(",\"\n\r") == std::string::npos,
          "decode_track accepted an invalid track id");
  Message again = m;
  again.data = track_data(f);  // must not throw for an accepted fix
  const TrackFix back = decode_track(again);
  require(back.t_s == f.t_s && back.track_id == f.track_id && back.lat_deg == f.lat_deg && back.lon_deg == f.lon_deg &&
              back.cov_ne_m2 == f.cov_ne_m2,
          "track_data(decode_track(x)) does not decode to the same fix");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const auto nl = in.find('\n');
  const std::string_view topic = nl == std::string_view::npos ? "kestrel/v1/f/v/transition" : in.substr(0, nl);
  const std::string_view payload = nl == std::string_view::npos ? in : in.substr(nl + 1);
  Message m;
  try {
    m = decode(topic, payload);
  } catch (const PayloadError& e) {
    require(!e.expected.empty(), "a PayloadError without what was expected");
    return 0;
  }
  const auto t = parse_topic(topic);
  require(t && t->kind == m.kind && t->fleet == m.fleet && t->vehicle == m.vehicle, "decoded against another topic");
  require(valid_name(m.session) && m.seq >= 1 && std::isfinite(m.t_s), "decoded an invalid envelope");
  require(!m.data.empty() && m.data.front() == '{', "decoded data that is not an object");
  Message again;
  try {
    again = decode(topic, encode(m));
  } catch (const std::exception&) {
    return 0;  // re-encoding may exceed the size limit (escapes grow), which encode refuses
  }
  require(again.seq == m.seq && again.session == m.session && again.data == m.data && again.kind == m.kind,
          "encode(decode(x)) does not decode to the same message");
  require(again.t_s == m.t_s, "t_s changed through encode and decode");
  if (m.kind == Kind::track) check_track(m);
  return 0;
}
