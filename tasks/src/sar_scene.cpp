// SCENE.json of a search-and-rescue mission: strict reading (every key known, every number finite),
// writing, conversion into the synthetic sensors' scene, and seeded random scenes.
#include "kestrel/tasks/sar_scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::tasks {

namespace {

using core::InputError;
using nlohmann::json;

/// Reads one object's fields, refusing keys it does not know and naming the item in every error.
class Item {
 public:
  Item(const json& j, std::string source, std::string where, std::set<std::string> keys)
      : j_(j), source_(std::move(source)), where_(std::move(where)) {
    if (!j.is_object()) fail("expected an object");
    for (const auto& [k, v] : j.items())
      if (!keys.count(k)) {
        std::string list;
        for (const auto& key : keys) list += (list.empty() ? "" : ", ") + key;
        throw InputError(source_, where_ + ": unknown key \"" + k + "\" (expected one of " + list + ")");
      }
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(source_, where_ + ": " + what); }
  [[noreturn]] void bad(const char* key, const std::string& what) const {
    throw InputError(source_, where_ + "." + key + ": " + what);
  }
  bool has(const char* key) const { return j_.contains(key); }
  double number(const char* key, std::optional<double> fallback = std::nullopt, double lo = -1e300,
                double hi = 1e300) const {
    if (!j_.contains(key)) {
      if (!fallback) fail(std::string("expected the key \"") + key + "\"");
      return *fallback;
    }
    const auto& v = j_.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw InputError(source_, where_ + "." + key + ": expected a finite number");
    const double d = v.get<double>();
    if (d < lo || d > hi) {
      std::ostringstream s;
      s << where_ << "." << key << ": expected a number in [" << lo << ", " << hi << "], got " << d;
      throw InputError(source_, s.str());
    }
    return d;
  }
  std::string choice(const char* key, std::initializer_list<const char*> options, const char* fallback) const {
    std::string list;
    for (const char* o : options) list += (list.empty() ? "" : "|") + std::string(o);
    if (!j_.contains(key)) {
      if (!fallback) fail(std::string("expected the key \"") + key + "\" (" + list + ")");
      return fallback;
    }
    const auto& v = j_.at(key);
    if (v.is_string())
      for (const char* o : options)
        if (v.get<std::string>() == o) return o;
    throw InputError(source_, where_ + "." + key + ": expected one of " + list + ", got " + v.dump());
  }
  const json& at(const char* key) const { return j_.at(key); }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string source_, where_;
};

void lat_lon(const Item& it, double& lat, double& lon) {
  lat = it.number("lat", std::nullopt, -90, 90);
  lon = it.number("lon", std::nullopt, -180, 180);
}

const json& array_of(const json& j, const char* key, const std::string& source) {
  static const json empty = json::array();
  if (!j.contains(key)) return empty;
  if (!j.at(key).is_array()) throw InputError(source, std::string(key) + ": expected an array");
  return j.at(key);
}

}  // namespace

