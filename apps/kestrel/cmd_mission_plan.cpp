// kestrel mission plan: write a QGroundControl plan for an area, or a plan re-read (and re-timed or
// moved to another height), without flying it.
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/core/latlon.hpp"
#include "kestrel/tasks/area.hpp"
#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/plan.hpp"
#include "kestrel/tasks/plan_build.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace kestrel::cli {

namespace {

constexpr const char* kPlanHelp = R"(usage: kestrel mission plan (--area SPEC|FILE | --plan FILE.plan) [options] --out FILE.plan

Writes a QGroundControl plan (fileType "Plan": mission items, planned home, speeds, geofence, rally
points) without flying it. From --area: take-off at home, a survey of the area with its transects
expanded, return to launch. From --plan: the plan read and checked, written back (with --alt and
--speed applied). The file is written whole or not at all; the same input gives the same bytes.

options:
  --area SPEC|FILE   as for `kestrel mission run`
  --plan FILE.plan   a QGroundControl plan
  --home LAT,LON     planned home (with --area; default: 40 m south of the area)
  --alt M            height above home (default 30 with --area; the plan's own with --plan)
  --speed MPS        speed (default 8 with --area)
  --fov DEG, --overlap F   the camera, giving the line spacing (defaults 50, 0.2)
  --angle DEG        transect direction, clockwise from north (default: the longest edge)
  --turnaround M     straight run past the area at each transect end (default 0)
  --out FILE.plan    the plan to write
)";

}  // namespace

int mission_plan(const Words& words) {
  Args args(words, {"area", "plan", "home", "alt", "speed", "fov", "overlap", "angle", "turnaround", "out"}, {});
  if (args.help()) {
    std::fputs(kPlanHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals().front() + "'");
  const auto out = args.get("out");
  if (!out) throw UsageError("--out FILE.plan is required");
  if (args.get("area").has_value() == args.get("plan").has_value()) throw UsageError("give one of --area or --plan");
  const auto alt = args.get("alt") ? std::optional<double>(args.number("alt", 0)) : std::nullopt;
  const auto speed = args.get("speed") ? std::optional<double>(args.number("speed", 0)) : std::nullopt;
  if (alt && (*alt < 2 || *alt > 500)) throw UsageError("--alt must be between 2 and 500 m");
  if (speed && (*speed < 0.5 || *speed > 15)) throw UsageError("--speed must be between 0.5 and 15 m/s");

  tasks::Plan plan;
  if (auto p = args.get("plan")) {
    for (const char* o : {"area", "home", "fov", "overlap", "angle", "turnaround"})
      if (args.get(o)) throw UsageError(std::string("--") + o + " cannot be combined with --plan");
    plan = tasks::read_plan(*p);
    if (alt) tasks::set_plan_altitude(plan, *alt);
    if (speed) tasks::set_plan_speed(plan, *speed);
    tasks::plan_flight(plan, *p);  // refuse to write what cannot be flown
  } else {
    tasks::Area area;
    try {
      const auto a = *args.get("area");
      area = std::filesystem::is_regular_file(a) ? tasks::load_area_file(a) : tasks::parse_area_spec(a);
    } catch (const tasks::AreaError& e) {
      throw InputError(e.what());
    }
    gis::LatLonAlt home = tasks::default_home(area);
    if (auto h = args.get("home")) {
      const auto ll = core::parse_latlon(*h);
      if (!ll) throw UsageError("--home expects LAT,LON in degrees, got '" + *h + "'");
      home = {ll->lat_deg, ll->lon_deg, 0};
    }
    tasks::SurveySettings st;
    st.alt_m = alt.value_or(30.0);
    st.speed_mps = speed.value_or(8.0);
    tasks::CameraFootprint cam;
    cam.fov_across_deg = args.number("fov", cam.fov_across_deg);
    cam.overlap = args.number("overlap", cam.overlap);
    if (cam.fov_across_deg < 5 || cam.fov_across_deg > 150) throw UsageError("--fov must be in 5..150 degrees");
    if (cam.overlap < 0 || cam.overlap > 0.9) throw UsageError("--overlap must be in 0..0.9");
    st.line_spacing_m = cam.line_spacing_m(st.alt_m);
    st.footprint_frontal_m = st.line_spacing_m;
    if (args.get("angle")) st.angle_deg = args.number("angle", 0);
    st.turnaround_m = args.number("turnaround", 0);
    if (st.turnaround_m < 0 || st.turnaround_m > 500) throw UsageError("--turnaround must be in 0..500 m");
    plan = tasks::plan_from_area(area, home, st);
  }
  tasks::write_plan(plan, *out);
  const auto f = tasks::plan_flight(plan, *out);
  std::printf("plan written: %s (%zu items, %s, %zu path points, %.1f m/s)\n", out->c_str(), plan.items.size(),
              f.kind.c_str(), f.path_enu_m.size(), f.speed_mps);
  return kExitOk;
}

}  // namespace kestrel::cli
