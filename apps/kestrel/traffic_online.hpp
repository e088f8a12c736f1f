// The traffic reasoning fed online, one tracked position at a time, from wherever they come (the fleet
// bus's `track` messages: `kestrel traffic --from-mqtt`). The same assembly as `kestrel traffic
// --tracks` (traffic::run) and the traffic-watch mission: traffic::GisMatchFeed -> TrafficPipeline ->
// EventWriter, with where each event happened. In front of it a hold buffer puts the positions back in
// time order: a position waits until one `hold_s` newer (in track time) has arrived, then goes on in
// (t, track id) order — the order of a tracks CSV sorted by time; one older than the last position
// passed on is late (counted, reported, left out); one equal to a held or passed one (same track and
// time) is a repeat (counted, left out). Single-threaded: the caller serialises.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/fleet/track.hpp"
#include "kestrel/gis/road_network.hpp"

namespace kestrel::core {
class LineLog;
}

namespace kestrel::cli {

class FleetReporter;

/// Where `kestrel traffic` puts its events, offline and online: stdout (flushed per line when
/// `flush_each`), or `events` — OUT.partial while running, renamed OUT when the run has finished, so a
/// run that fails or is killed never leaves a file that looks complete; with `geojson` also a
/// FeatureCollection of Points written at the end; with `bus` each event on the fleet bus. The
/// constructor removes OUT, OUT.partial and GEOJSON (never the files of another run).
class TrafficEventOut {
 public:
  TrafficEventOut(std::optional<std::string> events, std::optional<std::string> geojson, FleetReporter* bus, bool flush_each);
  ~TrafficEventOut();
  /// Creates OUT.partial (nothing without `events`); core::InputError when it cannot.
  void open();
  void event(const std::string& json);
  /// OUT.partial becomes OUT, the GeoJSON is written; std::runtime_error when writing stdout failed.
  void finish();

 private:
  std::optional<std::string> events_, geojson_;
  FleetReporter* bus_;
  bool flush_each_;
  std::unique_ptr<core::LineLog> log_;
  std::vector<std::string> for_geojson_;
};

struct OnlineTrafficOptions {
  std::vector<std::string> chronicle_files;  ///< empty: the standard traffic chronicles
  double hold_s = 1.0;                        ///< the hold buffer's bound (track time)
  /// < 0: the matcher and reorder bound of `kestrel traffic --tracks` (gis::MatcherConfig defaults; the
  /// bound fitted, as there to the file's slowest track, to tracks reporting every `fix_interval_s`);
  /// >= 0: those of `kestrel mission traffic --matcher-lag S` (this lag, at least 2 fixes, no grouping,
  /// reorder bound 0.3 s).
  double matcher_lag_s = -1;
  double fix_interval_s = 0.1;
  bool explain = false;
};

struct OnlineTrafficStats {
  std::uint64_t positions = 0;  ///< passed on to the matcher
  std::uint64_t late = 0;       ///< older than the last one passed on (left out)
  std::uint64_t repeats = 0;    ///< the same track and time again (left out)
  std::uint64_t held = 0;       ///< waiting in the hold buffer now
};

class OnlineTraffic {
 public:
  /// `net` must outlive this. `event` gets every reported event's JSON (no newline) as recognised;
  /// `late` every position left out as late. Throws core::InputError for a chronicle file that does not load.
  OnlineTraffic(const gis::RoadNetwork& net, const OnlineTrafficOptions& options,
                std::function<void(const std::string& json)> event, std::function<void(const fleet::TrackFix&)> late);
  ~OnlineTraffic();
  void push(const fleet::TrackFix& fix);
  /// End of input: releases the hold buffer, flushes the matcher, finishes the pipeline. Idempotent.
  void finish();
  OnlineTrafficStats stats() const;
  /// The pipeline's summary, as `kestrel traffic` prints it ({"positions":..,"late":..,"events":{..}}),
  /// with the hold buffer's figures ("bus_late", "repeats").
  std::string summary_json() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::cli
