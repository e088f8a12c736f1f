// kestrel station: the web ground station (apps/kestrel/station/, docs/STATION.md). The clocks the
// station is given live here: the system clock stamps messages (the page measures latency against
// it), the steady clock paces the flight.
#include <csignal>
#include <chrono>
#include <cstdio>
#include <thread>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/fleet/topics.hpp"
#include "station/server.hpp"
#include "station/station.hpp"

namespace kestrel::cli {

namespace {

constexpr const char* kHelp = R"(usage: kestrel station --port P [--token T] [--run DIR] [options]

The web ground station: serves a page at http://127.0.0.1:P/ where an operator draws (or loads from a
QGroundControl .plan or a GeoJSON file) an area, sees each UAV's part and path, and presses Fly: the
default two-UAV search-and-rescue mission of `kestrel mission run` flies it in the simulator while
every viewer watches live (positions, trails, camera footprints, coverage, bodies with certainty,
chart states, battery, failsafes, monitor violations). With --run, a finished run folder is replayed
with a time slider. Everything that commands needs the token (HTTP: Authorization: Bearer T; the
page: ?token=T in its address). Prints one line "station: listening on URL" when ready; stops on
SIGINT/SIGTERM. See docs/STATION.md.

options:
  --port P        TCP port (0: any free port, printed)
  --bind ADDR     address to listen on (default 127.0.0.1; anything else exposes the station)
  --token T       the token for commands (default: a random one, printed in the URL)
  --run DIR       replay a folder written by `kestrel mission run --out DIR`
  --roads FILE    a GeoJSON of roads drawn as the base map (default: a plain grid)
  --speed X       simulated seconds per wall second for flights (default 10; 0: as fast as possible)
  --mqtt HOST:PORT  also show every vehicle on this MQTT fleet bus (docs/FLEET.md): positions, trails,
                  chart states, online/offline/lost, bodies, traffic events on the map
  --fleet F       the fleet to watch (default +: every fleet)
  --client-id ID  a persistent MQTT session (the broker keeps what is published while the station is away)
)";

}  // namespace

int cmd_station(const Words& words) {
  Args args(words, {"port", "bind", "token", "run", "roads", "speed", "mqtt", "fleet", "client-id"}, {});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals()[0] + "'");
  if (!args.get("port")) throw UsageError("--port P is required (0: any free port)");
  const double port = args.number("port", 0);
  if (port < 0 || port > 65535 || port != static_cast<int>(port)) throw UsageError("--port must be 0 to 65535");
  station::StationConfig c;
  c.chart = chart_path("push_button_mission.scxml");
  c.model_dir = model_dir();
  c.web_dir = installed() ? share_dir() / "station" : share_dir() / "apps/kestrel/station/web";
  c.token = args.get_or("token", random_token());
  if (c.token.empty()) throw UsageError("--token must not be empty");
  if (auto r = args.get("run")) c.run_dir = *r;
  if (auto r = args.get("roads")) c.roads = *r;
  c.speed = args.number("speed", 10);
  if (c.speed < 0) throw UsageError("--speed must be 0 or more");
  c.wall_ms = [] {
    return std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  c.steady_s = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  c.sleep_s = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
  const std::string bind = args.get_or("bind", "127.0.0.1");
  if (auto m = args.get("mqtt")) {
    fleet::parse_broker(*m, "--mqtt");  // a bad address is exit status 2 before anything listens
    c.mqtt = *m;
  } else if (args.get("fleet") || args.get("client-id")) {
    throw UsageError("--fleet and --client-id need --mqtt HOST:PORT");
  }
  c.fleet = args.get_or("fleet", "+");
  if (c.fleet != "+" && !fleet::valid_name(c.fleet)) throw UsageError("--fleet: 1-64 of [A-Za-z0-9_.-], or + for every fleet");
  c.mqtt_client_id = args.get_or("client-id", "");
  if (args.get("client-id") && !fleet::valid_name(c.mqtt_client_id)) throw UsageError("--client-id: 1-64 of [A-Za-z0-9_.-]");

  // SIGINT/SIGTERM are waited for here; every thread started below inherits them blocked.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  station::Station st(c);
  std::unique_ptr<station::Server> server;
  try {
    server = std::make_unique<station::Server>(st, bind, static_cast<unsigned short>(port));
  } catch (const std::system_error& e) {
    std::fprintf(stderr, "kestrel station: cannot listen on %s:%d: %s\n", bind.c_str(), static_cast<int>(port), e.what());
    return kExitJobFailed;
  }
  server->start();
  const std::string host = bind.find(':') != std::string::npos ? "[" + bind + "]" : bind;
  std::printf("station: listening on http://%s:%u/?token=%s\n", host.c_str(), server->port(), c.token.c_str());
  std::printf("station: commands need the token (Authorization: Bearer %s)%s\n", c.token.c_str(),
              c.run_dir ? (", replaying " + c.run_dir->string()).c_str() : "");
  if (!c.mqtt.empty()) std::printf("station: fleet bus %s, fleet %s\n", c.mqtt.c_str(), c.fleet.c_str());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&sigs, &sig);
  server->stop();
  std::fprintf(stderr, "kestrel station: stopped (%d run%s, %zu messages published)\n", st.runs(), st.runs() == 1 ? "" : "s",
               st.published());
  return kExitOk;
}

}  // namespace kestrel::cli
