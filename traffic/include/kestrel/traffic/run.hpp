// One run of the traffic pipeline from files to events — what `kestrel traffic` does, as one library call
// for the CLI, the benchmarks and the tests: load the road network and the chronicles, read the tracks
// (through the GIS map matcher) or the matched positions, feed them in time order through the pipeline,
// and hand each recognised event to a sink as a JSON object, as it is recognised.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/gis/tracks_csv.hpp"
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::traffic {

/// Bad input met by a run (a road network or chronicle file that does not load): the message names
/// the file and what is wrong, as the loader wrote it.
struct TrafficInputError : core::InputError {
  explicit TrafficInputError(const std::string& message) : core::InputError("", message) {}
  const char* what() const noexcept override { return expected.c_str(); }
};

struct TrafficRunOptions {
  /// The road network: `network` when given, else loaded from `roads` (.sqlite, .osm, .osm.pbf, .geojson).
  const gis::RoadNetwork* network = nullptr;
  std::string roads;
  /// The input: exactly one of a tracks CSV (t,track_id,lat,lon) and a matched CSV (`kestrel gis match`).
  std::string tracks, matched;
  /// When non-empty, the input's text (then `tracks` / `matched` only name it in messages).
  std::string input_text;
  /// Chronicle files; empty: the standard traffic chronicles.
  std::vector<std::string> chronicle_files;
  TrafficConfig config;
  /// For tracks input, raise config.reorder.max_delay_s to the GIS feed's delay at the tracks' rate.
  bool fit_reorder_to_tracks = true;
  bool explain = false;
  /// The CSV policy (stop at the first bad row, or skip and report) and limits.
  gis::CsvReadOptions csv;
};

struct TrafficSinks {
  /// Called once the inputs are read and checked, before the first event.
  std::function<void()> ready;
  /// Each reported event: one JSON object (no newline), in the order recognised.
  std::function<void(const std::string& json)> event;
  /// Each row left out under csv.skip_bad_rows (before `ready`).
  std::function<void(const core::InputError&)> skipped_row;
  /// Each position behind the reorder bound (not processed).
  std::function<void(std::string_view track, double t_s)> late;
  /// Progress through the input, in [0, 1].
  std::function<void(double fraction)> progress;
};

struct TrafficRunReport {
  std::uint64_t rows = 0, skipped_rows = 0;
  TrafficStats stats;
  EngineStats engine;
  std::map<std::string, std::uint64_t> events;  // reported events per chronicle name
  /// {"positions":..,"skipped_rows":..,"late":..,...,"events":{name:count}} (the CLI's summary line).
  std::string summary_json() const;
};

/// Runs the pipeline over the options' input. Throws core::InputError (bad CSV, road network or
/// chronicle file) before any event is reported.
TrafficRunReport run(const TrafficRunOptions& options, const TrafficSinks& sinks);

}  // namespace kestrel::traffic
