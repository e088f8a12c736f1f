// Topic names, QoS and retention per kind, broker addresses.
#include "kestrel/fleet/topics.hpp"

#include <charconv>
#include <stdexcept>

#include "kestrel/core/input_error.hpp"

namespace kestrel::fleet {

std::string_view kind_name(Kind k) {
  switch (k) {
    case Kind::telemetry: return "telemetry";
    case Kind::state: return "state";
    case Kind::transition: return "transition";
    case Kind::saliency: return "saliency";
    case Kind::event: return "event";
    case Kind::status: return "status";
    case Kind::track: return "track";
  }
  return "telemetry";
}

std::optional<Kind> kind_of(std::string_view name) {
  for (Kind k : kAllKinds)
    if (kind_name(k) == name) return k;
  return std::nullopt;
}

int qos_of(Kind k) { return k == Kind::telemetry ? 0 : 1; }

bool retained(Kind k) { return k == Kind::state || k == Kind::status; }
bool exactly_once(Kind k) {
  return k == Kind::transition || k == Kind::saliency || k == Kind::event || k == Kind::track;
}

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string topic_string(const Topic& t) {
  if (!valid_name(t.fleet)) throw std::invalid_argument("fleet name '" + t.fleet + "': expected 1-64 of [A-Za-z0-9_.-]");
  if (!valid_name(t.vehicle))
    throw std::invalid_argument("vehicle name '" + t.vehicle + "': expected 1-64 of [A-Za-z0-9_.-]");
  return std::string(kTopicRoot) + "/" + t.fleet + "/" + t.vehicle + "/" + std::string(kind_name(t.kind));
}

std::string fleet_filter(const std::string& fleet) {
  if (fleet != "+" && !valid_name(fleet))
    throw std::invalid_argument("fleet name '" + fleet + "': expected 1-64 of [A-Za-z0-9_.-] or +");
  return std::string(kTopicRoot) + "/" + fleet + "/+/+";
}

std::optional<Topic> parse_topic(std::string_view topic) {
  const std::string root = std::string(kTopicRoot) + "/";
  if (topic.substr(0, root.size()) != root) return std::nullopt;
  topic.remove_prefix(root.size());
  std::string_view parts[3];
  for (int i = 0; i < 3; ++i) {
    const auto slash = topic.find('/');
    if ((i < 2) != (slash != std::string_view::npos)) return std::nullopt;
    parts[i] = topic.substr(0, slash);
    topic = i < 2 ? topic.substr(slash + 1) : std::string_view{};
  }
  const auto kind = kind_of(parts[2]);
  if (!kind || !valid_name(parts[0]) || !valid_name(parts[1])) return std::nullopt;
  return Topic{std::string(parts[0]), std::string(parts[1]), *kind};
}

BrokerAddress parse_broker(const std::string& spec, const std::string& source) {
  const auto colon = spec.rfind(':');
  const std::string expected = "expected HOST:PORT (port 1..65535), got '" + spec + "'";
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) throw core::InputError(source, expected);
  unsigned port = 0;
  const char* first = spec.data() + colon + 1;
  const char* last = spec.data() + spec.size();
  const auto [end, ec] = std::from_chars(first, last, port);
  if (ec != std::errc{} || end != last || port < 1 || port > 65535) throw core::InputError(source, expected);
  return {spec.substr(0, colon), static_cast<std::uint16_t>(port)};
}

}  // namespace kestrel::fleet
