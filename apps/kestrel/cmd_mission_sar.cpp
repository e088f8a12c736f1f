// kestrel mission run as search and rescue: reads the scene and the area, streams each UAV's trace
// and telemetry into the output folder while the mission flies (tasks::run_sar_mission), then writes
// the map, the paths, the report picture and summary.json (last), and prints a summary.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <optional>

#include "cli.hpp"
#include "commands.hpp"
#include "fleet_reporter.hpp"
#include "mission_cli.hpp"
#include "monitor_rules.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/kernel/monitor_rule.hpp"
#include "kestrel/tasks/mission_landing.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/sar.hpp"
#include "kestrel/tasks/sar_report.hpp"

namespace kestrel::cli {

namespace {

/// The output folder, prepared (marker set, previous outputs cleared) when the first chart has
/// started: a run refused for bad input leaves it as it was.
class SarOutputs {
 public:
  SarOutputs(std::filesystem::path dir, double utc_start) : dir_(std::move(dir)), utc_start_(utc_start) {}
  const std::filesystem::path& dir() const { return dir_; }
  void ensure() {
    if (prepared_) return;
    prepare_out_dir(dir_);
    prepared_ = true;
  }
  hcsm::TraceSink* trace(int uav) {
    auto& s = sinks_[uav];
    if (!s) s = std::make_unique<Sink>(this, dir_ / ("trace_uav" + std::to_string(uav) + ".jsonl"));
    return s.get();
  }
  void telemetry(int uav, const tasks::TelemetrySample& sample) {
    auto& log = telemetry_[uav];
    if (!log) {
      ensure();
      log = std::make_unique<core::LineLog>(dir_ / ("telemetry_uav" + std::to_string(uav) + ".csv"));
      log->line(tasks::telemetry_header());
    }
    log->line(tasks::telemetry_line(sample, utc_start_));
  }
  void event(const tasks::SarEventRecord& e) {
    ensure();
    if (!events_) events_ = std::make_unique<core::LineLog>(dir_ / "events.jsonl");
    events_->line("{\"uav\":" + std::to_string(e.uav) + "," + e.json.substr(1));
  }

 private:
  struct Sink final : hcsm::TraceSink {
    Sink(SarOutputs* o, std::filesystem::path p) : outputs(o), path(std::move(p)) {}
    void macrostep(const hcsm::MacrostepRecord& r) override {
      if (!log) {
        outputs->ensure();
        log = std::make_unique<core::LineLog>(path);
      }
      log->line(hcsm::to_json_line(r));
    }
    SarOutputs* outputs;
    std::filesystem::path path;
    std::unique_ptr<core::LineLog> log;
  };
  std::filesystem::path dir_;
  double utc_start_;
  bool prepared_ = false;
  std::map<int, std::unique_ptr<Sink>> sinks_;
  std::map<int, std::unique_ptr<core::LineLog>> telemetry_;
  std::unique_ptr<core::LineLog> events_;
};

/// YYYY-MM-DDTHH:MM:SS[.fff]Z as Unix seconds.
double parse_utc(const std::string& s) {
  std::tm tm{};
  double frac = 0;
  int consumed = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec, &consumed) != 6)
    throw UsageError("--utc-start expects YYYY-MM-DDTHH:MM:SSZ, got '" + s + "'");
  std::string rest = s.substr(consumed);
  if (!rest.empty() && rest[0] == '.') {
    size_t n = 1;
    while (n < rest.size() && std::isdigit(static_cast<unsigned char>(rest[n]))) ++n;
    frac = std::stod("0" + rest.substr(0, n));
    rest = rest.substr(n);
  }
  if (rest != "Z" || tm.tm_mon < 1 || tm.tm_mon > 12 || tm.tm_mday < 1 || tm.tm_mday > 31 || tm.tm_hour > 23 ||
      tm.tm_min > 59 || tm.tm_sec > 60)
    throw UsageError("--utc-start expects YYYY-MM-DDTHH:MM:SSZ (UTC), got '" + s + "'");
  tm.tm_year -= 1900, tm.tm_mon -= 1;
  return static_cast<double>(timegm(&tm)) + frac;
}

