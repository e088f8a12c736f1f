// The SUMO FCD reader and the vehicles' interpolated states (fcd.hpp).
#include "kestrel/vision/fcd.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <numbers>
#include <unordered_set>

#include <pugixml.hpp>

#include "kestrel/core/input_error.hpp"

namespace kestrel::vision {
namespace {

// 1-based line of a byte offset.
struct Lines {
  std::vector<std::size_t> starts{0};
  explicit Lines(std::string_view text) {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') starts.push_back(i + 1);
  }
  int at(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    auto it = std::upper_bound(starts.begin(), starts.end(), static_cast<std::size_t>(offset));
    return static_cast<int>(it - starts.begin());
  }
};

struct Reader {
  const std::string& source;
  const Lines& lines;
  [[noreturn]] void fail(const pugi::xml_node& n, const std::string& what) const {
    throw core::InputError(source, lines.at(n.offset_debug()), 0, what);
  }
  double number(const pugi::xml_node& n, const char* name, bool required, double fallback) const {
    const pugi::xml_attribute a = n.attribute(name);
    if (!a) {
      if (required) fail(n, std::string("<") + n.name() + "> without attribute " + name);
      return fallback;
    }
    const char* s = a.value();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      fail(n, std::string("attribute ") + name + "=\"" + std::string(s).substr(0, 40) + "\": expected a finite number");
    return v;
  }
};

}  // namespace

std::vector<FcdStep> parse_fcd(std::string_view text, const std::string& source, const FcdLimits& limits) {
  if (text.size() > limits.max_bytes)
    throw core::InputError(source, "FCD file larger than " + std::to_string(limits.max_bytes) + " bytes");
  const Lines lines(text);
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!parsed)
    throw core::InputError(source, lines.at(parsed.offset), 0, std::string("not well-formed XML: ") + parsed.description());
  const pugi::xml_node root = doc.child("fcd-export");
  if (!root) throw core::InputError(source, "expected SUMO FCD output: an <fcd-export> root element");
  const Reader r{source, lines};
  std::vector<FcdStep> steps;
  std::unordered_set<std::string> ids, in_step;
  std::size_t rows = 0;
  for (const pugi::xml_node ts : root.children("timestep")) {
    if (steps.size() >= limits.max_steps) r.fail(ts, "more than " + std::to_string(limits.max_steps) + " timesteps");
    FcdStep step;
    step.t_s = r.number(ts, "time", true, 0);
    if (!steps.empty() && !(step.t_s > steps.back().t_s))
      r.fail(ts, "timestep time " + std::to_string(step.t_s) + " not after the previous one");
    in_step.clear();
    for (const pugi::xml_node v : ts.children()) {
      if (std::string_view(v.name()) != "vehicle") continue;  // persons, containers: not drawn
      if (++rows > limits.max_rows) r.fail(v, "more than " + std::to_string(limits.max_rows) + " vehicle rows");
      FcdVehicle veh;
      veh.id = v.attribute("id").value();
      if (veh.id.empty()) r.fail(v, "<vehicle> without an id");
      if (!in_step.insert(veh.id).second) r.fail(v, "vehicle \"" + veh.id + "\" twice in one timestep");
      if (ids.insert(veh.id).second && ids.size() > limits.max_vehicles)
        r.fail(v, "more than " + std::to_string(limits.max_vehicles) + " vehicles");
      veh.type = v.attribute("type").value();
      veh.lon_deg = r.number(v, "x", true, 0);
      veh.lat_deg = r.number(v, "y", true, 0);
      if (std::abs(veh.lat_deg) > 90 || std::abs(veh.lon_deg) > 180)
        r.fail(v, "x, y outside longitude [-180, 180], latitude [-90, 90]: write the FCD with --fcd-output.geo true");
      veh.angle_deg = r.number(v, "angle", true, 0);
      veh.speed_mps = r.number(v, "speed", false, 0);
      veh.length_m = r.number(v, "length", false, -1);
      if (v.attribute("length") && !(veh.length_m > 0 && veh.length_m < 100)) r.fail(v, "length outside (0, 100) m");
      step.vehicles.push_back(std::move(veh));
    }
    steps.push_back(std::move(step));
  }
  return steps;
}

std::vector<FcdStep> read_fcd(const std::string& path, const FcdLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path, "cannot open the FCD file");
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > limits.max_bytes)
      throw core::InputError(path, "FCD file larger than " + std::to_string(limits.max_bytes) + " bytes");
  }
  return parse_fcd(text, path, limits);
}

FcdScene::FcdScene(std::vector<FcdStep> steps, double default_length_m)
    : steps_(std::move(steps)), default_length_m_(default_length_m) {
  index_.resize(steps_.size());
  for (std::size_t i = 0; i < steps_.size(); ++i)
    for (std::size_t k = 0; k < steps_[i].vehicles.size(); ++k) index_[i][steps_[i].vehicles[k].id] = k;
}

std::vector<VehicleState> FcdScene::at(double t_s) const {
  std::vector<VehicleState> out;
  if (steps_.empty() || t_s < steps_.front().t_s || t_s > steps_.back().t_s) return out;
  auto it = std::upper_bound(steps_.begin(), steps_.end(), t_s, [](double t, const FcdStep& s) { return t < s.t_s; });
  const std::size_t i = static_cast<std::size_t>(std::distance(steps_.begin(), it)) - 1;  // steps_[i].t_s <= t_s
  const bool last = i + 1 >= steps_.size();
  const double w = last ? 0 : (t_s - steps_[i].t_s) / (steps_[i + 1].t_s - steps_[i].t_s);
  constexpr double kDeg = std::numbers::pi / 180;
  for (const FcdVehicle& a : steps_[i].vehicles) {
    const FcdVehicle* b = nullptr;
    if (!last && w > 0) {
      auto f = index_[i + 1].find(a.id);
      if (f == index_[i + 1].end()) continue;  // gone before the next step
      b = &steps_[i + 1].vehicles[f->second];
    }
    VehicleState s;
    s.id = a.id;
    double lat = a.lat_deg, lon = a.lon_deg, heading = a.angle_deg, speed = a.speed_mps;
    if (b) {
      lat += w * (b->lat_deg - a.lat_deg);
      lon += w * (b->lon_deg - a.lon_deg);
      const double d = std::remainder(b->angle_deg - a.angle_deg, 360.0);
      heading += w * d;
      speed += w * (b->speed_mps - a.speed_mps);
    }
    heading = std::fmod(std::fmod(heading, 360.0) + 360.0, 360.0);
    const double half = 0.5 * (a.length_m > 0 ? a.length_m : default_length_m_);
    // Half a length back along the heading (metres to degrees on the local sphere: fine over 10 m).
    constexpr double kMetresPerDegLat = 111'132.0;
    const double back_n = -half * std::cos(heading * kDeg), back_e = -half * std::sin(heading * kDeg);
    s.lat_deg = lat + back_n / kMetresPerDegLat;
    s.lon_deg = lon + back_e / (kMetresPerDegLat * std::max(1e-6, std::cos(lat * kDeg)));
    s.heading_deg = heading;
    s.speed_mps = speed;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace kestrel::vision
