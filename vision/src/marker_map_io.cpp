// The marker map's file (JSON, nlohmann-json): written atomically, read with every field checked.
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/marker_map.hpp"

namespace kestrel::vision {

namespace {

using core::InputError;
using nlohmann::json;

constexpr const char* kFormat = "kestrel-marker-map";

cv::Vec3d vec3(const json& o, const char* key, const std::string& source, const std::string& where) {
  if (!o.contains(key) || !o[key].is_array() || o[key].size() != 3)
    throw InputError(source, where + ": field '" + key + "' must be an array of 3 numbers");
  cv::Vec3d v;
  for (int i = 0; i < 3; ++i) {
    const auto& e = o[key][static_cast<size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      throw InputError(source, where + ": field '" + key + "' must be an array of 3 finite numbers");
    v[i] = e.get<double>();
  }
  return v;
}

double positive(const json& o, const char* key, const std::string& source, const std::string& where) {
  if (!o.contains(key) || !o[key].is_number() || !(o[key].get<double>() > 0) || !std::isfinite(o[key].get<double>()))
    throw InputError(source, where + ": field '" + key + "' must be a positive number (metres)");
  return o[key].get<double>();
}

int integer(const json& o, const char* key, const std::string& source, const std::string& where) {
  if (!o.contains(key) || !o[key].is_number_integer() || o[key].get<long long>() < 0 || o[key].get<long long>() > 1000000)
    throw InputError(source, where + ": field '" + key + "' must be an integer from 0 to 1000000");
  return static_cast<int>(o[key].get<long long>());
}

}  // namespace

std::string MarkerMap::to_json() const {
  json j;
  j["format"] = kFormat;
  j["version"] = 1;
  j["dictionary"] = dictionary_;
  j["size_m"] = size_m_;
  j["origin_id"] = origin_id_;
  json ms = json::array();
  for (const auto& [id, m] : markers_)
    ms.push_back({{"id", id}, {"size_m", m.size_m}, {"rvec", {m.rvec[0], m.rvec[1], m.rvec[2]}},
                  {"tvec", {m.tvec[0], m.tvec[1], m.tvec[2]}}});
  j["markers"] = ms;
  return j.dump(1) + "\n";
}

MarkerMap MarkerMap::parse_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e999 (found by fuzzing)
    throw InputError(source, 0, 0, std::string("a marker map in JSON; not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(source, "a JSON object {\"format\": \"kestrel-marker-map\", ...}");
  if (!j.contains("format") || j["format"] != kFormat)
    throw InputError(source, "field 'format' must be \"kestrel-marker-map\"");
  if (!j.contains("version") || j["version"] != 1) throw InputError(source, "field 'version' must be 1");
  if (!j.contains("dictionary") || !j["dictionary"].is_string() || j["dictionary"].get<std::string>().empty())
    throw InputError(source, "field 'dictionary' must be a dictionary name such as \"DICT_6X6_250\"");
  MarkerMap map(j["dictionary"].get<std::string>(), positive(j, "size_m", source, "map"));
  const int origin = integer(j, "origin_id", source, "map");
  if (!j.contains("markers") || !j["markers"].is_array() || j["markers"].empty())
    throw InputError(source, "field 'markers' must be a non-empty array");
  std::set<int> seen;
  size_t i = 0;
  for (const auto& o : j["markers"]) {
    const std::string where = "markers[" + std::to_string(i++) + "]";
    if (!o.is_object()) throw InputError(source, where + ": an object with id, size_m, rvec, tvec");
    MapMarker m;
    m.id = integer(o, "id", source, where);
    if (!seen.insert(m.id).second) throw InputError(source, where + ": marker id " + std::to_string(m.id) + " listed twice");
    m.size_m = positive(o, "size_m", source, where);
    m.rvec = vec3(o, "rvec", source, where);
    m.tvec = vec3(o, "tvec", source, where);
    if (cv::norm(m.rvec) > 4 * M_PI) throw InputError(source, where + ": field 'rvec' must be a rotation vector (norm <= 4 pi)");
    map.markers_[m.id] = m;
  }
  if (!map.markers_.count(origin))
    throw InputError(source, "field 'origin_id': one of the markers' ids; no marker " + std::to_string(origin));
  map.origin_id_ = origin;
  return map;
}

void MarkerMap::save(const std::string& path) const { core::write_file_atomic(path, to_json()); }

MarkerMap MarkerMap::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "a readable marker map file (JSON)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_json(ss.str(), path);
}

}  // namespace kestrel::vision