/// --scene FILE, or random:SEED for a seeded random scene (the figures' scenes).
tasks::SarScene scene_of(const std::string& spec) {
  if (spec.rfind("random:", 0) != 0) return tasks::read_sar_scene(spec);
  const std::string n = spec.substr(7);
  if (n.empty() || n.size() > 9 || n.find_first_not_of("0123456789") != std::string::npos)
    throw UsageError("--scene random:SEED expects a whole number of up to 9 digits, got '" + n + "'");
  return tasks::random_sar_scene(std::stoull(n));
}

}  // namespace

int mission_sar(const Args& args) {
  if (args.get("home")) throw UsageError("--home cannot be combined with --scene: each UAV flies from its pad");
  if (args.flag("realtime")) throw UsageError("--realtime flies one UAV; the search-and-rescue mission runs in lockstep");
  tasks::SarConfig cfg;
  cfg.mission.chart = args.get_or("chart", chart_path("push_button_mission.scxml").string());
  cfg.model_dir = model_dir();
  cfg.uavs = static_cast<int>(args.number("uavs", 2));
  if (cfg.uavs < 1 || cfg.uavs > 8 || cfg.uavs != args.number("uavs", 2)) throw UsageError("--uavs must be 1 to 8");
  cfg.detector = args.get_or("detector", "thesis");
  if (cfg.detector != "thesis" && cfg.detector != "learned") throw UsageError("--detector must be thesis or learned");
  if (auto u = args.get("utc-start")) cfg.utc_start_s = parse_utc(*u);
  try {
    cfg.scene = args.get("scene") ? scene_of(*args.get("scene")) : tasks::default_sar_scene();
    if (auto p = args.get("plan")) {
      if (args.get("area")) throw UsageError("--area cannot be combined with --plan (the plan's survey is the area)");
      std::optional<double> alt, speed;
      if (args.get("alt")) alt = args.number("alt", 0);
      if (args.get("speed")) speed = args.number("speed", 0);
      const auto f = config_from_plan(cfg.mission, *p, alt, speed);
      if (cfg.mission.area.vertices.empty())
        throw core::InputError(*p, "mission.items: expected a survey item (its polygon is the search area)");
      cfg.mission.path_enu_m.clear();
      if (f.survey_alt_m > 0 && !alt) cfg.mission.alt_m = f.survey_alt_m;  // the survey's height, not the take-off's
      cfg.mission.geofence = {};
      const gis::LocalFrame home(gis::LatLonAlt{f.home.lat_deg, f.home.lon_deg, 0});
      for (const auto& z : f.fence) {
        tasks::SarFenceZone sz;
        sz.inclusion = z.inclusion;
        for (const auto& q : z.polygon_en) sz.polygon.push_back(home.to_geodetic(gis::Enu{q.x(), q.y(), 0}));
        sz.centre = home.to_geodetic(gis::Enu{z.center_en.x(), z.center_en.y(), 0});
        sz.radius_m = z.radius_m;
        cfg.fence.push_back(sz);
      }
      for (const char* o : {"fov", "overlap"})
        if (args.get(o)) throw UsageError(std::string("--") + o + " cannot be combined with --plan (the plan says it)");
    } else {
      if (auto a = args.get("area"))
        cfg.mission.area = std::filesystem::is_regular_file(*a) ? tasks::load_area_file(*a) : tasks::parse_area_spec(*a);
      else
        cfg.mission.area = args.get("scene") ? tasks::scene_area(cfg.scene) : tasks::default_area();
      configure_lawnmower(args, cfg.mission);
    }
    if (args.flag("no-default-monitors")) cfg.mission.monitors.clear();
    add_monitor_rules(args, cfg.mission.monitors);
    if (auto l = args.get("landing")) {  // each UAV on its pad's marker (mission_landing.hpp)
      tasks::parse_landing(*l);
      cfg.mission.landing = *l;
    }
    tasks::validate_sar(cfg);
  } catch (const tasks::AreaError& e) {
    throw InputError(e.what());
  }

  SarOutputs out(args.get("out") ? std::filesystem::path(*args.get("out")) : default_out_dir(), cfg.utc_start_s);
  std::vector<std::string> names;
  for (int i = 0; i < cfg.uavs; ++i) names.push_back(args.get_or("name", "uav") + "-" + std::to_string(i));
  const auto bus = fleet_reporters(args, names);  // empty without --mqtt
  tasks::SarObserver obs;
  obs.trace = [&](int i) { return bus.empty() ? out.trace(i) : bus[i]->trace(out.trace(i)); };
  obs.telemetry = [&](int i, const tasks::TelemetrySample& s) {
    out.telemetry(i, s);
    if (!bus.empty()) bus[i]->telemetry(s);
  };
  obs.event = [&](const tasks::SarEventRecord& e) {
    out.event(e);
    if (!bus.empty() && e.uav >= 0 && e.uav < static_cast<int>(bus.size())) bus[e.uav]->saliency(e.t_s, e.json);
  };
  Progress bar("search and rescue");
  obs.progress = [&](double t, const std::string& modes, double f) {
    char status[96];
    std::snprintf(status, sizeof status, "t=%6.1fs  %s", t, modes.c_str());
    bar.update(f, status);
  };
  kernel::VirtualClock clock;
  const auto wall0 = std::chrono::steady_clock::now();  // wall time, for the printed summary only
  const tasks::SarResult r = flying([&] { return tasks::run_sar_mission(cfg, clock, obs); });
  bar.finish();
  for (const auto& b : bus) b->finish();
  out.ensure();
  core::write_file_atomic(out.dir() / "scene.json", tasks::sar_scene_json(cfg.scene));
  tasks::write_path_files(r, cfg, out.dir());
  tasks::write_saliency_files(r, cfg, out.dir());
  tasks::render_sar_report_png(r, cfg, out.dir() / "report.png");
  tasks::write_sar_summary_json(r, cfg, out.dir() / "summary.json");  // last: its presence says the run finished
  std::filesystem::remove(out.dir() / kMarker);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  std::printf("search and rescue %s: %d UAV%s, %s\n", r.all_landed ? "complete" : "FAILED", cfg.uavs,
              cfg.uavs == 1 ? "" : "s", r.all_landed ? "all landed" : "not every UAV landed");
  for (const auto& u : r.uavs)
    std::printf("  uav %d      %.0f m high, spacing %.1f m, %.1f s flight, %.0f m flown, %d frames, landed %.2f m from pad %d\n",
                u.id, u.scan_alt_m, u.line_spacing_m, u.flight.flight_time_s, u.flight.flown_length_m, u.frames,
                u.flight.landing_error_m, u.id);
  std::printf("  bodies     %d of %zu found, %d false positive%s, mean error %.2f m\n", r.bodies_found,
              cfg.scene.bodies.size(), r.false_positives, r.false_positives == 1 ? "" : "s", r.mean_error_m);
  std::printf("  coverage   %.1f%% of %.0f m2, closest approach %.1f m (limit %.0f m)\n", r.coverage * 100,
              tasks::polygon_area_m2(r.area_en), r.min_separation_m, cfg.min_separation_m);
  std::uint64_t violations = 0;
  for (const auto& u : r.uavs) violations += u.flight.violation_count;
  std::printf("  monitor    %zu rules, %s\n", r.uavs.front().flight.monitored.size(),
              violations ? (std::to_string(violations) + " violations (summary.json)").c_str() : "no violation");
  std::printf("  time       %.1f s simulated in %.1f s\n", r.sim_time_s, wall);
  std::printf("  output     %s/ (summary.json saliency.geojson report.png paths.kml trace_uav*.jsonl telemetry_uav*.csv)\n",
              out.dir().string().c_str());
  return r.all_landed && r.separation_violations == 0 ? kExitOk : kExitJobFailed;
}

}  // namespace kestrel::cli
