// JSON-lines rendering of recognised traffic events (the output contract of `kestrel traffic`):
// {"type":NAME, <report fields>, <parameters>}; a parameter that is a car renders as
// {"car":"ID","tracks":["track id",...]}; with `explain`, "because":[...] lists the matched events
// (primitive ones as {"type":..,"t":..,<named args>}, chronicle ones rendered the same way, recursively).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/reasoning/traffic.hpp"

namespace kestrel::reasoning {

class EventWriter {
 public:
  using TracksOf = std::function<const std::vector<Symbol>&(Symbol car)>;
  EventWriter(const ChronicleSet& set, const SymbolTable& symbols, TracksOf tracks_of);
  /// One JSON object without newline.
  std::string to_json(const Event& e, bool explain) const;
  /// True when the event is a recognised, non-private chronicle (what the CLI reports).
  bool reportable(const Event& e) const;

 private:
  void write(std::string& out, const Event& e, bool explain) const;
  void value(std::string& out, Symbol v, bool car) const;
  const ChronicleSet& set_;
  const SymbolTable& sym_;
  TracksOf tracks_of_;
  std::vector<std::vector<bool>> car_params_;  // per chronicle
  std::vector<const PrimitiveSpec*> primitive_;  // per symbol (null when not a primitive)
};

/// Appends `s` as a JSON string literal (with quotes and escapes).
void append_json_string(std::string& out, std::string_view s);

}  // namespace kestrel::reasoning
