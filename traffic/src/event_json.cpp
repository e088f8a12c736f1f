// JSON rendering of recognised events (event_json.hpp) with nlohmann-json; parameter types (car or not)
// inferred from the chronicles' patterns.
#include "kestrel/traffic/event_json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <nlohmann/json.hpp>

namespace kestrel::traffic {

struct EventWriter::Json {
  nlohmann::ordered_json value = nlohmann::ordered_json::object();
};

namespace {

// Seconds to the millisecond, rounded as printf's %.3f rounds (the decimal nearest the binary value):
// the number is the double nearest that decimal, which nlohmann-json writes back as those digits.
nlohmann::ordered_json time_json(double t) {
  if (!std::isfinite(t)) return nullptr;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f", t);
  return std::strtod(buf, nullptr);
}

}  // namespace

EventWriter::EventWriter(const ChronicleSet& set, const SymbolTable& symbols, TracksOf tracks_of)
    : set_(set), sym_(symbols), tracks_of_(std::move(tracks_of)) {
  for (const auto& spec : traffic_primitives()) {
    Symbol s = symbols.find(spec.name);
    if (s == kNoSymbol) continue;
    if (s >= primitive_.size()) primitive_.resize(s + 1, nullptr);
    primitive_[s] = &spec;
  }
  car_params_.resize(set.chronicles.size());
  std::vector<std::vector<bool>> by_name_sym;  // indexed by chronicle name symbol
  for (std::size_t c = 0; c < set.chronicles.size(); ++c) {
    const reasoning::Chronicle& ch = set.chronicles[c];
    std::vector<bool> var_car(ch.var_names.size(), false);
    for (const auto& p : ch.patterns) {
      const std::vector<bool>* types = nullptr;
      if (p.name < primitive_.size() && primitive_[p.name]) types = &primitive_[p.name]->is_car;
      else if (p.name < by_name_sym.size() && !by_name_sym[p.name].empty()) types = &by_name_sym[p.name];
      if (!types) continue;
      for (int i = 0; i < p.arity && static_cast<std::size_t>(i) < types->size(); ++i)
        if (p.args[static_cast<std::size_t>(i)].is_var && (*types)[static_cast<std::size_t>(i)])
          var_car[p.args[static_cast<std::size_t>(i)].var] = true;
    }
    auto& cp = car_params_[c];
    for (auto v : ch.params) cp.push_back(var_car[v]);
    if (ch.name_symbol >= by_name_sym.size()) by_name_sym.resize(ch.name_symbol + 1);
    auto& named = by_name_sym[ch.name_symbol];
    if (named.empty()) named = cp;
    else
      for (std::size_t i = 0; i < named.size() && i < cp.size(); ++i) named[i] = named[i] || cp[i];
  }
}

bool EventWriter::reportable(const Event& e) const {
  return e.because && !set_.chronicles[static_cast<std::size_t>(e.because->chronicle)].is_private;
}

void EventWriter::write(Json& out, const Event& e, bool explain) const {
  auto& j = out.value;
  auto text = [&](Symbol s) { return s < sym_.size() ? sym_.text(s) : std::string(); };
  auto value = [&](Symbol v, bool car) -> nlohmann::ordered_json {
    if (!car) return text(v);
    nlohmann::ordered_json c = nlohmann::ordered_json::object();
    c["car"] = text(v);
    c["tracks"] = nlohmann::ordered_json::array();
    for (Symbol t : tracks_of_(v)) c["tracks"].push_back(sym_.text(t));
    return c;
  };
  j["type"] = e.name < sym_.size() ? sym_.text(e.name) : std::string("?");
  if (!e.because) {
    j["t"] = time_json(e.t_end);
    const PrimitiveSpec* spec = e.name < primitive_.size() ? primitive_[e.name] : nullptr;
    for (int i = 0; i < e.arity; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const std::string key = spec && k < spec->args.size() ? spec->args[k] : "arg" + std::to_string(i);
      j[key] = value(e.args[k], spec && spec->is_car[k]);
    }
    return;
  }
  const reasoning::Explanation& ex = *e.because;
  const reasoning::Chronicle& ch = set_.chronicles[static_cast<std::size_t>(ex.chronicle)];
  for (const auto& f : ch.report) {
    if (f.point >= 0) j[f.name] = time_json(ex.times[static_cast<std::size_t>(f.point)]);
    else j[f.name] = f.text;
  }
  const auto& cp = car_params_[static_cast<std::size_t>(ex.chronicle)];
  for (std::size_t i = 0; i < ch.params.size(); ++i) j[ch.var_names[ch.params[i]]] = value(e.args[i], cp[i]);
  if (where_) {
    Symbol car = kNoSymbol, crossing = kNoSymbol;
    for (std::size_t i = 0; i < ch.params.size(); ++i) {
      if (cp[i] && car == kNoSymbol) car = e.args[i];
      if (!cp[i] && ch.var_names[ch.params[i]] == "crossing") crossing = e.args[i];
    }
    double lat = 0, lon = 0;
    if (where_(car, crossing, e.t_end, lat, lon)) {
      // Degrees to 1e-7 (about a centimetre), as the input's own precision.
      j["lat"] = std::round(lat * 1e7) / 1e7;
      j["lon"] = std::round(lon * 1e7) / 1e7;
    }
  }
  if (explain) {
    auto because = nlohmann::ordered_json::array();
    for (const auto& sub : ex.events) {
      Json s;
      write(s, sub, explain);
      because.push_back(std::move(s.value));
    }
    j["because"] = std::move(because);
  }
}

std::string events_geojson(const std::vector<std::string>& events) {
  nlohmann::ordered_json fc = nlohmann::ordered_json::object();
  fc["type"] = "FeatureCollection";
  auto& features = fc["features"] = nlohmann::ordered_json::array();
  for (const auto& text : events) {
    nlohmann::ordered_json e = nlohmann::ordered_json::parse(text, nullptr, false);
    if (!e.is_object()) throw std::invalid_argument("events_geojson: not a JSON object: " + text.substr(0, 80));
    nlohmann::ordered_json f = nlohmann::ordered_json::object();
    f["type"] = "Feature";
    const auto lat = e.find("lat"), lon = e.find("lon");
    if (lat != e.end() && lon != e.end() && lat->is_number() && lon->is_number()) {
      f["geometry"] = {{"type", "Point"}, {"coordinates", {*lon, *lat}}};
    } else {
      f["geometry"] = nullptr;
    }
    e.erase("lat");
    e.erase("lon");
    f["properties"] = std::move(e);
    features.push_back(std::move(f));
  }
  return fc.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::string EventWriter::to_json(const Event& e, bool explain) const {
  Json j;
  write(j, e, explain);
  return j.value.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace kestrel::traffic
