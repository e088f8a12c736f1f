// kestrel mission run: plan and fly the push-button mission in the built-in simulator.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <utility>

#include "cli.hpp"
#include "commands.hpp"
#include "fleet_reporter.hpp"
#include "mission_cli.hpp"
#include "mission_building.hpp"
#include "mission_vehicle.hpp"
#include "monitor_rules.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/latlon.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/clock.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/failsafe.hpp"
#include "kestrel/tasks/inspection.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/mission_landing.hpp"
#include "kestrel/tasks/mission_report.hpp"
#include "kestrel/tasks/plan.hpp"
#include "kestrel/tasks/plan_flight.hpp"
#include "kestrel/tasks/resume.hpp"

namespace kestrel::cli {

int mission_plan(const Words& words);  // cmd_mission_plan.cpp
int mission_traffic(const Words& words);  // cmd_mission_traffic.cpp

namespace {

constexpr const char* kHelp = R"(usage: kestrel mission run [options]
       kestrel mission run [--scene SCENE.json] [--uavs N] [--plan FILE.plan | --area SPEC|FILE] [options]
       kestrel mission plan (--area SPEC|FILE | --plan FILE.plan) [options] --out FILE.plan

run without --plan, --area, --home or --realtime, or with --scene or --uavs: the search-and-rescue
mission for several UAVs (docs/MISSIONS.md): without a scene, the built-in two-UAV scene (11 bodies,
distractors, two pads). The area (the plan's survey polygon, --area, or the rectangle around the
scene's bodies) is split among the UAVs by sweep rate; UAV i takes off from and lands on the scene's
pad i and scans its part at its own height (--alt, + 12 m per UAV); thermal frames feed detection,
geolocation and one saliency map. Writes summary.json, saliency.geojson/.kml, paths.geojson/.kml,
report.png, scene.json (the scene flown), events.jsonl (bodies confirmed), and per UAV trace_uavI.jsonl and telemetry_uavI.csv (streamed while flying).
  --scene SCENE.json  bodies, distractors, pads, ground, wind, noise (format in docs/MISSIONS.md);
                      random:SEED for a seeded random scene (11 bodies, 3-6 distractors, two pads)
  --uavs N            how many UAVs fly (default 2; the scene needs a pad for each)
  --detector NAME     thesis (default: threshold, ellipse filter by eq. 2.1-2.2) or learned
  --utc-start ISO     UTC of the run's start for the telemetry's utc column (default 2026-01-01T00:00:00Z)

run with --plan, --area, --home or --realtime: plans a lawnmower scan of an area (or takes the path
of a QGroundControl plan) and flies it with one UAV in the built-in simulator, driven by the mission
chart: take-off, transit, scan, return, land. Writes trace.jsonl, telemetry.csv, summary.json and
flight.png into the output folder and prints a short summary.

The folder says whether the run finished: while it flies, a file INCOMPLETE stands there and the
trace grows a line at a time; telemetry.csv and flight.png are written whole at the end, then
summary.json (with "complete": true), then INCOMPLETE is removed. A run that is killed leaves
INCOMPLETE and no summary.json. Reusing a folder clears it: the previous run's outputs (the files named
above) are deleted when the flight starts (other files are left alone; a run refused for bad input,
exit status 2, changes nothing).

options:
  --plan FILE.plan   fly a QGroundControl plan as it says (docs/MISSIONS.md): its planned home,
                     take-off height, waypoints, survey transects (angle, spacing, turnaround,
                     entry, alternation), structure-scan orbits and speed; its geofence is checked
                     against the whole path before flying. --alt and --speed override it
  --area SPEC|FILE   lat1,lon1,lat2,lon2 (opposite corners), lat,lon;lat,lon;... (polygon), or a
                     QGroundControl .plan / GeoJSON file (default: built-in example area)
  --home LAT,LON     take-off and landing point (default: 40 m south of the area)
  --alt M            scan height above home in metres (default 30)
  --speed MPS        scan speed (default 8); transit flies at 10 m/s or this, if faster
  --fov DEG          camera across-track field of view (default 50)
  --overlap F        overlap between adjacent swaths, 0..0.9 (default 0.2)
  --chart FILE       mission chart (default: the shipped push_button_mission.scxml)
  --out DIR          output folder (default: a new folder under runs/); an existing one is
                     cleared of a previous run's outputs first
  --landing KIND     home (default: land at home on the navigation) or marker (vision-based landing
                     on the 1 m pad's ArUco marker at home; landing_error_m is then the true
                     distance from the pad's centre)
  --realtime         fly in real time instead of as fast as the machine allows
  --mqtt HOST:PORT   publish telemetry, chart transitions and (with --scene) confirmed bodies on the
                     fleet bus (docs/FLEET.md) while flying; the flight never waits for the broker
  --fleet F          the fleet's name in the topics (default: default)
  --name V           the vehicle's name on the bus (default: uav; the search-and-rescue UAVs are V-0, V-1, ...)
  --vehicle SPEC     sim (default: the built-in simulator) or mavlink:udp:HOST:PORT: Kestrel flies a
                     MAVLink autopilot as its companion computer (arming, take-off, guided velocity
                     set-points, landing; its failsafes end the mission: docs/MAVLINK.md), from the
                     autopilot's home (not with --home, --fault, --landing marker), in real time
  --sim-speed X      with --vehicle mavlink:...: the autopilot is a simulation running X times faster
                     than real time (kestrel sim serve --speed X); the mission's clock keeps pace
  --monitor 'NAME: FORMULA'
                     an execution-monitoring rule (metric temporal logic, docs/REASONING.md) over the
                     flight node's signals, e.g. 'low: always (in.scan -> state.alt_m > 10)';
                     repeatable. A violation is the chart event monitor.NAME and is listed in
                     summary.json ("monitor_violations")
  --monitors FILE    rules from a file, one 'NAME: FORMULA' per line ('#' starts a comment)
  --no-default-monitors
                     leave out the standard rules (scan_height, ceiling, speed_envelope, landing_done)
  --fault SPEC       inject a fault into the simulated UAV (repeatable): battery:PCT@T (charge set to
                     PCT % at T s), gps-off@T[-T2] (no GPS fix), link-off@T[-T2] (ground link down).
                     The chart's failsafes react (docs/MISSIONS.md "Failsafes")
  --building WAY_ID|FILE
                     inspect a building (docs/MISSIONS.md "Building inspection"): an OSM way id with
                     --osm FILE (XML or PBF), or a GeoJSON polygon file (properties height,
                     min_height). Orbits --facade-distance M (default 15) from every facade, layer by
                     layer (top first), the camera held on the facade; summary.json reports
                     facade_coverage. With --home, --fov, --overlap, --speed (default 4)
  --resume RUN_DIR   fly what an earlier run left (its resume.json): the same area, home, heights,
                     speeds, fence and rally points, from a little before where its scan stopped;
                     summary.json's coverage_all_runs counts every run. Not with --plan/--area/--home/
                     --alt/--speed/--fov/--overlap
)";

}  // namespace

std::filesystem::path default_out_dir() {
  // The CLI is where wall time enters: it only names the folder.
  std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  std::filesystem::path base = std::filesystem::path("runs") / (std::string("mission-") + stamp);
  auto p = base;
  for (int i = 2; std::filesystem::exists(p); ++i) p = base.string() + "-" + std::to_string(i);
  return p;
}

namespace {

gis::LatLonAlt parse_home(const std::string& s) {
  const auto h = core::parse_latlon(s);
  if (!h) throw UsageError("--home expects LAT,LON in degrees, got '" + s + "'");
  return {h->lat_deg, h->lon_deg, 0};
}

}  // namespace

bool is_run_output(const std::string& name) {
  auto numbered = [&](const std::string& stem, const std::string& ext) {
    if (name.size() <= stem.size() + ext.size() || name.compare(0, stem.size(), stem) != 0 ||
        name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
      return false;
    const std::string mid = name.substr(stem.size(), name.size() - stem.size() - ext.size());
    return mid.find_first_not_of("0123456789") == std::string::npos;
  };
  for (const char* f : {"summary.json", "flight.png", "telemetry.csv", "trace.jsonl", "report.png", "saliency.geojson",
                        "saliency.kml", "paths.geojson", "paths.kml", "events.jsonl", "scene.json", "resume.json"})
    if (name == f) return true;
  return numbered("trace_uav", ".jsonl") || numbered("telemetry_uav", ".csv");
}

void prepare_out_dir(const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create the output folder: " + ec.message());
  // The marker first: a kill between here and the end leaves it behind.
  core::write_file_atomic(out / kMarker,
                          "kestrel mission run is writing this folder, or was stopped before it finished: the "
                          "files here are not a complete run\n");
  std::vector<std::string> previous;
  for (const auto& entry : std::filesystem::directory_iterator(out, ec))
    if (is_run_output(entry.path().filename().string())) previous.push_back(entry.path().filename().string());
  for (const auto& name : previous) {
    std::filesystem::remove(out / name, ec);
    if (ec) throw std::runtime_error((out / name).string() + ": cannot remove the previous run's file: " + ec.message());
  }
}

namespace {

/// Streams the chart trace a line at a time (a kill loses at most the record being written). The
/// folder is prepared at the first record — the chart's initial macrostep, once the chart and the rules
/// have loaded — so a run refused for bad input leaves a reused folder as it was.
class LineTraceSink final : public hcsm::TraceSink {
 public:
  explicit LineTraceSink(std::filesystem::path out) : out_(std::move(out)) {}
  void macrostep(const hcsm::MacrostepRecord& r) override {
    if (!log_) {
      prepare_out_dir(out_);
      log_.emplace(out_ / "trace.jsonl");
    }
    log_->line(hcsm::to_json_line(r));
  }

 private:
  std::filesystem::path out_;
  std::optional<core::LineLog> log_;
};

}  // namespace

void configure_lawnmower(const Args& args, tasks::MissionConfig& cfg) {
  if (auto h = args.get("home")) cfg.home = parse_home(*h);
  cfg.alt_m = args.number("alt", cfg.alt_m);
  if (cfg.alt_m < 2 || cfg.alt_m > 500) throw UsageError("--alt must be between 2 and 500 m");
  cfg.scan_speed_mps = args.number("speed", cfg.scan_speed_mps);
  if (cfg.scan_speed_mps < 0.5 || cfg.scan_speed_mps > 15) throw UsageError("--speed must be between 0.5 and 15 m/s");
  cfg.transit_speed_mps = std::max(cfg.transit_speed_mps, cfg.scan_speed_mps);
  cfg.camera.fov_across_deg = args.number("fov", cfg.camera.fov_across_deg);
  if (cfg.camera.fov_across_deg < 5 || cfg.camera.fov_across_deg > 150) throw UsageError("--fov must be in 5..150 degrees");
  cfg.camera.overlap = args.number("overlap", cfg.camera.overlap);
  if (cfg.camera.overlap < 0 || cfg.camera.overlap > 0.9) throw UsageError("--overlap must be in 0..0.9");
}

namespace {

}  // namespace

tasks::PlanFlight config_from_plan(tasks::MissionConfig& cfg, const std::string& file, std::optional<double> alt,
                                   std::optional<double> speed) {
  const tasks::Plan plan = tasks::read_plan(file);
  tasks::PlanFlight f = tasks::plan_flight(plan, file, alt, speed);
  cfg.home = gis::LatLonAlt{f.home.lat_deg, f.home.lon_deg, 0};
  cfg.path_enu_m = f.path_enu_m;
  cfg.path_kind = f.kind;
  cfg.alt_m = f.takeoff_alt_m;
  cfg.scan_speed_mps = f.speed_mps;
  cfg.transit_speed_mps = std::max(cfg.transit_speed_mps, f.speed_mps);
  cfg.swath_m = f.swath_m;
  cfg.area = tasks::Area{};
  cfg.area.source = file;
  if (!f.survey_polygon_en.empty()) {
    const gis::LocalFrame frame(cfg.home.value());
    for (const auto& p : f.survey_polygon_en) cfg.area.vertices.push_back(frame.to_geodetic(gis::Enu{p.x(), p.y(), 0}));
  }
  // Every zone goes to the flight node (enforced in flight); the rally points are return targets.
  cfg.geofence = tasks::geofence_of(f, file);
  cfg.rally_en_m = f.rally_en;
  if (const auto st = tasks::structure_of(f)) cfg.structure = st->first, cfg.facade_camera = st->second;
  return f;
}

namespace {

int mission_run(const Words& words) {
  std::vector<std::string> values{"plan", "area", "home", "alt", "speed", "fov", "overlap", "chart", "out", "monitor",
                                  "monitors", "scene", "uavs", "detector", "utc-start", "fault", "resume", "building",
                                  "osm", "facade-distance", "landing", "vehicle", "sim-speed"};
  values.insert(values.end(), fleet_options().begin(), fleet_options().end());
  Args args(words, values, {"realtime", "no-default-monitors"});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals().front() + "'");
  const bool single = args.get("resume") || args.get("building") || !args.all("fault").empty() || args.get("vehicle");
  if (single && (args.get("scene") || args.get("uavs")))
    throw UsageError("--fault, --resume and --building fly one UAV: not with --scene or --uavs yet");
  if (args.get("scene") || args.get("uavs") ||
      !(single || args.get("plan") || args.get("area") || args.get("home") || args.flag("realtime")))
    return mission_sar(args);
  for (const char* o : {"detector", "utc-start"})
    if (args.get(o)) throw UsageError(std::string("--") + o + " is an option of the search-and-rescue mission (--scene)");

  tasks::MissionConfig cfg;
  std::optional<tasks::ResumeState> resumed;
  if (auto dir = args.get("resume")) {
    for (const char* o : {"plan", "area", "home", "alt", "speed", "fov", "overlap"})
      if (args.get(o)) throw UsageError(std::string("--") + o + " cannot be combined with --resume (the earlier run says it)");
    resumed = tasks::read_resume_json(std::filesystem::path(*dir) / "resume.json");
    cfg = tasks::resume_config(*resumed, (std::filesystem::path(*dir) / "resume.json").string());
  }
  cfg.chart = args.get_or("chart", chart_path("push_button_mission.scxml").string());
  for (const auto& spec : args.all("fault")) {
    try {
      cfg.faults.push_back(kernel::sim::parse_fault(spec));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--fault: ") + e.what());
    }
  }
  if (auto p = args.get("plan")) {
    for (const char* o : {"area", "home", "fov", "overlap"})
      if (args.get(o)) throw UsageError(std::string("--") + o + " cannot be combined with --plan (the plan says it)");
    std::optional<double> alt, speed;
    if (args.get("alt")) alt = args.number("alt", 0);
    if (args.get("speed")) speed = args.number("speed", 0);
    if (alt && (*alt < 2 || *alt > 500)) throw UsageError("--alt must be between 2 and 500 m");
    if (speed && (*speed < 0.5 || *speed > 15)) throw UsageError("--speed must be between 0.5 and 15 m/s");
    config_from_plan(cfg, *p, alt, speed);
  }
  try {
    if (auto a = args.get("area"); a && !args.get("plan")) {
      cfg.area = std::filesystem::is_regular_file(*a) ? tasks::load_area_file(*a) : tasks::parse_area_spec(*a);
    }
  } catch (const tasks::AreaError& e) {
    throw InputError(e.what());
  }
  if (args.get("building")) {
    for (const char* o : {"plan", "area", "alt", "resume"})
      if (args.get(o)) throw UsageError(std::string("--") + o + " cannot be combined with --building");
    configure_building(args, cfg);
  } else if (args.get("osm") || args.get("facade-distance")) {
    throw UsageError("--osm and --facade-distance go with --building");
  }
  if (!args.get("plan") && !resumed && !args.get("building")) configure_lawnmower(args, cfg);
  if (auto l = args.get("landing")) {
    tasks::parse_landing(*l);  // "home" or "marker", else exit 2 naming --landing
    cfg.landing = *l;
  }
  if (args.flag("no-default-monitors")) cfg.monitors.clear();
  add_monitor_rules(args, cfg.monitors);

  std::filesystem::path out = args.get("out") ? std::filesystem::path(*args.get("out")) : default_out_dir();
  LineTraceSink trace(out);
  const auto fleet = fleet_reporters(args, {args.get_or("name", "uav")});
  FleetReporter* bus = fleet.empty() ? nullptr : fleet.front().get();
  tasks::TelemetryObserver on_sample;
  if (bus) on_sample = [bus](const tasks::TelemetrySample& s) { bus->telemetry(s); };

  const double sim_speed = args.number("sim-speed", 1);
  if (!(sim_speed > 0 && sim_speed <= 100)) throw UsageError("--sim-speed must be in (0, 100]");
  if (args.get("sim-speed") && !args.get("vehicle")) throw UsageError("--sim-speed goes with --vehicle mavlink:...");
  if (args.get("vehicle") && args.get("vehicle") != "sim" && (args.get("home") || !cfg.faults.empty() || cfg.landing == "marker"))
    throw UsageError("--vehicle mavlink:... flies from the autopilot's home, without --home, --fault or --landing marker");
  MissionVehicle vehicle = mission_vehicle(args.get_or("vehicle", "sim"), sim_speed, cfg);

  std::unique_ptr<kernel::Clock> clock = std::move(vehicle.clock);  // a MAVLink autopilot's: real time
  if (!clock && args.flag("realtime")) clock = std::make_unique<kernel::SteadyClock>();
  if (!clock) clock = std::make_unique<kernel::VirtualClock>();

  Progress bar("mission");
  const tasks::MissionResult r = flying([&] {
    return tasks::run_mission(
        cfg, *clock, bus ? bus->trace(&trace) : &trace,
        [&](double t, const std::string& mode, double f) {
          char status[96];
          std::snprintf(status, sizeof status, "t=%6.1fs  %s", t, mode.c_str());
          bar.update(f, status);
        },
        on_sample);
  });
  bar.finish();
  if (bus) bus->finish();
  tasks::write_telemetry_csv(r, out / "telemetry.csv");
  tasks::render_flight_png(r, out / "flight.png");
  tasks::write_resume_json(tasks::resume_state(cfg, r, resumed ? &*resumed : nullptr), out / "resume.json");
  tasks::write_summary_json(r, cfg, out / "summary.json");  // last: its presence says the run finished
  std::filesystem::remove(out / kMarker);

  std::string modes;
  for (const auto& m : r.modes_visited) modes += (modes.empty() ? "" : " > ") + m;
  const bool landed = r.finished && r.landed;
  const bool ok = landed && r.outcome.empty();  // a failsafe that landed safely still ended the mission early
  if (landed && !r.outcome.empty())
    std::printf("mission ended early (failsafe): %s\n", r.outcome.c_str());
  else
    std::printf("mission %s: %s\n", ok ? "complete" : "FAILED",
                ok ? "landed" : (r.finished ? "chart finished but the vehicle is not on the ground" : "chart did not finish"));
  if (!r.failsafe_events.empty()) {
    std::string list;
    for (const auto& [t, e] : r.failsafe_events) {
      char one[96];
      std::snprintf(one, sizeof one, "%s%s at %.1f s", list.empty() ? "" : ", ", e.c_str(), t);
      list += one;
    }
    std::printf("  failsafes  %s\n", list.c_str());
  }
  std::printf("  modes      %s\n", modes.c_str());
  std::printf("  flight     %.1f s, %.0f m flown, scan %.0f m on %zu waypoints, line spacing %.1f m\n",
              r.flight_time_s, r.flown_length_m, r.planned_scan_length_m, r.scan_path_en.size(), r.line_spacing_m);
  if (r.facade)
    std::printf("  facades    %.1f%% of %zu cells seen by the camera\n", r.facade->fraction * 100, r.facade->cells);
  if (r.area_en.empty())
    std::printf("  path       %s, %zu points, landed %.2f m from home\n", cfg.path_kind.c_str(), r.scan_path_en.size(),
                r.landing_error_m);
  else
    std::printf("  coverage   %.1f%% of %.0f m2, landed %.2f m from home\n", r.coverage * 100,
                tasks::polygon_area_m2(r.area_en), r.landing_error_m);
  if (resumed && !r.area_en.empty())
    std::printf("  resumed    run %d of this mission: %.1f%% covered by all runs together\n", resumed->runs + 1,
                r.coverage_all_runs * 100);
  if (cfg.landing == "marker") std::printf("  landing    on the pad's marker, %.3f m from its centre\n", r.landing_error_m);
  if (r.violations.empty()) {
    std::printf("  monitor    %zu rules, no violation\n", r.monitored.size());
  } else {
    std::string list;
    const std::size_t shown = std::min<std::size_t>(r.violations.size(), 10);  // all in summary.json
    for (std::size_t i = 0; i < shown; ++i) {
      char one[160];
      std::snprintf(one, sizeof one, "%s%s at %.2f s", list.empty() ? "" : ", ", r.violations[i].rule.c_str(),
                    r.violations[i].t_s);
      list += one;
    }
    if (r.violation_count > shown) list += ", ... (summary.json)";
    std::printf("  monitor    %llu violation%s: %s\n", static_cast<unsigned long long>(r.violation_count),
                r.violation_count == 1 ? "" : "s", list.c_str());
  }
  std::printf("  output     %s/ (trace.jsonl telemetry.csv summary.json flight.png resume.json)\n", out.string().c_str());
  return ok ? kExitOk : kExitJobFailed;
}

}  // namespace

int cmd_mission(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h") {
    std::fputs(kHelp, words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  if (words[0] == "run") return mission_run(Words(words.begin() + 1, words.end()));
  if (words[0] == "plan") return mission_plan(Words(words.begin() + 1, words.end()));
  if (words[0] == "traffic") return mission_traffic(Words(words.begin() + 1, words.end()));
  throw UsageError("unknown verb '" + words[0] + "' (expected: run, plan, traffic)");
}

}  // namespace kestrel::cli
