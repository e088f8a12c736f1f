// Parsing and formatting of command-protocol lines (see protocol.hpp).
#include "kestrel/kernel/server/protocol.hpp"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace kestrel::kernel::server {

namespace {
using nlohmann::json;

struct Reject {
  std::string msg;
};

std::optional<double> number(const json& o, const char* key, bool required, double lo, double hi) {
  auto it = o.find(key);
  if (it == o.end()) {
    if (required) throw Reject{std::string("missing field '") + key + "'"};
    return std::nullopt;
  }
  if (!it->is_number()) throw Reject{std::string("'") + key + "' must be a number"};
  double v = it->get<double>();
  if (!std::isfinite(v) || v < lo || v > hi) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "'%s' out of range [%g, %g]", key, lo, hi);
    throw Reject{buf};
  }
  return v;
}

void only(const json& o, std::initializer_list<const char*> allowed) {
  for (auto it = o.begin(); it != o.end(); ++it) {
    bool ok = it.key() == "id" || it.key() == "cmd";
    for (const char* a : allowed) ok = ok || it.key() == a;
    if (!ok) {
      std::string key = it.key().substr(0, 64);
      while (!key.empty() && (static_cast<unsigned char>(key.back()) & 0xC0) == 0x80) key.pop_back();  // UTF-8 tail
      if (!key.empty() && static_cast<unsigned char>(key.back()) >= 0xC0) key.pop_back();            // and its lead
      throw Reject{"unknown field '" + key + "'"};
    }
  }
}

/// Great-circle distance (spherical Earth, mean radius) plus the height difference: within 0.5 % of
/// the geodesic, enough for a limit.
double approx_distance_m(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  constexpr double kRad = 3.14159265358979323846 / 180, kEarth_m = 6371008.8;
  const double dlat = (b[0] - a[0]) * kRad, dlon = (b[1] - a[1]) * kRad;
  const double h = std::sin(dlat / 2) * std::sin(dlat / 2) +
                   std::cos(a[0] * kRad) * std::cos(b[0] * kRad) * std::sin(dlon / 2) * std::sin(dlon / 2);
  const double ground = 2 * kEarth_m * std::asin(std::min(1.0, std::sqrt(h)));
  return std::hypot(ground, b[2] - a[2]);
}

void parse_command(const json& o, Command& c) {
  const std::string& n = c.name;
  if (n == "takeoff") {
    only(o, {"alt_m"});
    c.alt_m = number(o, "alt_m", true, 0.5, kMaxAltitude_m);
  } else if (n == "goto") {
    only(o, {"lat", "lon", "alt_m", "speed_mps"});
    c.lat = number(o, "lat", true, -90, 90);
    c.lon = number(o, "lon", true, -180, 180);
    c.alt_m = number(o, "alt_m", true, 0.5, kMaxAltitude_m);
    c.speed_mps = number(o, "speed_mps", false, 0.1, kMaxSpeed_mps);
  } else if (n == "follow_path") {
    only(o, {"points", "speed_mps"});
    auto it = o.find("points");
    if (it == o.end()) throw Reject{"missing field 'points'"};
    if (!it->is_array() || it->size() < 1)
      throw Reject{"'points' must be an array of 1.." + std::to_string(kMaxPathPoints) + " [lat,lon,alt_m] triples"};
    if (it->size() > kMaxPathPoints)
      throw Reject{"too many points: " + std::to_string(it->size()) + " (limit " + std::to_string(kMaxPathPoints) + ")"};
    c.points.reserve(it->size());
    double length_m = 0;
    for (size_t i = 0; i < it->size(); ++i) {
      const json& p = (*it)[i];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        throw Reject{"points[" + std::to_string(i) + "] must be [lat,lon,alt_m]"};
      std::array<double, 3> v{p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
      if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]) || std::abs(v[0]) > 90 ||
          std::abs(v[1]) > 180 || v[2] < 0.5 || v[2] > kMaxAltitude_m)
        throw Reject{"points[" + std::to_string(i) + "] out of range (lat in [-90,90], lon in [-180,180], alt_m in [0.5,10000])"};
      if (!c.points.empty()) {
        length_m += approx_distance_m(c.points.back(), v);
        if (length_m > kMaxPathLength_m) {
          char buf[160];
          std::snprintf(buf, sizeof buf, "path too long: over %.0f km by points[%zu] (limit %.0f km)",
                        kMaxPathLength_m / 1000, i, kMaxPathLength_m / 1000);
          throw Reject{buf};
        }
      }
      c.points.push_back(v);
    }
    c.speed_mps = number(o, "speed_mps", false, 0.1, kMaxSpeed_mps);
  } else if (n == "land") {
    only(o, {"lat", "lon"});
    c.lat = number(o, "lat", false, -90, 90);
    c.lon = number(o, "lon", false, -180, 180);
    if (c.lat.has_value() != c.lon.has_value()) throw Reject{"'land' takes both 'lat' and 'lon' or neither"};
  } else if (n == "return_home") {
    only(o, {"speed_mps"});
    c.speed_mps = number(o, "speed_mps", false, 0.1, kMaxSpeed_mps);
  } else if (n == "set_ptu") {
    only(o, {"pan_deg", "tilt_deg"});
    c.pan_deg = number(o, "pan_deg", true, -360, 360);
    c.tilt_deg = number(o, "tilt_deg", true, -180, 180);
  } else if (n == "hover" || n == "abort") {
    only(o, {});
  } else if (n == "step") {
    only(o, {"seconds"});
    c.seconds = number(o, "seconds", true, 0.001, 3600);
  } else {
    throw Reject{"unknown command '" + n.substr(0, 64) + "'"};
  }
}
}  // namespace

