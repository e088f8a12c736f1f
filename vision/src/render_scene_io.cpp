// The scene file of the synthetic sensors (JSON, read with nlohmann-json): origin, seed, ground,
// objects and roads. Every bad field is a core::InputError naming the file, the object and the field.
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::vision {

namespace {

using core::InputError;
using nlohmann::json;

double number(const json& j, const char* key, double fallback, const std::string& source, const std::string& where) {
  if (!j.contains(key)) return fallback;
  const auto& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw InputError(source, where + ": field '" + key + "' must be a finite number");
  return v.get<double>();
}

ObjectKind kind_of(const std::string& s, const std::string& source, const std::string& where) {
  if (s == "person") return ObjectKind::Person;
  if (s == "dummy") return ObjectKind::Dummy;
  if (s == "car") return ObjectKind::Car;
  if (s == "warm_patch") return ObjectKind::WarmPatch;
  if (s == "landing_pad") return ObjectKind::LandingPad;
  throw InputError(source, where + ": field 'kind' must be person, dummy, car, warm_patch or landing_pad, got '" + s + "'");
}

/// Typical temperatures and sizes by kind (a clothed person outdoors peaks near 34 C).
void defaults(SceneObject& o, const Scene& scene) {
  switch (o.kind) {
    case ObjectKind::Person: o.temperature_c = 34; break;
    case ObjectKind::Dummy: o.temperature_c = scene.ground_temperature_c + 9; o.colour_bgr = {90, 120, 150}; break;
    case ObjectKind::Car: o.temperature_c = 65; o.colour_bgr = {40, 40, 170}; break;
    case ObjectKind::WarmPatch: o.temperature_c = 33; o.size_m = 1.6; o.colour_bgr = {60, 80, 100}; break;
    case ObjectKind::LandingPad: o.temperature_c = scene.ground_temperature_c + 6; o.size_m = 2.0; break;
  }
}

}  // namespace

Scene parse_scene_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(source, 0, 0, std::string("not valid JSON (") + e.what() + ")");
  } catch (const json::exception& e) {  // a number beyond double's range (406), say
    throw InputError(source, 0, 0, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(source, "a JSON object with origin, objects, roads");
  Scene s;
  if (!j.contains("origin") || !j["origin"].is_array() || j["origin"].size() != 3)
    throw InputError(source, "field 'origin' must be [lat, lon, alt]");
  for (const auto& v : j["origin"])
    if (!v.is_number()) throw InputError(source, "field 'origin' must be [lat, lon, alt] numbers");
  s.origin = {j["origin"][0].get<double>(), j["origin"][1].get<double>(), j["origin"][2].get<double>()};
  if (!gis::is_valid(s.origin)) throw InputError(source, "field 'origin': latitude in [-90, 90], longitude in [-180, 180]");
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned()) throw InputError(source, "field 'seed' must be a non-negative integer");
    s.seed = j["seed"].get<std::uint64_t>();
  }
  s.half_extent_m = number(j, "half_extent_m", s.half_extent_m, source, "scene");
  s.ground_res_m = number(j, "ground_res_m", s.ground_res_m, source, "scene");
  if (!(s.half_extent_m > 0) || !(s.ground_res_m > 0) || 2 * s.half_extent_m / s.ground_res_m > 8000)
    throw InputError(source, "half_extent_m and ground_res_m must be positive with 2*half_extent_m/ground_res_m <= 8000");
  s.ground_temperature_c = number(j, "ground_temperature_c", s.ground_temperature_c, source, "scene");
  s.road_temperature_c = number(j, "road_temperature_c", s.road_temperature_c, source, "scene");
  const gis::LocalFrame frame(s.origin);
  if (j.contains("objects")) {
    if (!j["objects"].is_array()) throw InputError(source, "field 'objects' must be an array");
    size_t i = 0;
    for (const auto& o : j["objects"]) {
      const std::string where = "objects[" + std::to_string(i++) + "]";
      if (!o.is_object() || !o.contains("kind") || !o["kind"].is_string())
        throw InputError(source, where + ": an object with a string field 'kind'");
      SceneObject obj;
      obj.kind = kind_of(o["kind"].get<std::string>(), source, where);
      defaults(obj, s);
      if (o.contains("lat") || o.contains("lon")) {
        const gis::LatLonAlt p{number(o, "lat", 1000, source, where), number(o, "lon", 1000, source, where), s.origin.alt_m};
        if (!gis::is_valid(p)) throw InputError(source, where + ": 'lat' and 'lon' both needed, in range");
        const auto e = frame.to_enu(p);
        obj.e_m = e.e_m;
        obj.n_m = e.n_m;
      } else {
        obj.e_m = number(o, "e_m", 0, source, where);
        obj.n_m = number(o, "n_m", 0, source, where);
      }
      obj.heading_deg = number(o, "heading_deg", 0, source, where);
      obj.temperature_c = number(o, "temperature_c", obj.temperature_c, source, where);
      obj.size_m = number(o, "size_m", obj.size_m, source, where);
      if (!(obj.size_m > 0) || obj.size_m > 100) throw InputError(source, where + ": field 'size_m' must be in (0, 100]");
      if (o.contains("standing")) {
        if (!o["standing"].is_boolean()) throw InputError(source, where + ": field 'standing' must be true or false");
        obj.standing = o["standing"].get<bool>();
      }
      if (o.contains("marker_id")) {
        if (!o["marker_id"].is_number_integer() || o["marker_id"].get<int>() < 0 || o["marker_id"].get<int>() >= 50)
          throw InputError(source, where + ": field 'marker_id' must be an integer 0..49 (ArUco DICT_4X4_50)");
        obj.marker_id = o["marker_id"].get<int>();
      }
      if (o.contains("colour")) {
        const auto& c = o["colour"];
        if (!c.is_array() || c.size() != 3) throw InputError(source, where + ": field 'colour' must be [b, g, r] in 0..255");
        for (size_t k = 0; k < 3; ++k) {
          if (!c[k].is_number_integer() || c[k].get<int>() < 0 || c[k].get<int>() > 255)
            throw InputError(source, where + ": field 'colour' must be [b, g, r] in 0..255");
          obj.colour_bgr[static_cast<int>(k)] = static_cast<uchar>(c[k].get<int>());
        }
      }
      s.objects.push_back(obj);
    }
  }
  if (j.contains("roads")) {
    if (!j["roads"].is_array()) throw InputError(source, "field 'roads' must be an array");
    size_t i = 0;
    for (const auto& r : j["roads"]) {
      const std::string where = "roads[" + std::to_string(i++) + "]";
      if (!r.is_object() || !r.contains("en_m") || !r["en_m"].is_array() || r["en_m"].size() < 2)
        throw InputError(source, where + ": an object with 'en_m': [[e, n], ...] of at least two points");
      SceneRoad road;
      road.width_m = number(r, "width_m", road.width_m, source, where);
      for (const auto& p : r["en_m"]) {
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
          throw InputError(source, where + ": every point of 'en_m' must be [e, n]");
        road.en_m.emplace_back(p[0].get<double>(), p[1].get<double>());
      }
      s.roads.push_back(std::move(road));
    }
  }
  return s;
}

Scene read_scene_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the scene file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scene_json(ss.str(), path);
}

}  // namespace kestrel::vision
