// The fleet bus's topic tree and what each topic promises (docs/FLEET.md). Every vehicle publishes
// under kestrel/v1/<fleet>/<vehicle>/<kind>; the kind fixes the MQTT QoS, whether the broker retains
// the last message, and whether a subscriber delivers it exactly once. Exactly once is QoS 1 (at least
// once, resent until acknowledged) plus the subscriber's dedup by session and sequence number: MQTT's
// QoS 2 alone is not exactly once across a broker that crashes mid-handshake, and Debian 12's mosquitto
// 2.0.11 holds QoS 2 messages queued for an online subscriber (docs/FLEET.md, "Why not QoS 2").
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace kestrel::fleet {

/// The topic tree's root and version: a payload schema change that is not backward compatible bumps both.
inline constexpr std::string_view kTopicRoot = "kestrel/v1";
inline constexpr int kSchemaVersion = 1;

enum class Kind : std::uint8_t {
  telemetry,   ///< every telemetry sample (position, velocity, mode): QoS 0, latest wins, may be lost
  state,       ///< last-known state, about 1 Hz: QoS 1, retained (a late subscriber sees it at once)
  transition,  ///< a chart macrostep that entered or exited states: QoS 1, exactly once
  saliency,    ///< a body confirmed or withdrawn in the saliency map: QoS 1, exactly once
  event,       ///< a traffic (or other reasoning) event: QoS 1, exactly once
  status,      ///< online / offline (the last will): QoS 1, retained
  track,       ///< one tracked position of a ground vehicle (track.hpp): QoS 1, exactly once
};
inline constexpr Kind kAllKinds[] = {Kind::telemetry, Kind::state,  Kind::transition, Kind::saliency,
                                     Kind::event,     Kind::status, Kind::track};

std::string_view kind_name(Kind k);
std::optional<Kind> kind_of(std::string_view name);
int qos_of(Kind k);
bool retained(Kind k);
/// Kinds whose messages the subscriber hands on at most once per (vehicle, session, seq).
bool exactly_once(Kind k);

/// Fleet and vehicle names: 1-64 characters of [A-Za-z0-9_.-] (no MQTT wildcard or level separator).
bool valid_name(std::string_view name);

struct Topic {
  std::string fleet, vehicle;
  Kind kind = Kind::telemetry;
};

/// kestrel/v1/<fleet>/<vehicle>/<kind>; throws std::invalid_argument on an invalid name.
std::string topic_string(const Topic& t);
/// The subscription filter for a fleet ("+" for every fleet): kestrel/v1/<fleet>/+/+.
std::string fleet_filter(const std::string& fleet);
/// The inverse of topic_string; nullopt for anything else.
std::optional<Topic> parse_topic(std::string_view topic);

/// A broker's address, from "HOST:PORT" (port 1..65535); throws core::InputError naming `source`.
struct BrokerAddress {
  std::string host;
  std::uint16_t port = 1883;
};
BrokerAddress parse_broker(const std::string& spec, const std::string& source = "--mqtt");

}  // namespace kestrel::fleet
