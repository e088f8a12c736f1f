// The `track` kind's data (track.hpp): encoded by a tracking vehicle, checked by every subscriber.
#include "kestrel/fleet/track.hpp"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace kestrel::fleet {

using nlohmann::json;

namespace {

/// What is wrong with `fix`, or empty.
std::string problem(const TrackFix& f) {
  if (!std::isfinite(f.t_s)) return "\"t\": expected a finite number";
  if (f.track_id.empty() || f.track_id.size() > 64) return "\"track_id\": expected 1-64 bytes";
  for (unsigned char c : f.track_id)
    if (c < 0x20 || c == 0x7f || c == ',' || c == '"') return "\"track_id\": expected no control character, comma or quote";
  if (!(f.lat_deg >= -90 && f.lat_deg <= 90)) return "\"lat\": expected a number in [-90, 90]";
  if (!(f.lon_deg >= -180 && f.lon_deg <= 180)) return "\"lon\": expected a number in [-180, 180]";
  if (f.cov_ne_m2) {
    for (double v : *f.cov_ne_m2)
      if (!std::isfinite(v)) return "\"cov_ne_m2\": expected finite numbers";
    if ((*f.cov_ne_m2)[0] < 0 || (*f.cov_ne_m2)[2] < 0) return "\"cov_ne_m2\": expected [nn, ne, ee] with nn, ee >= 0";
  }
  return {};
}

double number(const std::string& topic, const json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end() || !it->is_number()) throw PayloadError(topic, std::string("\"") + name + "\": expected a number");
  return it->get<double>();
}

}  // namespace

std::string track_data(const TrackFix& f) {
  if (const std::string p = problem(f); !p.empty()) throw std::invalid_argument("track fix: " + p);
  nlohmann::ordered_json j;
  j["t"] = f.t_s;
  j["track_id"] = f.track_id;
  j["lat"] = f.lat_deg;
  j["lon"] = f.lon_deg;
  if (f.cov_ne_m2) j["cov_ne_m2"] = *f.cov_ne_m2;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

TrackFix decode_track(const Message& m) {
  const std::string topic = valid_name(m.fleet) && valid_name(m.vehicle) ? topic_string({m.fleet, m.vehicle, m.kind}) : "<track>";
  if (m.kind != Kind::track) throw PayloadError(topic, "expected a track message");
  const json j = json::parse(m.data, nullptr, false);
  if (!j.is_object()) throw PayloadError(topic, "\"data\": expected an object");
  TrackFix f;
  f.t_s = number(topic, j, "t");
  const auto id = j.find("track_id");
  if (id == j.end() || !id->is_string()) throw PayloadError(topic, "\"track_id\": expected a string");
  f.track_id = id->get<std::string>();
  f.lat_deg = number(topic, j, "lat");
  f.lon_deg = number(topic, j, "lon");
  if (const auto c = j.find("cov_ne_m2"); c != j.end()) {
    if (!c->is_array() || c->size() != 3) throw PayloadError(topic, "\"cov_ne_m2\": expected [nn, ne, ee]");
    std::array<double, 3> cov{};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(*c)[i].is_number()) throw PayloadError(topic, "\"cov_ne_m2\": expected numbers");
      cov[i] = (*c)[i].get<double>();
    }
    f.cov_ne_m2 = cov;
  }
  if (const std::string p = problem(f); !p.empty()) throw PayloadError(topic, p);
  return f;
}

}  // namespace kestrel::fleet
