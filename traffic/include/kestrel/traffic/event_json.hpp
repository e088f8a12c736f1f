// JSON-lines rendering of recognised traffic events (the output contract of `kestrel traffic`):
// {"type":NAME, <report fields>, <parameters>}; a parameter that is a car renders as
// {"car":"ID","tracks":["track id",...]}; with `explain`, "because":[...] lists the matched events
// (primitive ones as {"type":..,"t":..,<named args>}, chronicle ones rendered the same way, recursively).
// Times are seconds rounded to the millisecond (null when not finite). Built with nlohmann-json; keys in
// the order above.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::traffic {

/// The events (JSON objects as EventWriter writes them, one per string) as a GeoJSON FeatureCollection:
/// one Feature per event, a Point at its "lat"/"lon" (null geometry when it has none), its other fields
/// as the properties, in order. Throws std::invalid_argument on a string that is not a JSON object.
std::string events_geojson(const std::vector<std::string>& events);

class EventWriter {
 public:
  using TracksOf = std::function<const std::vector<Symbol>&(Symbol car)>;
  EventWriter(const ChronicleSet& set, const SymbolTable& symbols, TracksOf tracks_of);
  /// Where an event happened (WGS84 degrees): given the event's first car (kNoSymbol if none), its
  /// crossing parameter (kNoSymbol if none) and its time (the reported end), fills lat/lon or returns false.
  using Where = std::function<bool(Symbol car, Symbol crossing, double t, double& lat_deg, double& lon_deg)>;
  /// With `where` set, every chronicle event gets "lat" and "lon" after its parameters.
  void set_where(Where where) { where_ = std::move(where); }
  /// One JSON object without newline.
  std::string to_json(const Event& e, bool explain) const;
  /// True when the event is a recognised, non-private chronicle (what the CLI reports).
  bool reportable(const Event& e) const;

 private:
  struct Json;
  void write(Json& out, const Event& e, bool explain) const;
  const ChronicleSet& set_;
  const SymbolTable& sym_;
  TracksOf tracks_of_;
  Where where_;
  std::vector<std::vector<bool>> car_params_;  // per chronicle
  std::vector<const PrimitiveSpec*> primitive_;  // per symbol (null when not a primitive)
};

}  // namespace kestrel::traffic
