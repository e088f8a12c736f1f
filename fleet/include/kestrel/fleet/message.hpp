// One fleet-bus message and its JSON payload (docs/FLEET.md, "Payloads"):
//   {"schema":1,"kind":"transition","fleet":"f","vehicle":"uav3","session":"9c1e…","seq":42,
//    "t_s":12.34,"data":{…}}
// `t_s` is the vehicle's virtual (or real) time in seconds — the publisher never reads a clock;
// `seq` counts every message one publisher session sends, from 1; `session` tells two runs of the same
// vehicle apart. decode() checks a received payload against its topic and throws PayloadError (an
// InputError naming the topic) for anything malformed; nothing a broker delivers can crash it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "kestrel/core/input_error.hpp"
#include "kestrel/fleet/topics.hpp"

namespace kestrel::fleet {

struct Message {
  int schema = kSchemaVersion;
  Kind kind = Kind::telemetry;
  std::string fleet, vehicle, session;
  std::uint64_t seq = 0;
  double t_s = 0;
  std::string data;     ///< the "data" object as compact JSON text
  bool retained = false;  ///< set by the subscriber: the broker's retained copy, not a live message
};

struct PayloadError : core::InputError {
  using core::InputError::InputError;
};

/// Payloads larger than this are refused by decode() (and never produced by encode()).
inline constexpr std::size_t kMaxPayloadBytes = 256 * 1024;
/// ... and so are payloads with arrays or objects nested deeper than this.
inline constexpr int kMaxNesting = 32;

/// The payload of `m`; `m.data` must be a JSON object (throws std::invalid_argument otherwise).
std::string encode(const Message& m);
/// Checks and decodes a payload received on `topic`: the topic is a fleet topic, the payload a JSON
/// object of at most kMaxPayloadBytes (nested at most kMaxNesting deep) with schema kSchemaVersion, kind/fleet/vehicle equal to the
/// topic's, a session string, seq >= 1, finite t_s and an object "data". Throws PayloadError.
Message decode(std::string_view topic, std::string_view payload);

}  // namespace kestrel::fleet
