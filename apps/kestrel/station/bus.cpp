// The station's view of the fleet bus (bus.hpp): every message kind turned into what the page shows,
// within the caps; and the subscriber and feeder threads around it.
#include "bus.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "kestrel/core/input_error.hpp"
#include "kestrel/fleet/subscriber.hpp"
#include "replay.hpp"

namespace kestrel::station {

using nlohmann::json;

std::string clip(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  std::size_t cut = n;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // not inside a sequence
  return s.substr(0, cut) + "\xE2\x80\xA6";
}

namespace {

std::string topic_of(const fleet::Message& m) {
  return std::string(fleet::kTopicRoot) + "/" + m.fleet + "/" + m.vehicle + "/" + std::string(fleet::kind_name(m.kind));
}

[[noreturn]] void bad(const std::string& topic, const std::string& what) { throw core::InputError(topic, what); }

/// A finite number field, or nullopt when absent or null; anything else is an error.
std::optional<double> number(const json& d, const char* name, const std::string& topic) {
  const auto it = d.find(name);
  if (it == d.end() || it->is_null()) return std::nullopt;
  if (!it->is_number() || !std::isfinite(it->get<double>())) bad(topic, std::string("data.") + name + ": expected a finite number");
  return it->get<double>();
}

std::optional<std::string> string(const json& d, const char* name, const std::string& topic) {
  const auto it = d.find(name);
  if (it == d.end() || it->is_null()) return std::nullopt;
  if (!it->is_string()) bad(topic, std::string("data.") + name + ": expected a string");
  return clip(it->get<std::string>());
}

/// lat and lon in degrees, both or neither (`required`: both).
std::optional<std::array<double, 2>> place(const json& d, const std::string& topic, bool required) {
  const auto lat = number(d, "lat", topic), lon = number(d, "lon", topic);
  if (!lat && !lon && !required) return std::nullopt;
  if (!lat || *lat < -90 || *lat > 90) bad(topic, "data.lat: expected a latitude in degrees");
  if (!lon || *lon < -180 || *lon > 180) bad(topic, "data.lon: expected a longitude in degrees");
  return std::array<double, 2>{*lat, *lon};
}

double metres(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  const double dn = (a[0] - b[0]) * 111320.0, de = (a[1] - b[1]) * 111320.0 * std::cos(a[0] * M_PI / 180);
  return std::hypot(dn, de);
}

/// "overtaker: car 2 (tracks 2, 3)", "road: main": a traffic event's parameter, for the page.
std::string involved(const std::string& key, const json& v) {
  std::string s = clip(key, 32) + ": ";
  if (v.is_object() && v.contains("car") && v["car"].is_string()) {
    s += "car " + clip(v["car"].get<std::string>(), 64);
    if (v.contains("tracks") && v["tracks"].is_array() && !v["tracks"].empty()) {
      std::string t;
      for (std::size_t i = 0; i < v["tracks"].size() && i < 8; ++i)
        t += (i ? ", " : "") + (v["tracks"][i].is_string() ? clip(v["tracks"][i].get<std::string>(), 64) : clip(v["tracks"][i].dump(), 64));
      s += " (track" + std::string(v["tracks"].size() > 1 ? "s " : " ") + t + (v["tracks"].size() > 8 ? ", …" : "") + ")";
    }
  } else if (v.is_string()) {
    s += v.get<std::string>();
  } else {
    s += v.dump(-1, ' ', false, json::error_handler_t::replace);
  }
  return clip(s);
}

}  // namespace

BusPicture::Vehicle& BusPicture::vehicle_of(const fleet::Message& m, double wall_ms) {
  const std::string key = m.fleet + "/" + m.vehicle;
  auto it = vehicles_.find(key);
  if (it == vehicles_.end()) {
    if (vehicles_.size() >= kMaxBusVehicles) {  // forget the one heard from longest ago
      auto oldest = std::min_element(vehicles_.begin(), vehicles_.end(),
                                     [](const auto& a, const auto& b) { return a.second.heard_ms < b.second.heard_ms; });
      vehicles_.erase(oldest);
      ++forgotten_;
    }
    it = vehicles_.emplace(key, Vehicle{}).first;
    it->second.fleet = m.fleet;
    it->second.vehicle = m.vehicle;
    it->second.session = m.session;
  }
  Vehicle& v = it->second;
  if (v.session != m.session && !m.retained) {  // a new run of the vehicle: a new trail and chart
    v.session = m.session;
    v.trail.clear();
    v.fresh.clear();
    v.spacing_m = 1;
    v.configuration.clear();
    v.event.clear();
  }
  v.heard_ms = wall_ms;
  ++v.messages;
  dirty_ = true;
  return v;
}

json BusPicture::pose_of(const json& d, const std::string& topic) {
  const auto p = *place(d, topic, true);
  const auto alt = number(d, "alt_m", topic), yaw = number(d, "yaw_deg", topic);
  std::optional<double> speed;
  if (const auto it = d.find("vel_ned_mps"); it != d.end() && !it->is_null()) {
    if (!it->is_array() || it->size() != 3 || !(*it)[0].is_number() || !(*it)[1].is_number())
      bad(topic, "data.vel_ned_mps: expected [north, east, down] in m/s");
    speed = std::hypot((*it)[0].get<double>(), (*it)[1].get<double>());
    if (!std::isfinite(*speed)) bad(topic, "data.vel_ned_mps: expected finite numbers");
  }
  const auto mode = string(d, "mode", topic);
  const auto on_ground = d.find("on_ground");
  if (on_ground != d.end() && !on_ground->is_boolean() && !on_ground->is_null()) bad(topic, "data.on_ground: expected true or false");
  return {{"lat", p[0]}, {"lon", p[1]}, {"alt", alt ? json(*alt) : json(nullptr)}, {"yaw", yaw ? json(*yaw) : json(nullptr)},
          {"speed", speed ? json(*speed) : json(nullptr)},
          {"on_ground", on_ground != d.end() && on_ground->is_boolean() ? json(on_ground->get<bool>()) : json(nullptr)},
          {"mode", mode ? json(*mode) : json(nullptr)}};
}

void BusPicture::position(Vehicle& v, const json& pose) {
  const std::array<double, 2> p{pose["lat"].get<double>(), pose["lon"].get<double>()};
  if (pose["mode"].is_string()) v.mode = pose["mode"].get<std::string>();
  v.pose = pose;
  v.pose.erase("mode");
  if (v.trail.empty() || metres(v.trail.back(), p) >= v.spacing_m) {
    if (v.trail.size() >= kMaxBusTrail) {  // thin: every other point goes, the spacing doubles
      std::size_t k = 0;
      for (std::size_t i = 0; i < v.trail.size(); i += 2) v.trail[k++] = v.trail[i];
      v.trail.resize(k);
      v.spacing_m *= 2;
    }
    v.trail.push_back(p);
    v.fresh.push_back(p);
    if (v.fresh.size() > kMaxBusTrail) v.fresh.erase(v.fresh.begin());
  }
}

json BusPicture::event(Vehicle& v, json e, double wall_ms) {
  e["type"] = "event";
  e["source"] = "bus";
  e["uav"] = v.fleet + "/" + v.vehicle;
  e["fleet"] = v.fleet;
  e["vehicle"] = v.vehicle;
  e["wall_ms"] = wall_ms;
  events_.push_back(e);
  if (events_.size() > kMaxBusEvents) {
    events_.pop_front();
    ++events_dropped_;
  }
  return e;
}

std::vector<json> BusPicture::apply(const fleet::Message& m, double wall_ms) {
  const std::string topic = topic_of(m);
  const json d = json::parse(m.data, nullptr, false);
  if (!d.is_object()) bad(topic, "data: expected an object");
  std::vector<json> out;
  switch (m.kind) {
    case fleet::Kind::telemetry:
    case fleet::Kind::state: {
      const json pose = pose_of(d, topic);  // checked before the vehicle is created
      Vehicle& v = vehicle_of(m, wall_ms);
      position(v, pose);
      v.t_s = m.t_s;
      break;
    }
    case fleet::Kind::transition: {
      const auto c = d.find("configuration");
      if (c == d.end() || !c->is_array()) bad(topic, "data.configuration: expected an array of state names");
      std::vector<std::string> states;
      for (const auto& s : *c) {
        if (!s.is_string()) bad(topic, "data.configuration: expected an array of state names");
        if (states.size() < kMaxBusStates) states.push_back(clip(s.get<std::string>()));
      }
      const auto ev = string(d, "event", topic);
      Vehicle& v = vehicle_of(m, wall_ms);
      v.configuration = std::move(states);
      v.event = ev.value_or("");
      v.t_s = m.t_s;
      break;
    }
    case fleet::Kind::saliency: {
      const auto kind = string(d, "event", topic);
      if (kind != "body_confirmed" && kind != "body_withdrawn") bad(topic, "data.event: expected body_confirmed or body_withdrawn");
      const auto id = d.find("id");
      if (id == d.end() || !id->is_number_integer()) bad(topic, "data.id: expected the body's integer id");
      const auto p = place(d, topic, *kind == "body_confirmed");
      const auto certainty = number(d, "certainty", topic);
      const auto cls = string(d, "class", topic);
      const auto t = number(d, "t", topic);
      Vehicle& v = vehicle_of(m, wall_ms);
      json e = {{"kind", *kind}, {"t", t.value_or(m.t_s)}, {"id", id->get<long long>()}, {"class", cls ? json(*cls) : json(nullptr)},
                {"certainty", certainty ? json(*certainty) : json(nullptr)}};
      if (p) {
        e["lat"] = (*p)[0];
        e["lon"] = (*p)[1];
      }
      e = event(v, std::move(e), wall_ms);
      const std::string key = v.fleet + "/" + v.vehicle + "-" + std::to_string(id->get<long long>());
      if (!bodies_.count(key)) {
        body_order_.push_back(key);
        if (body_order_.size() > kMaxBusBodies) {
          bodies_.erase(body_order_.front());
          body_order_.pop_front();
          ++bodies_dropped_;
        }
      }
      const bool was = bodies_.count(key) && bodies_[key].value("kind", "") == "body_confirmed";
      bodies_[key] = e;
      if (*kind == "body_confirmed" && !was) ++v.bodies;
      if (*kind == "body_withdrawn" && was && v.bodies) --v.bodies;
      out.push_back(std::move(e));
      break;
    }
    case fleet::Kind::event: {
      const auto type = string(d, "type", topic);
      if (!type) bad(topic, "data.type: expected the event's type");
      const auto p = place(d, topic, false);
      const auto t = number(d, "t", topic), t0 = number(d, "t_start", topic), t1 = number(d, "t_end", topic);
      json inv = json::array();
      for (const auto& [k, val] : d.items()) {
        if (k == "type" || k == "t" || k == "t_start" || k == "t_end" || k == "lat" || k == "lon" || k == "because") continue;
        if (inv.size() == kMaxBusInvolved) {
          inv.push_back("…");
          break;
        }
        inv.push_back(involved(k, val));
      }
      Vehicle& v = vehicle_of(m, wall_ms);
      ++v.traffic;
      json e = {{"kind", "traffic"}, {"t", t ? *t : t1 ? *t1 : t0 ? *t0 : m.t_s}, {"traffic_type", *type}, {"involved", inv},
                {"t_start", t0 ? json(*t0) : json(nullptr)}, {"t_end", t1 ? json(*t1) : json(nullptr)}};
      e["lat"] = p ? json((*p)[0]) : json(nullptr);
      e["lon"] = p ? json((*p)[1]) : json(nullptr);
      out.push_back(event(v, std::move(e), wall_ms));
      break;
    }
    case fleet::Kind::status: {
      const auto on = d.find("online");
      if (on == d.end() || !on->is_boolean()) bad(topic, "data.online: expected true or false");
      const auto will = d.find("will");
      const std::string status = on->get<bool>() ? "online" : will != d.end() && will->is_boolean() && will->get<bool>() ? "lost" : "offline";
      Vehicle& v = vehicle_of(m, wall_ms);
      if (v.status == status) break;  // the retained copy again, after a reconnection
      v.status = status;
      out.push_back(event(v, {{"kind", "bus_status"}, {"t", m.t_s}, {"status", status}, {"retained", m.retained}}, wall_ms));
      break;
    }
    default:
      break;  // a kind the station does not show (a newer publisher's): ignored
  }
  return out;
}

json BusPicture::entry(const Vehicle& v) const {
  json e = v.pose;
  if (!e.contains("lat")) e = {{"lat", nullptr}, {"lon", nullptr}, {"alt", nullptr}, {"yaw", nullptr}, {"speed", nullptr}, {"on_ground", nullptr}};
  e["source"] = "bus";
  e["id"] = v.fleet + "/" + v.vehicle;
  e["fleet"] = v.fleet;
  e["vehicle"] = v.vehicle;
  e["session"] = v.session;
  e["status"] = v.status;
  e["mode"] = v.mode;
  e["configuration"] = v.configuration;
  e["event"] = v.event;
  e["t"] = v.t_s;
  e["messages"] = v.messages;
  e["bodies"] = v.bodies;
  e["traffic_events"] = v.traffic;
  e["heard_ms"] = v.heard_ms;
  return e;
}

json BusPicture::vehicles(bool trails) const {
  json a = json::array();
  for (const auto& [key, v] : vehicles_) {
    a.push_back(entry(v));
    if (trails) a.back()["trail"] = v.trail;
  }
  return a;
}

json BusPicture::take_feed(double wall_ms) {
  json a = json::array();
  for (auto& [key, v] : vehicles_) {
    a.push_back(entry(v));
    a.back()["trail"] = std::exchange(v.fresh, {});
  }
  dirty_ = false;
  return {{"type", "fleet"}, {"wall_ms", wall_ms}, {"vehicles", std::move(a)}, {"counters", counters()}};
}

json BusPicture::bodies() const {
  json a = json::array();
  for (const auto& [k, b] : bodies_) a.push_back(b);
  return a;
}

json BusPicture::counters() const {
  return {{"vehicles", vehicles_.size()}, {"vehicles_forgotten", forgotten_}, {"events_dropped", events_dropped_},
          {"bodies_dropped", bodies_dropped_}};
}

// ---- the live part ----

Bus::Bus(Station& station, const StationConfig& cfg) : station_(station), cfg_(cfg) {
  fleet::SubscriberOptions o;
  o.broker = fleet::parse_broker(cfg.mqtt, "--mqtt");
  o.fleet = cfg.fleet;
  o.client_id = cfg.mqtt_client_id;
  fleet::SubscriberCallbacks cb;
  cb.message = [this](const fleet::Message& m) {
    std::vector<json> events;
    {
      std::lock_guard lock(m_);
      events = picture_.apply(m, cfg_.wall_ms());  // throws for bad data: the subscriber counts it as malformed
    }
    cv_.notify_one();
    for (auto& e : events) station_.publish(std::make_shared<const std::string>(json_text(e)), false);
  };
  cb.malformed = [this](const fleet::PayloadError& e) {
    std::lock_guard lock(m_);
    ++malformed_;
    last_malformed_ = clip(e.what(), 300);
  };
  cb.connection = [this](bool) {
    {
      std::lock_guard lock(m_);
      picture_.touch();
    }
    cv_.notify_one();
  };
  sub_ = std::make_unique<fleet::Subscriber>(std::move(o), std::move(cb));
  feeder_ = std::thread([this] { feed(); });
}

Bus::~Bus() {
  if (sub_) sub_->stop();
  {
    std::lock_guard lock(m_);
    stop_ = true;
  }
  cv_.notify_one();
  if (feeder_.joinable()) feeder_.join();
}

void Bus::feed() {
  for (;;) {
    json m;
    {
      std::unique_lock lock(m_);
      cv_.wait(lock, [this] { return stop_ || picture_.dirty(); });
      if (stop_) return;
      m = picture_.take_feed(cfg_.wall_ms());
      m["counters"]["malformed"] = malformed_;
    }
    if (sub_) m["connected"] = sub_->stats().connected;
    station_.publish(std::make_shared<const std::string>(json_text(m)), true);
    if (cfg_.publish_interval_s > 0) cfg_.sleep_s(cfg_.publish_interval_s);  // what comes meanwhile goes in one message
  }
}

void Bus::add_to(json& state, bool snapshot) const {
  const auto st = sub_ ? sub_->stats() : fleet::SubscriberStats{};
  std::lock_guard lock(m_);
  for (auto& v : picture_.vehicles(snapshot)) state["uavs"].push_back(std::move(v));
  for (const auto& e : picture_.events()) state["events"].push_back(e);
  for (auto& b : picture_.bodies()) state["bodies"].push_back(std::move(b));
  json f = picture_.counters();
  f["broker"] = cfg_.mqtt;
  f["fleet"] = cfg_.fleet;
  f["connected"] = st.connected;
  f["connects"] = st.connects;
  f["received"] = st.received;
  f["delivered"] = st.delivered;
  f["duplicates"] = st.duplicates;
  f["malformed"] = malformed_;
  f["last_malformed"] = last_malformed_;
  state["fleet"] = std::move(f);
}

}  // namespace kestrel::station