ParsedLine parse_line(std::string_view line) {
  ParsedLine r;
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  if (line.size() > kMaxLineBytes) {
    r.error = "line too long";
    return r;
  }
  json o = json::parse(line.begin(), line.end(), nullptr, false);
  if (o.is_discarded()) {
    r.error = "malformed JSON";
    return r;
  }
  if (!o.is_object()) {
    r.error = "expected a JSON object";
    return r;
  }
  if (auto a = o.find("auth"); a != o.end()) {
    if (!a->is_string() || o.size() != 1) {
      r.error = "auth expects {\"auth\":\"TOKEN\"}";
      return r;
    }
    r.kind = ParsedLine::Kind::kAuth;
    r.token = a->get<std::string>();
    return r;
  }
  auto cmd = o.find("cmd");
  if (cmd == o.end() || !cmd->is_string()) {
    r.error = "expected a string field 'cmd'";
    return r;
  }
  std::string name = cmd->get<std::string>();
  if (name == "heartbeat") {
    if (o.size() != 1) r.error = "heartbeat expects {\"cmd\":\"heartbeat\"}";
    else r.kind = ParsedLine::Kind::kHeartbeat;
    return r;
  }
  if (name == "subscribe" || name == "unsubscribe") {
    try {
      if (name == "subscribe") {
        only(o, {"rate_hz"});
        r.rate_hz = *number(o, "rate_hz", true, 0.1, 50);
        r.kind = ParsedLine::Kind::kSubscribe;
      } else {
        only(o, {});
        r.kind = ParsedLine::Kind::kUnsubscribe;
      }
    } catch (const Reject& e) {
      r.kind = ParsedLine::Kind::kError;
      r.error = e.msg;
    }
    return r;
  }
  auto id = o.find("id");
  if (id == o.end() || !id->is_number_integer()) {
    r.error = "a command needs an integer 'id'";
    return r;
  }
  int64_t idv = id->is_number_unsigned() ? static_cast<int64_t>(std::min<uint64_t>(id->get<uint64_t>(), INT64_MAX))
                                         : id->get<int64_t>();
  r.id = idv;
  r.command.id = idv;
  r.command.name = name;
  try {
    parse_command(o, r.command);
    r.kind = ParsedLine::Kind::kCommand;
  } catch (const Reject& e) {
    r.kind = ParsedLine::Kind::kReject;
    r.error = e.msg;
  }
  return r;
}

std::string command_line(const Command& c) {
  nlohmann::ordered_json j;
  j["id"] = c.id;
  j["cmd"] = c.name;
  auto put = [&](const char* k, const std::optional<double>& v) {
    if (v) j[k] = *v;
  };
  put("alt_m", c.alt_m);
  put("lat", c.lat);
  put("lon", c.lon);
  put("speed_mps", c.speed_mps);
  put("pan_deg", c.pan_deg);
  put("tilt_deg", c.tilt_deg);
  put("seconds", c.seconds);
  if (c.name == "follow_path") {
    j["points"] = nlohmann::ordered_json::array();
    for (const auto& p : c.points) j["points"].push_back({p[0], p[1], p[2]});
  }
  if (c.name == "takeoff") j.erase("lat"), j.erase("lon");
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string reply_ok() { return R"({"ok":true})"; }

std::string reply_status(int64_t id, std::string_view status, std::string_view error) {
  nlohmann::ordered_json j;  // keys in the contract's order: id, status, error
  j["id"] = id;
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string reply_error(std::string_view error) {
  nlohmann::ordered_json j;
  j["status"] = "error";
  j["error"] = error;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string reply_not_ok(std::string_view error) {
  nlohmann::ordered_json j;
  j["ok"] = false;
  j["error"] = error;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string telemetry_line(const Telemetry& t) {
  // Values rounded to fixed decimals (mm, 1e-8 degree, 0.01 degree), so equal inputs give equal text
  // and the line stays short; the shortest round-trip form of each rounded number is printed.
  auto r = [](double v, double scale) { return std::round(v * scale) / scale; };
  nlohmann::ordered_json j;
  j["type"] = "telemetry";
  j["t"] = r(t.t_s, 1e3);
  j["lat"] = r(t.lat_deg, 1e8);
  j["lon"] = r(t.lon_deg, 1e8);
  j["alt_m"] = r(t.alt_m, 1e3);
  j["vn"] = r(t.vn, 1e3);
  j["ve"] = r(t.ve, 1e3);
  j["vd"] = r(t.vd, 1e3);
  j["roll_deg"] = r(t.roll_deg, 1e2);
  j["pitch_deg"] = r(t.pitch_deg, 1e2);
  j["yaw_deg"] = r(t.yaw_deg, 1e2);
  j["mode"] = t.mode;  // a chart state id (a user's chart): invalid UTF-8 is replaced, never thrown
  j["battery_pct"] = r(t.battery_pct, 1e2);
  j["on_ground"] = t.on_ground;
  j["pan_deg"] = r(t.pan_deg, 1e2);
  j["tilt_deg"] = r(t.tilt_deg, 1e2);
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace kestrel::kernel::server
