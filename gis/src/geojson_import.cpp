// GeoJSON import and export (nlohmann-json). Roads are LineString features with the properties of
// the issue's contract (id, lanes, lanes_forward, lanes_backward, oneway, maxspeed_kmh, name,
// width_m; also class/highway and roundabout); Polygon features with "kind":"crossing" are
// explicit crossings. Structural errors throw naming the feature (index and id) and the problem.
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "kestrel/gis/import.hpp"
#include "road_defaults.hpp"

namespace kestrel::gis {

namespace {

using json = nlohmann::json;

std::string line_of(std::string_view text, size_t byte) {
  size_t line = 1;
  for (size_t i = 0; i < byte && i < text.size(); ++i)
    if (text[i] == '\n') ++line;
  return std::to_string(line);
}

struct FeatureReader {
  const std::string& source;
  size_t index;
  std::string id;

  [[noreturn]] void fail(const std::string& what) const {
    throw GisError(source + ": feature #" + std::to_string(index) + (id.empty() ? "" : " (id " + id + ")") +
                   ": " + what);
  }

  LatLonAlt position(const json& c, const char* what) const {
    if (!c.is_array() || c.size() < 2 || !c[0].is_number() || !c[1].is_number())
      fail(std::string(what) + ": expected a position [lon, lat]");
    LatLonAlt p{c[1].get<double>(), c[0].get<double>(), 0};
    if (!std::isfinite(p.lat_deg) || !std::isfinite(p.lon_deg)) fail(std::string(what) + ": coordinate is not finite");
    if (p.lat_deg < -90 || p.lat_deg > 90 || p.lon_deg < -180 || p.lon_deg > 180)
      fail(std::string(what) + ": coordinate out of range (lon " + std::to_string(p.lon_deg) + ", lat " +
           std::to_string(p.lat_deg) + ")");
    return p;
  }

  std::optional<int> int_prop(const json& props, const char* key) const {
    auto it = props.find(key);
    if (it == props.end() || it->is_null()) return std::nullopt;
    if (it->is_number_integer() || it->is_number_unsigned()) {
      auto v = it->get<long long>();
      if (v < 0 || v > 16) fail(std::string("property ") + key + " out of range 0..16");
      return static_cast<int>(v);
    }
    if (it->is_string()) {
      if (auto v = defaults::parse_int(it->get<std::string>()); v && *v >= 0 && *v <= 16) return v;
    }
    if (it->is_number_float()) {
      double v = it->get<double>();
      if (std::isfinite(v) && v >= 0 && v <= 16 && v == std::floor(v)) return static_cast<int>(v);
    }
    fail(std::string("property ") + key + ": expected an integer 0..16");
  }