SarScene parse_sar_scene(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    // NaN / Infinity are not JSON: nlohmann reports them as a syntax error at their byte.
    int line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) text[i] == '\n' ? (++line, col = 1) : ++col;
    throw InputError(source, line, col, std::string("invalid JSON (") + e.what() + "; NaN and Infinity are not JSON)");
  }
  SarScene s;
  s.source = source;
  const Item top(j, source, "scene", {"origin", "bodies", "distractors", "pads", "ground", "wind", "noise"});
  if (!top.has("origin")) top.fail("expected the key \"origin\" {\"lat\", \"lon\", \"alt_m\"}");
  const Item origin(top.at("origin"), source, "origin", {"lat", "lon", "alt_m"});
  lat_lon(origin, s.origin.lat_deg, s.origin.lon_deg);
  s.origin.alt_m = origin.number("alt_m", 0.0, -500, 9000);
  const gis::LocalFrame frame(s.origin);
  auto near_origin = [&](const Item& it, double lat, double lon) {
    const auto e = frame.to_enu(gis::LatLonAlt{lat, lon, s.origin.alt_m});
    if (std::hypot(e.e_m, e.n_m) > 5000) it.fail("expected a position within 5 km of the origin");
  };

  const json& bodies = array_of(j, "bodies", source);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const Item it(bodies[i], source, "bodies[" + std::to_string(i) + "]",
                  {"lat", "lon", "heading_deg", "kind", "temperature_c", "pose"});
    SarBody b;
    lat_lon(it, b.lat_deg, b.lon_deg);
    near_origin(it, b.lat_deg, b.lon_deg);
    b.heading_deg = it.number("heading_deg", 0.0, -360, 360);
    b.dummy = it.choice("kind", {"person", "dummy"}, "person") == std::string("dummy");
    b.temperature_c = it.number("temperature_c", b.dummy ? 24.0 : 34.0, -40, 60);
    b.standing = it.choice("pose", {"lying", "standing"}, "lying") == std::string("standing");
    s.bodies.push_back(b);
  }
  const json& distractors = array_of(j, "distractors", source);
  for (std::size_t i = 0; i < distractors.size(); ++i) {
    const Item it(distractors[i], source, "distractors[" + std::to_string(i) + "]",
                  {"kind", "lat", "lon", "heading_deg", "size_m", "temperature_c"});
    SarDistractor d;
    d.car = it.choice("kind", {"car", "warm_patch"}, nullptr) == std::string("car");
    lat_lon(it, d.lat_deg, d.lon_deg);
    near_origin(it, d.lat_deg, d.lon_deg);
    d.heading_deg = it.number("heading_deg", 0.0, -360, 360);
    if (!d.car) d.length_m = d.width_m = 1.6, d.temperature_c = 33;
    if (it.has("size_m")) {
      const json& sz = it.at("size_m");
      if (!sz.is_array() || sz.size() != 2 || !sz[0].is_number() || !sz[1].is_number() ||
          !std::isfinite(sz[0].get<double>()) || !std::isfinite(sz[1].get<double>()) || !(sz[0].get<double>() > 0) ||
          !(sz[1].get<double>() > 0) || sz[0].get<double>() > 30 || sz[1].get<double>() > 30)
        it.bad("size_m", "expected [length, width], two numbers in (0, 30] metres");
      d.length_m = sz[0].get<double>(), d.width_m = sz[1].get<double>();
    }
    d.temperature_c = it.number("temperature_c", d.temperature_c, -40, 150);
    s.distractors.push_back(d);
  }
  const json& pads = array_of(j, "pads", source);
  std::set<int> uavs;
  for (std::size_t i = 0; i < pads.size(); ++i) {
    const Item it(pads[i], source, "pads[" + std::to_string(i) + "]", {"uav", "lat", "lon", "marker_id", "size_m"});
    SarPad p;
    const double uav = it.number("uav", static_cast<double>(i), 0, 63);
    if (uav != std::floor(uav)) it.bad("uav", "expected a whole number");
    p.uav = static_cast<int>(uav);
    if (!uavs.insert(p.uav).second) it.bad("uav", "expected one pad per UAV, UAV " + std::to_string(p.uav) + " has two");
    lat_lon(it, p.lat_deg, p.lon_deg);
    near_origin(it, p.lat_deg, p.lon_deg);
    const double id = it.number("marker_id", static_cast<double>(p.uav), 0, 49);
    if (id != std::floor(id)) it.bad("marker_id", "expected a whole number (ArUco DICT_4X4_50: 0..49)");
    p.marker_id = static_cast<int>(id);
    p.size_m = it.number("size_m", 2.0, 0.5, 10);
    s.pads.push_back(p);
  }
  std::sort(s.pads.begin(), s.pads.end(), [](const SarPad& a, const SarPad& b) { return a.uav < b.uav; });
  if (top.has("ground")) {
    const Item g(top.at("ground"), source, "ground", {"texture", "seed"});
    s.ground_texture = g.choice("texture", {"grass"}, "grass");
    const double seed = g.number("seed", 1.0, 0, 4294967295.0);
    if (seed != std::floor(seed)) g.bad("seed", "expected a whole number");
    s.ground_seed = static_cast<std::uint64_t>(seed);
  }
  if (top.has("wind")) {
    const Item w(top.at("wind"), source, "wind", {"speed_mps", "dir_deg"});
    s.wind_speed_mps = w.number("speed_mps", 0.0, 0, 15);
    s.wind_dir_deg = w.number("dir_deg", 0.0, -360, 360);
  }
  s.thesis_noise = top.choice("noise", {"thesis", "none"}, "thesis") == std::string("thesis");
  return s;
}

