// What the fleet bus costs the station (apps/kestrel/station/bus.hpp), without network: one telemetry
// message applied to the picture (the work the subscriber's thread does per message, under the bus
// lock), and one "fleet" feed message built and formatted for N vehicles (the feeder's, at most every
// 50 ms). docs/STATION.md, "The fleet bus".
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "bus.hpp"
#include "kestrel/fleet/message.hpp"
#include "replay.hpp"

namespace {

using kestrel::station::BusPicture;
namespace fleet = kestrel::fleet;

fleet::Message telemetry(int vehicle, int i) {
  fleet::Message m;
  m.kind = fleet::Kind::telemetry;
  m.fleet = "sar";
  m.vehicle = "uav-" + std::to_string(vehicle);
  m.session = "s";
  m.seq = static_cast<std::uint64_t>(i) + 1;
  m.t_s = 0.1 * i;
  m.data = nlohmann::json{{"lat", 58.4 + 2e-5 * i}, {"lon", 15.52}, {"alt_m", 30.0}, {"vel_ned_mps", {8.0, 0.0, 0.0}},
                          {"yaw_deg", 0.0}, {"mode", "scan"}, {"on_ground", false}}.dump();
  return m;
}

void BM_BusTelemetryMessage(benchmark::State& state) {
  const int vehicles = static_cast<int>(state.range(0));
  BusPicture p;
  std::vector<fleet::Message> msgs;
  for (int i = 0; i < 1000; ++i) msgs.push_back(telemetry(i % vehicles, i));
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.apply(msgs[k], static_cast<double>(k)));
    if (++k == msgs.size()) k = 0;
  }
}
BENCHMARK(BM_BusTelemetryMessage)->Arg(1)->Arg(10)->Arg(256);

void BM_BusFeedMessage(benchmark::State& state) {
  const int vehicles = static_cast<int>(state.range(0));
  BusPicture p;
  for (int i = 0; i < vehicles; ++i) p.apply(telemetry(i, i), i);
  int i = vehicles;
  for (auto _ : state) {
    p.apply(telemetry(i % vehicles, i), i);  // one vehicle moved since the last message
    ++i;
    benchmark::DoNotOptimize(kestrel::station::json_text(p.take_feed(i)));
  }
}
BENCHMARK(BM_BusFeedMessage)->Arg(10)->Arg(256);

}  // namespace
BENCHMARK_MAIN();
