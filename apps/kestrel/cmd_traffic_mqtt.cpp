// kestrel traffic --roads R --from-mqtt HOST:PORT ...: the traffic reasoning subscribed to the fleet bus
// (docs/TRAFFIC.md, "Online from the fleet bus"). Every `track` message of the fleet goes, as it
// arrives, through the hold buffer into the pipeline `kestrel traffic --tracks` runs (OnlineTraffic);
// events are written as they are recognised (stdout, or --events OUT.jsonl: OUT.jsonl.partial until the
// run has stopped) and, with --mqtt, published back on the bus. Stops on SIGINT/SIGTERM, --count,
// --idle or --until-offline; then the held positions are released and the pipeline finished.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "cli.hpp"
#include "fleet_reporter.hpp"
#include "kestrel/fleet/subscriber.hpp"
#include "kestrel/fleet/track.hpp"
#include "kestrel/gis/road_network.hpp"
#include "traffic_online.hpp"

namespace kestrel::cli {

namespace {

std::atomic<bool> g_stop_traffic{false};
extern "C" void on_traffic_signal(int) { g_stop_traffic = true; }

double non_negative(const Args& a, const char* name, double fallback, double most) {
  const double v = a.number(name, fallback);
  if (!(v >= 0 && v <= most)) throw UsageError(std::string("--") + name + " must be within [0, " + std::to_string(static_cast<long long>(most)) + "]");
  return v;
}

}  // namespace

int traffic_from_mqtt(const Args& a);  // cmd_traffic.cpp dispatches here

int traffic_from_mqtt(const Args& a) {
  for (const char* o : {"tracks", "matched"})
    if (a.get(o)) throw UsageError(std::string("--from-mqtt and --") + o + " exclude each other");
  if (a.flag("skip-bad-rows")) throw UsageError("--skip-bad-rows is for CSV input (a malformed message is always skipped)");
  fleet::SubscriberOptions so;
  so.broker = fleet::parse_broker(*a.get("from-mqtt"), "--from-mqtt");
  so.fleet = a.get_or("fleet", "default");
  if (!fleet::valid_name(so.fleet)) throw UsageError("--fleet expects 1-64 of [A-Za-z0-9_.-], got '" + so.fleet + "'");
  so.client_id = a.get_or("client-id", "");
  if (!so.client_id.empty() && !fleet::valid_name(so.client_id)) throw UsageError("--client-id expects 1-64 of [A-Za-z0-9_.-]");
  const double count = non_negative(a, "count", 0, 1e15);
  if (count != static_cast<double>(static_cast<long long>(count))) throw UsageError("--count must be a whole number");
  const double idle_s = non_negative(a, "idle", 0, 1e6);
  const bool until_offline = a.flag("until-offline");
  OnlineTrafficOptions oo;
  oo.chronicle_files = a.all("chronicles");
  oo.explain = a.flag("explain");
  oo.hold_s = non_negative(a, "hold", oo.hold_s, 60);
  if (a.get("matcher-lag")) oo.matcher_lag_s = non_negative(a, "matcher-lag", 0, 30);
  const double rate = a.number("track-rate", 10);
  if (!(rate >= 0.01 && rate <= 1000)) throw UsageError("--track-rate must be within [0.01, 1000] Hz");
  oo.fix_interval_s = 1 / rate;
  if (a.get("name") && !a.get("mqtt")) throw UsageError("--name goes with --mqtt HOST:PORT (publishing the events)");

  // Inputs first: nothing is written or subscribed for bad input.
  gis::RoadNetwork roads;
  try {
    roads = gis::load_road_network(*a.get("roads"));
  } catch (const gis::GisError& e) {
    throw InputError(e.what());
  }
  auto bus = a.get("mqtt") ? fleet_reporters(a, {a.get_or("name", "traffic")}) : std::vector<std::unique_ptr<FleetReporter>>{};

  TrafficEventOut out(a.get("events"), a.get("geojson"), bus.empty() ? nullptr : bus.front().get(), true);
  out.open();
  std::uint64_t late_shown = 0;
  OnlineTraffic online(
      roads, oo, [&](const std::string& json) { out.event(json); },
      [&](const fleet::TrackFix& f) {
        if (++late_shown <= 10)
          std::fprintf(stderr, "kestrel traffic: warning: late position of track %s at t=%.3f (beyond --hold)\n",
                       f.track_id.c_str(), f.t_s);
      });

  // Everything below the subscriber's callbacks runs on its thread; `mu` serialises it with this one.
  std::mutex mu;
  std::uint64_t tracks = 0, malformed = 0;
  std::string failure;
  std::map<std::string, std::string> tracking;  // vehicle -> the session its tracks came from (the latest)
  std::set<std::pair<std::string, std::string>> gone;  // (vehicle, session) that said offline
  auto last_track = std::chrono::steady_clock::now();  // real time: --idle only
  fleet::SubscriberCallbacks cb;
  cb.message = [&](const fleet::Message& m) {
    std::lock_guard lock(mu);
    if (m.kind == fleet::Kind::status) {
      if (m.data.find("\"online\":false") != std::string::npos) gone.emplace(m.vehicle, m.session);
      return;
    }
    if (m.kind != fleet::Kind::track || (count > 0 && static_cast<double>(tracks) >= count) || !failure.empty()) return;
    fleet::TrackFix f;
    try {
      f = fleet::decode_track(m);
    } catch (const fleet::PayloadError& e) {
      ++malformed;
      std::fprintf(stderr, "kestrel traffic: malformed: %s\n", e.what());
      return;
    }
    tracking[m.vehicle] = m.session;
    last_track = std::chrono::steady_clock::now();
    try {
      online.push(f);
    } catch (const std::exception& e) {  // writing an event failed: stop, reported below
      failure = e.what();
      g_stop_traffic = true;
    }
    if (++tracks >= count && count > 0) g_stop_traffic = true;
  };
  cb.malformed = [&](const fleet::PayloadError& e) {
    std::lock_guard lock(mu);
    ++malformed;
    std::fprintf(stderr, "kestrel traffic: malformed: %s\n", e.what());
  };
  cb.connection = [&](bool up) {
    std::lock_guard lock(mu);
    std::fprintf(stderr, "kestrel traffic: %s %s\n", up ? "connected to" : "lost", a.get("from-mqtt")->c_str());
  };
  g_stop_traffic = false;
  std::signal(SIGINT, on_traffic_signal);
  std::signal(SIGTERM, on_traffic_signal);
  fleet::Subscriber sub(so, cb);
  while (!g_stop_traffic) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::lock_guard lock(mu);
    if (tracks == 0) continue;
    if (idle_s > 0 && std::chrono::steady_clock::now() - last_track > std::chrono::duration<double>(idle_s)) break;
    if (until_offline) {
      bool all_gone = true;
      for (const auto& [vehicle, session] : tracking) all_gone = all_gone && gone.count({vehicle, session});
      if (all_gone) break;
    }
  }
  sub.stop();  // no callback runs after this
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const auto st = sub.stats();
  if (!failure.empty()) throw std::runtime_error("writing the events failed: " + failure);
  online.finish();
  for (auto& b : bus) b->finish();
  out.finish();
  std::string summary = online.summary_json();
  summary.pop_back();  // the closing brace: the bus's figures follow
  std::fprintf(stderr,
               "kestrel traffic: %s,\"tracks_received\":%llu,\"duplicates\":%llu,\"malformed\":%llu,\"connects\":%llu}\n",
               summary.c_str(), static_cast<unsigned long long>(tracks), static_cast<unsigned long long>(st.duplicates),
               static_cast<unsigned long long>(malformed), static_cast<unsigned long long>(st.connects));
  return kExitOk;
}

}  // namespace kestrel::cli