  std::optional<double> number_prop(const json& props, const char* key, double lo, double hi) const {
    auto it = props.find(key);
    if (it == props.end() || it->is_null()) return std::nullopt;
    std::optional<double> v;
    if (it->is_number()) v = it->get<double>();
    else if (it->is_string()) v = defaults::parse_number(it->get<std::string>());
    if (!v || !std::isfinite(*v) || *v < lo || *v > hi)
      fail(std::string("property ") + key + ": expected a number in " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  }

  std::optional<bool> bool_prop(const json& props, const char* key) const {
    auto it = props.find(key);
    if (it == props.end() || it->is_null()) return std::nullopt;
    if (it->is_boolean()) return it->get<bool>();
    if (it->is_number_integer()) return it->get<long long>() != 0;
    if (it->is_string()) {
      auto s = it->get<std::string>();
      if (s == "yes" || s == "true" || s == "1") return true;
      if (s == "no" || s == "false" || s == "0") return false;
    }
    fail(std::string("property ") + key + ": expected a boolean");
  }

  std::string string_prop(const json& props, const char* key) const {
    auto it = props.find(key);
    if (it == props.end() || it->is_null()) return {};
    if (it->is_string()) return it->get<std::string>();
    if (it->is_number()) return it->dump();
    fail(std::string("property ") + key + ": expected a string");
  }
};

void read_feature(const json& f, const std::string& source, size_t index, RoadNetworkBuilder& builder,
                  ImportReport& report) {
  FeatureReader fr{source, index, {}};
  if (!f.is_object()) fr.fail("expected a Feature object");
  static const json kEmpty = json::object();
  const json* props = &kEmpty;
  if (auto it = f.find("properties"); it != f.end() && !it->is_null()) {
    if (!it->is_object()) fr.fail("properties must be an object");
    props = &*it;
  }
  fr.id = fr.string_prop(*props, "id");
  if (fr.id.empty()) {
    if (auto it = f.find("id"); it != f.end()) {
      if (it->is_string()) fr.id = it->get<std::string>();
      else if (it->is_number()) fr.id = it->dump();
    }
  }
  auto gt = f.find("geometry");
  if (gt == f.end() || gt->is_null()) {
    report.warn(source + ": feature #" + std::to_string(index) + ": no geometry, skipped");
    ++report.skipped;
    return;
  }
  if (!gt->is_object() || !gt->contains("type") || !(*gt)["type"].is_string()) fr.fail("geometry must be an object with a type");
  const std::string type = (*gt)["type"].get<std::string>();
  auto coords_it = gt->find("coordinates");
  if (type == "LineString") {
    if (coords_it == gt->end() || !coords_it->is_array()) fr.fail("LineString without a coordinates array");
    if (fr.id.empty()) fr.id = std::to_string(index);
    RawRoad r;
    r.id = fr.id;
    for (size_t k = 0; k < coords_it->size(); ++k)
      r.points.push_back(fr.position((*coords_it)[k], ("coordinate " + std::to_string(k)).c_str()));
    r.name = fr.string_prop(*props, "name");
    r.road_class = fr.string_prop(*props, "class");
    if (r.road_class.empty()) r.road_class = fr.string_prop(*props, "highway");
    if (r.road_class.empty()) r.road_class = "road";
    r.roundabout = fr.bool_prop(*props, "roundabout").value_or(false);
    const bool oneway = fr.bool_prop(*props, "oneway").value_or(false);
    auto lanes = fr.int_prop(*props, "lanes");
    auto lf = fr.int_prop(*props, "lanes_forward");
    auto lb = fr.int_prop(*props, "lanes_backward");
    if (oneway) {
      r.lanes_forward = std::max(1, lf.value_or(lanes.value_or(1)));
      r.lanes_backward = 0;
    } else if (lf && lb) {
      r.lanes_forward = *lf;
      r.lanes_backward = *lb;
    } else if (lanes && (lf || lb)) {
      r.lanes_forward = lf ? *lf : std::max(0, *lanes - *lb);
      r.lanes_backward = lb ? *lb : std::max(0, *lanes - *lf);
    } else if (lanes && *lanes >= 2) {
      r.lanes_forward = *lanes - *lanes / 2;
      r.lanes_backward = *lanes / 2;
    } else {
      r.lanes_forward = r.lanes_backward = 1;
    }
    if (r.lanes_forward + r.lanes_backward == 0) fr.fail("no lanes in either direction");
    r.speed_limit_mps = fr.number_prop(*props, "maxspeed_kmh", 1, 400).value_or(50.0) / 3.6;
    const int total = lanes.value_or(r.lanes_forward + r.lanes_backward);
    r.width_m = fr.number_prop(*props, "width_m", 0.5, 200)
                    .value_or(std::max(1, total) * defaults::lane_width_m(r.road_class));
    builder.add_road(std::move(r));
  } else if (type == "Polygon") {
    if (fr.string_prop(*props, "kind") != "crossing") {
      report.warn(source + ": feature #" + std::to_string(index) + ": Polygon without \"kind\":\"crossing\", skipped");
      ++report.skipped;
      return;
    }
    if (coords_it == gt->end() || !coords_it->is_array() || coords_it->empty() || !(*coords_it)[0].is_array())
      fr.fail("Polygon without a coordinates ring");
    if (fr.id.empty()) fr.id = "c" + std::to_string(index);
    RawCrossing c;
    c.id = fr.id;
    c.derived = fr.bool_prop(*props, "derived").value_or(false);
    const json& ring = (*coords_it)[0];
    for (size_t k = 0; k < ring.size(); ++k) c.polygon.push_back(fr.position(ring[k], ("ring coordinate " + std::to_string(k)).c_str()));
    if (c.polygon.size() < 4) fr.fail("crossing polygon needs a closed ring of at least 4 positions");
    builder.add_crossing(std::move(c));
  } else {
    report.warn(source + ": feature #" + std::to_string(index) + (fr.id.empty() ? "" : " (id " + fr.id + ")") +
                ": geometry " + type + " not supported, skipped");
    ++report.skipped;
  }
}

}  // namespace

void read_geojson_text(std::string_view text, const std::string& source, RoadNetworkBuilder& builder,
                       ImportReport& report) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw GisError(source + ":" + line_of(text, e.byte) + ": malformed JSON: " + e.what());
  } catch (const json::exception& e) {
    throw GisError(source + ": malformed JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string())
    throw GisError(source + ": expected a GeoJSON object with a \"type\"");
  const std::string type = doc["type"].get<std::string>();
  if (type == "Feature") {
    read_feature(doc, source, 0, builder, report);
    return;
  }
  if (type != "FeatureCollection") throw GisError(source + ": expected a FeatureCollection, got " + type);
  auto it = doc.find("features");
  if (it == doc.end() || !it->is_array()) throw GisError(source + ": FeatureCollection without a \"features\" array");
  for (size_t i = 0; i < it->size(); ++i) read_feature((*it)[i], source, i, builder, report);
}

void read_geojson_file(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw GisError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  read_geojson_text(ss.str(), path, builder, report);
}

std::string to_geojson(const RoadNetwork& net) {
  using ojson = nlohmann::ordered_json;
  // Each feature is one nlohmann object, dumped on its own line (a whole-network document would
  // hold every coordinate as a JSON value at once); the collection around them is fixed text.
  auto position = [](const LatLonAlt& p) { return ojson::array({p.lon_deg, p.lat_deg}); };
  auto dump = [](const ojson& j) { return j.dump(-1, ' ', false, ojson::error_handler_t::replace); };
  std::string out = "{\"type\":\"FeatureCollection\",\"features\":[\n";
  bool first = true;
  auto add = [&](const ojson& feature) {
    if (!first) out += ",\n";
    first = false;
    out += dump(feature);
  };
  for (const auto& r : net.roads()) {
    ojson props;
    props["id"] = r.id;
    props["name"] = r.name;
    props["class"] = r.road_class;
    props["lanes"] = r.lanes_forward + r.lanes_backward;
    props["lanes_forward"] = r.lanes_forward;
    props["lanes_backward"] = r.lanes_backward;
    props["oneway"] = r.lanes_backward == 0;
    props["maxspeed_kmh"] = r.speed_limit_mps * 3.6;
    props["width_m"] = r.width_m;
    props["roundabout"] = r.roundabout;
    ojson coords = ojson::array();
    for (const auto& p : r.geometry_wgs84) coords.push_back(position(p));
    ojson f;
    f["type"] = "Feature";
    f["properties"] = std::move(props);
    f["geometry"] = {{"type", "LineString"}, {"coordinates", std::move(coords)}};
    add(f);
  }
  for (const auto& c : net.crossings()) {
    ojson ring = ojson::array();
    for (size_t i = 0; i <= c.polygon_wgs84.size(); ++i) ring.push_back(position(c.polygon_wgs84[i % c.polygon_wgs84.size()]));
    ojson props;
    props["id"] = c.id;
    props["kind"] = "crossing";
    props["derived"] = !c.explicit_area;
    ojson f;
    f["type"] = "Feature";
    f["properties"] = std::move(props);
    f["geometry"] = {{"type", "Polygon"}, {"coordinates", ojson::array({std::move(ring)})}};
    add(f);
  }
  out += "\n]}\n";
  return out;
}

}  // namespace kestrel::gis
