// kestrel traffic --roads R (--tracks TRACKS.csv | --matched MATCHED.csv) [--chronicles FILE...]
//                 [--events OUT.jsonl] [--geojson OUT.geojson] [--explain] [--skip-bad-rows]
// Geolocated tracks + a road network -> recognised traffic events as JSON lines (docs/TRAFFIC.md), through
// traffic::run. Events are written as they are recognised; with --events they go to OUT.jsonl.partial
// (line by line) and the file is renamed to OUT.jsonl only when the run has finished, so a run that fails
// or is killed never leaves a file that looks complete. With --from-mqtt (cmd_traffic_mqtt.cpp) the tracks
// come from the fleet bus instead, online.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli.hpp"
#include "commands.hpp"
#include "fleet_reporter.hpp"
#include "kestrel/traffic/run.hpp"
#include "traffic_online.hpp"

namespace kestrel::cli {
namespace {

constexpr const char* kUsage =
    "usage: kestrel traffic --roads R (--tracks TRACKS.csv | --matched MATCHED.csv)\n"
    "                       [--chronicles FILE...] [--events OUT.jsonl] [--geojson OUT.geojson]\n"
    "                       [--explain] [--skip-bad-rows]\n"
    "  R: .sqlite, .osm, .osm.pbf or .geojson road network\n"
    "  TRACKS.csv: header with t,track_id,lat,lon (rows in time order within each track)\n"
    "  MATCHED.csv: output of `kestrel gis match` (optional columns crossing_id, lat, lon)\n"
    "  --chronicles: chronicle files (default: the standard traffic chronicles)\n"
    "  --events: write events there instead of stdout (OUT.jsonl.partial until the run has finished);\n"
    "            --explain: add \"because\" to each event\n"
    "  --geojson: also write the events as a GeoJSON FeatureCollection of Points (where each happened:\n"
    "            the crossing's centre, or the event's first car at its end), written when the run has finished\n"
    "  a malformed CSV row stops the run (file:line:column on stderr, exit 2); --skip-bad-rows leaves\n"
    "  such rows out instead, reports each with its line and counts them (\"skipped_rows\")\n"
    "  --mqtt HOST:PORT [--fleet F] [--name V]: also publish each event on the fleet bus (docs/FLEET.md)\n"
    "\n"
    "       kestrel traffic --roads R --from-mqtt HOST:PORT [--fleet F] [--client-id ID]\n"
    "                       [--until-offline] [--count N] [--idle S] [--hold S] [--track-rate HZ]\n"
    "                       [--matcher-lag S]\n"
    "                       [--chronicles FILE...] [--events OUT.jsonl] [--geojson OUT.geojson] [--explain]\n"
    "                       [--mqtt HOST:PORT [--name V]]\n"
    "  online: subscribes to the `track` messages of fleet F (default: default) and reasons on them as they\n"
    "  arrive (docs/TRAFFIC.md, \"Online from the fleet bus\"); events as they are recognised.\n"
    "  --client-id: a persistent session (the broker keeps the tracks while this is away or restarts)\n"
    "  stops on SIGINT/SIGTERM; --until-offline: once every vehicle that sent tracks has gone offline;\n"
    "  --count N: after N track messages; --idle S: S seconds (real time) without one\n"
    "  --hold S: a position waits until one S newer (track time) has arrived (default 1), to be put back in\n"
    "  time order; older ones are late (left out, reported)\n"
    "  --track-rate HZ: how often the tracks report (default 10): the reorder bound is fitted to it as\n"
    "  --tracks fits it to the file's slowest track\n"
    "  --matcher-lag S: the map matcher as `kestrel mission traffic --matcher-lag S` runs it, reorder bound\n"
    "  0.3 s (default: as --tracks)\n"
    "  --mqtt: publish each event back on the bus, as vehicle --name (default traffic)\n"
    "exit status: 0 ok, 1 failed, 2 bad usage or input\n";

constexpr std::size_t kSkippedShown = 20;

}  // namespace

int traffic_from_mqtt(const Args& a);  // cmd_traffic_mqtt.cpp

int cmd_traffic(const Words& words) {
  Args a(words,
         {"roads", "tracks", "matched", "chronicles", "events", "geojson", "mqtt", "fleet", "name", "from-mqtt", "client-id",
          "count", "idle", "hold", "matcher-lag", "track-rate"},
         {"explain", "skip-bad-rows", "strict", "until-offline"});
  if (a.help()) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals()[0] + "'\n" + kUsage);
  if (!a.get("roads")) throw UsageError(std::string("--roads is required\n") + kUsage);
  if (a.get("from-mqtt")) return traffic_from_mqtt(a);
  for (const char* o : {"client-id", "count", "idle", "hold", "matcher-lag", "track-rate"})
    if (a.get(o)) throw UsageError(std::string("--") + o + " goes with --from-mqtt HOST:PORT");
  if (a.flag("until-offline")) throw UsageError("--until-offline goes with --from-mqtt HOST:PORT");
  auto roads = a.get("roads");
  auto tracks = a.get("tracks");
  auto matched = a.get("matched");
  if (!roads) throw UsageError(std::string("--roads is required\n") + kUsage);
  if (!tracks == !matched) throw UsageError(std::string("give exactly one of --tracks and --matched\n") + kUsage);
  if (a.flag("strict") && a.flag("skip-bad-rows"))
    throw UsageError(std::string("--strict (the default) and --skip-bad-rows exclude each other\n") + kUsage);

  traffic::TrafficRunOptions o;
  o.roads = *roads;
  o.tracks = tracks.value_or("");
  o.matched = matched.value_or("");
  o.chronicle_files = a.all("chronicles");
  o.explain = a.flag("explain");
  o.csv.skip_bad_rows = a.flag("skip-bad-rows");

  // OUT never holds the events of another run or of an unfinished one: it goes now, the events grow in
  // OUT.partial once the inputs are read, and OUT.partial becomes OUT when the run has finished.
  // --mqtt: every event also goes to the fleet bus (docs/FLEET.md), as vehicle --name (default traffic).
  auto bus = fleet_reporters(a, {a.get_or("name", "traffic")});
  TrafficEventOut out(a.get("events"), a.get("geojson"), bus.empty() ? nullptr : bus.front().get(), false);
  std::size_t skipped = 0;
  std::uint64_t late = 0;
  Progress progress("traffic");
  traffic::TrafficSinks sinks;
  sinks.skipped_row = [&](const core::InputError& e) {
    if (++skipped <= kSkippedShown) std::fprintf(stderr, "kestrel traffic: warning: %s (row skipped)\n", e.what());
  };
  sinks.ready = [&] {
    if (skipped > kSkippedShown)
      std::fprintf(stderr, "kestrel traffic: warning: %zu more malformed rows skipped\n", skipped - kSkippedShown);
    out.open();
  };
  sinks.event = [&](const std::string& json) { out.event(json); };
  sinks.late = [&](std::string_view track, double t_s) {
    if (++late <= 10)
      std::fprintf(stderr, "kestrel traffic: warning: late position of track %.*s at t=%.3f (beyond the reorder bound)\n",
                   static_cast<int>(track.size()), track.data(), t_s);
  };
  sinks.progress = [&](double f) { progress.update(f); };

  const traffic::TrafficRunReport report = traffic::run(o, sinks);
  progress.finish();
  for (auto& b : bus) b->finish();
  out.finish();
  std::fprintf(stderr, "kestrel traffic: %s\n", report.summary_json().c_str());
  return kExitOk;
}

}  // namespace kestrel::cli
