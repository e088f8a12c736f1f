// kestrel mission traffic --roads ROADS --fcd FCD.xml --area AREA.geojson --out DIR [options]: the
// traffic-watch mission (tasks::run_traffic_mission). Streams DIR/tracks.csv (t,track_id,lat,lon, as the
// tracker produces them), DIR/positions.csv (the same with each position's covariance), DIR/events.jsonl
// (the `kestrel traffic` event contract, as recognised), DIR/event_latency.csv, DIR/telemetry.jsonl and
// the chart's DIR/trace.jsonl; at the end DIR/tracks_map.csv (each track's simulated vehicle: for
// scoring), DIR/scene.png and DIR/summary.json (last). Files written while running carry .partial until
// the run has finished. With --mqtt every UAV publishes on the fleet bus (docs/FLEET.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "fleet_reporter.hpp"
#include "mission_cli.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/fleet/track.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/traffic_mission.hpp"
#include "kestrel/traffic/event_json.hpp"

namespace kestrel::cli {
namespace {

constexpr const char* kHelp =
    "usage: kestrel mission traffic --roads ROADS --fcd FCD.xml --area AREA.geojson --out DIR\n"
    "                               [--alt M] [--rate HZ] [--fov DEG] [--seed N] [--start S] [--end S]\n"
    "                               [--chart FILE] [--matcher-lag S] [--mqtt HOST:PORT [--fleet F] [--name V]]\n"
    "  ROADS: road network (.geojson, .sqlite, .osm, .osm.pbf); FCD.xml: SUMO --fcd-output written with\n"
    "  --fcd-output.geo true (x = longitude, y = latitude); AREA: a GeoJSON Polygon to watch.\n"
    "  UAVs hover at --alt (default 80 m) over a grid of camera footprints covering the area (640x480,\n"
    "  --fov 90 deg); frames at --rate (default 10 Hz) are rendered, tracked, geolocated and reasoned on\n"
    "  online; the chart (default traffic_watch.scxml) receives traffic.<event> and may point a PTU.\n"
    "  Writes DIR/tracks.csv, positions.csv, events.jsonl (and events.geojson), event_latency.csv, telemetry.jsonl, trace.jsonl,\n"
    "  tracks_map.csv, scene.png, summary.json.\n"
    "  --mqtt: every UAV publishes on the fleet bus (docs/FLEET.md) as V-0, V-1, ... (default uav-0, ...):\n"
    "  telemetry, state and status each; V-0 also the chart's transitions, every tracked position (track)\n"
    "  and every traffic event (event). The outputs are the same with and without it.\n"
    "exit status: 0 ok, 1 failed, 2 bad usage or input\n";

// The value the CSV holds: what a subscriber reading the bus must see to run as on tracks.csv.
double as_written(const std::string& text) { return std::strtod(text.c_str(), nullptr); }

// A line log written as NAME.partial and renamed to NAME when the run has finished.
struct PartialLog {
  std::filesystem::path final_path;
  std::unique_ptr<core::LineLog> log;
  explicit PartialLog(std::filesystem::path p) : final_path(std::move(p)) {
    log = std::make_unique<core::LineLog>(final_path.string() + ".partial");
  }
  void finish() {
    log.reset();
    std::filesystem::rename(final_path.string() + ".partial", final_path);
  }
};

struct TraceLog final : hcsm::TraceSink {
  explicit TraceLog(PartialLog& l) : log(l) {}
  void macrostep(const hcsm::MacrostepRecord& r) override {
    mode.clear();
    for (const auto& s : r.configuration) mode += (mode.empty() ? "" : ",") + s;
    log.log->line(hcsm::to_json_line(r));
  }
  PartialLog& log;
  std::string mode;  ///< the chart's active states, for the bus's telemetry
};

std::string num(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace

int mission_traffic(const Words& words);  // cmd_mission.cpp dispatches here

int mission_traffic(const Words& words) {
  std::vector<std::string> values{"roads", "fcd", "area", "out", "alt", "rate", "fov", "seed", "start", "end", "chart", "matcher-lag"};
  values.insert(values.end(), fleet_options().begin(), fleet_options().end());
  Args a(words, values, {});
  if (a.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals().front() + "'");
  for (const char* o : {"roads", "fcd", "area", "out"})
    if (!a.get(o)) throw UsageError(std::string("--") + o + " is required (see kestrel mission traffic --help)");
  tasks::TrafficMissionConfig cfg;
  cfg.alt_m = a.number("alt", cfg.alt_m);
  cfg.rate_hz = a.number("rate", cfg.rate_hz);
  cfg.hfov_deg = a.number("fov", cfg.hfov_deg);
  cfg.seed = static_cast<std::uint64_t>(a.number("seed", 1));
  cfg.start_s = a.number("start", -1);
  cfg.end_s = a.number("end", -1);
  cfg.matcher_lag_s = a.number("matcher-lag", cfg.matcher_lag_s);
  if (!(cfg.alt_m >= 10 && cfg.alt_m <= 1000)) throw UsageError("--alt must be within [10, 1000] m");
  if (!(cfg.rate_hz >= 1 && cfg.rate_hz <= 100)) throw UsageError("--rate must be within [1, 100] Hz");
  if (!(cfg.hfov_deg >= 10 && cfg.hfov_deg <= 120)) throw UsageError("--fov must be within [10, 120] degrees");
  if (!(cfg.matcher_lag_s >= 0 && cfg.matcher_lag_s <= 30)) throw UsageError("--matcher-lag must be within [0, 30] s");
  cfg.chart = a.get_or("chart", chart_path("traffic_watch.scxml").string());

  // Inputs first: nothing is written for bad input.
  const gis::RoadNetwork roads = gis::load_road_network(*a.get("roads"));
  cfg.area = tasks::load_area_file(*a.get("area"));
  const vision::FcdScene fcd(vision::read_fcd(*a.get("fcd")));
  if (fcd.steps().empty()) throw InputError(*a.get("fcd") + ": no timesteps");
  const std::size_t n_uavs = tasks::place_traffic_uavs(cfg).size();
  (void)flying([&] { return hcsm::load_chart(cfg.chart); });
  std::vector<std::string> names;
  for (std::size_t i = 0; i < n_uavs; ++i) names.push_back(a.get_or("name", "uav") + "-" + std::to_string(i));
  const auto bus = fleet_reporters(a, names);  // empty without --mqtt

  const std::filesystem::path out = *a.get("out");
  std::filesystem::create_directories(out);
  PartialLog tracks(out / "tracks.csv"), positions(out / "positions.csv"), events(out / "events.jsonl"),
      latency(out / "event_latency.csv"), telemetry(out / "telemetry.jsonl"), trace(out / "trace.jsonl");
  tracks.log->line("t,track_id,lat,lon");
  positions.log->line("t,track_id,lat,lon,cov_nn_m2,cov_ne_m2,cov_ee_m2,view,colour");
  latency.log->line("emitted_s,event,latency_s,after_event_s");
  TraceLog trace_sink(trace);
  tasks::TrafficMissionSinks sinks;
  sinks.position = [&](const vision::TrackPoint& p) {
    const std::string head = num(p.t_s, 3) + "," + std::to_string(p.track_id) + "," + num(p.position.lat_deg, 8) + "," +
                             num(p.position.lon_deg, 8);
    tracks.log->line(head);
    if (!bus.empty()) {
      fleet::TrackFix f{as_written(num(p.t_s, 3)), std::to_string(p.track_id), as_written(num(p.position.lat_deg, 8)),
                        as_written(num(p.position.lon_deg, 8)),
                        std::array<double, 3>{p.cov_ne_m2(0, 0), p.cov_ne_m2(0, 1), p.cov_ne_m2(1, 1)}};
      bus.front()->track(f);
    }
    positions.log->line(head + "," + num(p.cov_ne_m2(0, 0), 4) + "," + num(p.cov_ne_m2(0, 1), 4) + "," + num(p.cov_ne_m2(1, 1), 4) +
                        "," + std::to_string(p.view) + "," + (p.colour ? "1" : "0"));
  };
  sinks.event = [&](const tasks::TrafficEventRecord& e) {
    events.log->line(e.json);
    latency.log->line(num(e.emitted_s, 3) + "," + e.name + "," + num(e.latency_s, 3) + "," + num(e.after_event_s, 3));
    if (!bus.empty()) bus.front()->event(e.emitted_s, e.json);  // with lat/lon, as in events.jsonl
  };
  sinks.telemetry = [&](const std::string& line) { telemetry.log->line(line); };
  sinks.trace = bus.empty() ? static_cast<hcsm::TraceSink*>(&trace_sink) : bus.front()->trace(&trace_sink);
  if (!bus.empty())
    sinks.uav_frame = [&](double t, int i, const vision::VehiclePose& pose, const vision::PtuAngles& ptu) {
      tasks::TelemetrySample s;
      s.t_s = t;
      s.position = pose.position;
      s.position.alt_m = pose.position.alt_m - cfg.ground_alt_m;  // above home (the ground)
      s.yaw_deg = pose.yaw_deg;
      s.mode = trace_sink.mode;
      s.on_ground = false;  // the UAVs hover over the area the whole mission
      s.pan_deg = ptu.pan_deg;
      s.tilt_deg = ptu.tilt_deg;
      bus[static_cast<std::size_t>(i)]->telemetry(s);
    };
  const tasks::TrafficMissionResult r = flying([&] { return tasks::run_traffic_mission(cfg, roads, fcd, sinks); });
  for (PartialLog* l : {&tracks, &positions, &events, &latency, &telemetry, &trace}) l->finish();
  for (const auto& b : bus) b->finish();
  std::string map = "track_id,vehicle\n";
  for (const auto& [track, vehicle] : r.truth.track_vehicle) map += track + "," + vehicle + "\n";
  core::write_file_atomic(out / "tracks_map.csv", map);
  std::vector<std::string> lines;  // the events again as GeoJSON Points, as `kestrel traffic --geojson` writes them
  for (const auto& e : r.events) lines.push_back(e.json);
  core::write_file_atomic(out / "events.geojson", traffic::events_geojson(lines));
  tasks::write_traffic_picture(out / "scene.png", roads, cfg, r);
  const std::string summary = tasks::traffic_summary_json(cfg, r);
  core::write_file_atomic(out / "summary.json", summary);
  std::printf("%zu UAV(s), %llu frames, %zu tracks, %zu events; geolocation RMS %.2f m, %llu identity switches in %.1f "
              "vehicle-minutes\n",
              r.uavs.size(), static_cast<unsigned long long>(r.frames), r.tracks.size(), r.events.size(), r.truth.rms_m,
              static_cast<unsigned long long>(r.truth.identity_switches), r.truth.vehicle_minutes);
  return kExitOk;
}

}  // namespace kestrel::cli