SarScene read_sar_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_sar_scene(ss.str(), path);
}

std::string sar_scene_json(const SarScene& s) {
  nlohmann::ordered_json j;
  j["origin"] = {{"lat", s.origin.lat_deg}, {"lon", s.origin.lon_deg}, {"alt_m", s.origin.alt_m}};
  j["bodies"] = nlohmann::ordered_json::array();
  for (const auto& b : s.bodies)
    j["bodies"].push_back({{"lat", b.lat_deg}, {"lon", b.lon_deg}, {"heading_deg", b.heading_deg},
                           {"kind", b.dummy ? "dummy" : "person"}, {"temperature_c", b.temperature_c},
                           {"pose", b.standing ? "standing" : "lying"}});
  j["distractors"] = nlohmann::ordered_json::array();
  for (const auto& d : s.distractors)
    j["distractors"].push_back({{"kind", d.car ? "car" : "warm_patch"}, {"lat", d.lat_deg}, {"lon", d.lon_deg},
                                {"heading_deg", d.heading_deg}, {"size_m", {d.length_m, d.width_m}},
                                {"temperature_c", d.temperature_c}});
  j["pads"] = nlohmann::ordered_json::array();
  for (const auto& p : s.pads)
    j["pads"].push_back({{"uav", p.uav}, {"lat", p.lat_deg}, {"lon", p.lon_deg}, {"marker_id", p.marker_id},
                         {"size_m", p.size_m}});
  j["ground"] = {{"texture", s.ground_texture}, {"seed", s.ground_seed}};
  j["wind"] = {{"speed_mps", s.wind_speed_mps}, {"dir_deg", s.wind_dir_deg}};
  j["noise"] = s.thesis_noise ? "thesis" : "none";
  return j.dump(2) + "\n";
}

const SarPad& pad_of(const SarScene& scene, int uav) {
  for (const auto& p : scene.pads)
    if (p.uav == uav) return p;
  throw InputError(scene.source, "pads: expected a pad for UAV " + std::to_string(uav) + " (the scene has " +
                                     std::to_string(scene.pads.size()) + " pad" + (scene.pads.size() == 1 ? "" : "s") +
                                     "; UAV i takes off from and lands on the pad with \"uav\": i)");
}

vision::Scene to_render_scene(const SarScene& s, double half_extent_m) {
  vision::Scene r;
  r.origin = s.origin;
  r.seed = s.ground_seed;
  r.half_extent_m = half_extent_m;
  r.ground_res_m = std::max(0.1, 2 * half_extent_m / 4000);
  const gis::LocalFrame frame(s.origin);
  auto place = [&](vision::SceneObject& o, double lat, double lon) {
    const auto e = frame.to_enu(gis::LatLonAlt{lat, lon, s.origin.alt_m});
    o.e_m = e.e_m, o.n_m = e.n_m;
  };
  for (const auto& b : s.bodies) {
    vision::SceneObject o;
    o.kind = b.dummy ? vision::ObjectKind::Dummy : vision::ObjectKind::Person;
    place(o, b.lat_deg, b.lon_deg);
    o.heading_deg = b.heading_deg, o.standing = b.standing, o.temperature_c = b.temperature_c;
    if (b.dummy) o.colour_bgr = {90, 120, 150};
    r.objects.push_back(o);
  }
  for (const auto& d : s.distractors) {
    vision::SceneObject o;
    o.kind = d.car ? vision::ObjectKind::Car : vision::ObjectKind::WarmPatch;
    place(o, d.lat_deg, d.lon_deg);
    o.heading_deg = d.heading_deg, o.temperature_c = d.temperature_c;
    o.size_m = d.car ? d.length_m : std::max(d.length_m, d.width_m);
    o.colour_bgr = d.car ? cv::Vec3b{40, 40, 170} : cv::Vec3b{60, 80, 100};
    r.objects.push_back(o);
  }
  for (const auto& p : s.pads) {
    vision::SceneObject o;
    o.kind = vision::ObjectKind::LandingPad;
    place(o, p.lat_deg, p.lon_deg);
    o.size_m = p.size_m, o.marker_id = p.marker_id, o.temperature_c = r.ground_temperature_c + 6;
    r.objects.push_back(o);
  }
  return r;
}

