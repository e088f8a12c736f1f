// The consumer of an installed Kestrel (built with find_package or with pkg-config): loads the
// installed vision-node chart with its declared bindings, runs a short event script on it, converts
// a point with the GIS module and refuses a bad operator area through the one input-error type.
// Prints what it saw; exit status 0 only when everything behaved as documented.
#include <cstdio>
#include <string>

#include "kestrel/core/input_error.hpp"
#include "kestrel/gis/geodesy.hpp"
#include "kestrel/hcsm/declared_bindings.hpp"
#include "kestrel/hcsm/script.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/tasks/area.hpp"

#include <sstream>

int main(int argc, char** argv) {
  std::string charts = argc > 1 ? argv[1] :
#ifdef KESTREL_CHART_DIR
                                  KESTREL_CHART_DIR;
#else
                                  ".";
#endif
  using namespace kestrel;
  auto declared = hcsm::load_declared_chart(charts + "/vision_node.scxml");
  if (!declared.host) return std::printf("no bindings beside the installed chart\n"), 1;
  hcsm::EventScript script = hcsm::parse_event_script(
      R"({"events":[{"event":{"name":"link.flight_up"}},{"event":{"name":"flight.airborne"},"after":100}]})",
      "consumer-script");
  std::ostringstream trace;
  hcsm::JsonlTraceSink sink(trace);
  hcsm::RunOptions o;
  o.trace = &sink;
  o.host = declared.host.get();
  o.max_time = std::chrono::seconds(1);
  auto r = hcsm::run_script(declared.chart, script, o);
  bool pointed = trace.str().find("point_ptu(0, -90)") != std::string::npos;
  std::printf("chart %s: %d steps, pointed down: %s\n", declared.chart->name().c_str(), r.steps, pointed ? "yes" : "no");

  gis::LocalFrame frame({58.3950, 15.5780, 0});
  auto p = frame.to_geodetic(gis::Enu{100, 0, 0});
  std::printf("100 m east of home: %.6f, %.6f\n", p.lat_deg, p.lon_deg);

  bool refused = false;
  try {
    tasks::parse_area_spec("not an area");
  } catch (const core::InputError& e) {
    refused = true;
    std::printf("bad area refused: %s\n", e.what());
  }
  return pointed && refused && p.lon_deg > 15.5780 ? 0 : 1;
}
