// The payload codec: encode() on the publisher's network thread, decode() on every message the
// subscriber receives (and in fuzz/fleet).
#include "kestrel/fleet/message.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace kestrel::fleet {

using nlohmann::json;

std::string encode(const Message& m) {
  json data = json::parse(m.data, nullptr, false);
  if (!data.is_object()) throw std::invalid_argument("fleet message data: expected a JSON object");
  nlohmann::ordered_json j;
  j["schema"] = m.schema;
  j["kind"] = kind_name(m.kind);
  j["fleet"] = m.fleet;
  j["vehicle"] = m.vehicle;
  j["session"] = m.session;
  j["seq"] = m.seq;
  j["t_s"] = m.t_s;
  j["data"] = std::move(data);
  std::string out = j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  if (out.size() > kMaxPayloadBytes) throw std::invalid_argument("fleet message: payload larger than 256 KiB");
  return out;
}

namespace {

[[noreturn]] void fail(std::string_view topic, const std::string& what) {
  throw PayloadError(std::string(topic.empty() ? "<no topic>" : topic.substr(0, 200)), what);
}

const json& field(std::string_view topic, const json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) fail(topic, std::string("expected a field \"") + name + "\"");
  return *it;
}

std::string text(std::string_view topic, const json& j, const char* name) {
  const json& v = field(topic, j, name);
  if (!v.is_string()) fail(topic, std::string("\"") + name + "\": expected a string");
  return v.get<std::string>();
}

/// The deepest nesting of arrays and objects in `text` (strings skipped), to refuse a payload that
/// would recurse deeply when it is dumped or destroyed.
int nesting(std::string_view text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

Message decode(std::string_view topic, std::string_view payload) {
  const auto t = parse_topic(topic);
  if (!t) fail(topic, "expected a topic kestrel/v1/<fleet>/<vehicle>/<kind>");
  if (payload.size() > kMaxPayloadBytes) fail(topic, "expected a payload of at most 256 KiB");
  if (nesting(payload) > kMaxNesting) fail(topic, "expected JSON nested at most " + std::to_string(kMaxNesting) + " deep");
  json j;
  try {
    j = json::parse(payload.begin(), payload.end());
  } catch (const json::parse_error& e) {
    fail(topic, "expected a JSON payload (byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception&) {  // e.g. a number too large for a double (fuzz/fleet found it)
    fail(topic, "expected a JSON payload with numbers a double can hold");
  }
  if (!j.is_object()) fail(topic, "expected a JSON object");
  const json& schema = field(topic, j, "schema");
  if (!schema.is_number_integer() || schema.get<long long>() != kSchemaVersion)
    fail(topic, "\"schema\": expected " + std::to_string(kSchemaVersion));
  Message m;
  m.kind = t->kind;
  if (text(topic, j, "kind") != kind_name(t->kind)) fail(topic, "\"kind\": expected the topic's kind");
  m.fleet = text(topic, j, "fleet");
  m.vehicle = text(topic, j, "vehicle");
  if (m.fleet != t->fleet || m.vehicle != t->vehicle) fail(topic, "\"fleet\"/\"vehicle\": expected the topic's");
  m.session = text(topic, j, "session");
  if (!valid_name(m.session)) fail(topic, "\"session\": expected 1-64 of [A-Za-z0-9_.-]");
  const json& seq = field(topic, j, "seq");
  if (!seq.is_number_unsigned() || seq.get<std::uint64_t>() == 0) fail(topic, "\"seq\": expected an integer >= 1");
  m.seq = seq.get<std::uint64_t>();
  const json& ts = field(topic, j, "t_s");
  if (!ts.is_number() || !std::isfinite(ts.get<double>())) fail(topic, "\"t_s\": expected a finite number");
  m.t_s = ts.get<double>();
  const json& data = field(topic, j, "data");
  if (!data.is_object()) fail(topic, "\"data\": expected an object");
  m.data = data.dump(-1, ' ', false, json::error_handler_t::replace);
  return m;
}

}  // namespace kestrel::fleet