SarScene random_sar_scene(std::uint64_t seed, const RandomSceneOptions& o) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 15);
  std::uniform_real_distribution<double> u01(0, 1);
  SarScene s;
  s.source = "random scene " + std::to_string(seed);
  s.origin = {58.40072, 15.52206, 0};  // the middle of tasks::default_area()
  s.ground_seed = seed;
  s.thesis_noise = o.thesis_noise;
  const gis::LocalFrame frame(s.origin);
  std::vector<std::pair<double, double>> taken;
  auto spot = [&](double& lat, double& lon) {
    for (int attempt = 0;; ++attempt) {
      const double e = (u01(rng) - 0.5) * (o.width_m - 12), n = (u01(rng) - 0.5) * (o.height_m - 12);
      bool free = true;
      for (const auto& [te, tn] : taken) free = free && std::hypot(te - e, tn - n) >= 8;
      if (free || attempt > 1000) {
        taken.emplace_back(e, n);
        const auto g = frame.to_geodetic(gis::Enu{e, n, 0});
        lat = g.lat_deg, lon = g.lon_deg;
        return;
      }
    }
  };
  for (int i = 0; i < o.bodies; ++i) {
    SarBody b;
    spot(b.lat_deg, b.lon_deg);
    b.heading_deg = std::floor(u01(rng) * 360);
    b.dummy = u01(rng) < 0.3;
    b.standing = !b.dummy && u01(rng) < o.standing_fraction;
    b.temperature_c = b.dummy ? 22 + 4 * u01(rng) : 32 + 3 * u01(rng);
    s.bodies.push_back(b);
  }
  const int nd = o.min_distractors + static_cast<int>(u01(rng) * (o.max_distractors - o.min_distractors + 1));
  for (int i = 0; i < std::min(nd, o.max_distractors); ++i) {
    SarDistractor d;
    d.car = u01(rng) < 0.5;
    spot(d.lat_deg, d.lon_deg);
    d.heading_deg = std::floor(u01(rng) * 360);
    if (d.car) {
      d.length_m = 4.2 + u01(rng), d.width_m = 1.8, d.temperature_c = 50 + 30 * u01(rng);
    } else {
      d.length_m = d.width_m = 1.2 + 1.3 * u01(rng), d.temperature_c = 30 + 5 * u01(rng);
    }
    s.distractors.push_back(d);
  }
  for (int i = 0; i < o.uavs; ++i) {
    SarPad p;
    p.uav = i, p.marker_id = i;
    const auto g = frame.to_geodetic(gis::Enu{(i - (o.uavs - 1) / 2.0) * 30.0, -o.height_m / 2 - 40, 0});
    p.lat_deg = g.lat_deg, p.lon_deg = g.lon_deg;
    s.pads.push_back(p);
  }
  s.wind_speed_mps = std::round(40 * u01(rng)) / 10;  // 0-4 m/s from anywhere
  s.wind_dir_deg = std::floor(360 * u01(rng));
  return s;
}

}  // namespace kestrel::tasks
