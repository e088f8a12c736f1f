// `kestrel <area> <verb> [options]`: the one command-line front end of Kestrel.
// Exit status: 0 success, 1 the job failed, 2 bad usage or bad input (message on stderr).
#include <cstdio>
#include <exception>
#include <string_view>

#include "cli.hpp"
#include "commands.hpp"

namespace {

struct Area {
  std::string_view name;
  int (*run)(const kestrel::cli::Words&);
  std::string_view summary;
};

constexpr Area kAreas[] = {
    {"mission", kestrel::cli::cmd_mission, "plan and fly push-button missions in the simulator"},
    {"hcsm", kestrel::cli::cmd_hcsm, "run, check, test and draw SCXML statecharts"},
    {"gis", kestrel::cli::cmd_gis, "import, inspect, export road networks; map-match tracks"},
    {"traffic", kestrel::cli::cmd_traffic, "recognise traffic events from geolocated tracks"},
    {"chronicle", kestrel::cli::cmd_chronicle, "check chronicle definition files"},
    {"sim", kestrel::cli::cmd_sim, "serve a simulated vehicle over the flight command protocol"},
    {"station", kestrel::cli::cmd_station, "the web ground station: draw an area, fly it, watch it live, replay a run"},
    {"fleet", kestrel::cli::cmd_fleet, "watch the MQTT fleet bus the vehicles publish on"},
    {"kernel", kestrel::cli::cmd_kernel, "start the control kernel's node processes"},
    {"vision", kestrel::cli::cmd_vision, "detect people and vehicles, calibrate cameras, geolocate pixels, render frames"},
};

void usage(std::FILE* out) {
  std::fprintf(out, "usage: kestrel <area> <verb> [options]   (kestrel <area> --help for more; kestrel --version)\n\nareas:\n");
  for (const auto& a : kAreas)
    std::fprintf(out, "  %-10.*s %.*s\n", static_cast<int>(a.name.size()), a.name.data(),
                 static_cast<int>(a.summary.size()), a.summary.data());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return kestrel::cli::kExitBadInput;
  }
  std::string_view area = argv[1];
  if (area == "--help" || area == "-h" || area == "help") {
    usage(stdout);
    return 0;
  }
  if (area == "--version" || area == "version") {
    std::printf("kestrel %s (shared files: %s)\n", kestrel::cli::version(), kestrel::cli::share_dir().c_str());
    return 0;
  }
  kestrel::cli::Words words(argv + 2, argv + argc);
  for (const auto& a : kAreas) {
    if (a.name != area) continue;
    try {
      return a.run(words);
    } catch (const kestrel::cli::UsageError& e) {
      std::fprintf(stderr, "kestrel %s: %s\n", argv[1], e.what());
      return kestrel::cli::kExitBadInput;
    } catch (const kestrel::core::InputError& e) {
      std::fprintf(stderr, "kestrel %s: %s\n", argv[1], e.what());
      return kestrel::cli::kExitBadInput;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kestrel %s: error: %s\n", argv[1], e.what());
      return kestrel::cli::kExitJobFailed;
    }
  }
  std::fprintf(stderr, "kestrel: unknown area '%s'\n", argv[1]);
  usage(stderr);
  return kestrel::cli::kExitBadInput;
}
