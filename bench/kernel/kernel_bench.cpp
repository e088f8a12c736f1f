// Kernel benchmarks (docs/PERFORMANCE.md, section kernel):
//  - BM_LockstepFlight: a whole simulated flight (take-off, 400 m out and back at 10 m/s, landing)
//    of the rigid-body RMAX through the EKF, the flight-mode chart and the control laws, in virtual
//    time; counter x_realtime = simulated seconds per wall second (target >= 200, vision off).
//  - BM_RealtimeLoopJitter/10/R/P: the 100 Hz flight loop on the steady clock for 10 s while another
//    thread keeps the other core busy, normal scheduling (R=0) or SCHED_FIFO (R=1), free or pinned
//    (P=1: loop on CPU 0, busy thread on CPU 1); counters p50/p99/max lateness in microseconds and
//    overruns.
//  - micro: EKF predict, one 10 ms step of the simulated UAV (airframe, sensors, EKF, controller),
//    protocol line parse, frame decode.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "kestrel/kernel/estimation/ekf.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/link/frame.hpp"
#include "kestrel/kernel/server/protocol.hpp"
#include "kestrel/kernel/sim/sensors.hpp"
#include "kestrel/kernel/sim/simulated_uav.hpp"

using namespace kestrel::kernel;

namespace {

const kestrel::gis::LatLonAlt kHome{58.3950, 15.5780, 0};

FlightNodeConfig config() {
  FlightNodeConfig fc;
  fc.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
  fc.geofence = Geofence::circle(1000, 120);
  fc.parameters = {{"rth_speed_mps", 5}, {"ground_lost_rth_s", 10}, {"gps_hold_s", 5}, {"node_lost_land_s", 3}};
  return fc;
}

server::Command cmd(const std::string& line) { return server::parse_line(line).command; }

/// Flies the profile; returns simulated seconds.
double fly_once() {
  sim::SimulatedUav uav(sim::rmax_params(), kHome);
  FlightNode node(config(), uav.vehicle(), nullptr);
  Time t{0};
  node.start(t);
  std::string last;
  auto reply = [&](const std::string& l) { last = l; };
  kestrel::gis::LocalFrame f(kHome);
  auto far = f.to_geodetic(kestrel::gis::Ned{400, 0, 0});
  auto run_until_done = [&](double max_s) {
    for (long i = 0; i < std::lround(max_s * 100); ++i) {
      t += std::chrono::milliseconds(10);
      node.tick(t, 0.01);
      if (last.find("\"done\"") != std::string::npos || last.find("failed") != std::string::npos) return;
    }
  };
  node.submit(cmd(R"({"id":1,"cmd":"takeoff","alt_m":25})"), reply);
  run_until_done(60);
  char line[200];
  std::snprintf(line, sizeof line, R"({"id":2,"cmd":"goto","lat":%.9f,"lon":%.9f,"alt_m":25,"speed_mps":10})", far.lat_deg, far.lon_deg);
  node.submit(cmd(line), reply);
  run_until_done(120);
  node.submit(cmd(R"({"id":3,"cmd":"return_home","speed_mps":10})"), reply);
  run_until_done(200);
  return to_seconds(t);
}

void BM_LockstepFlight(benchmark::State& state) {
  double sim_s = 0;
  for (auto _ : state) sim_s += fly_once();
  state.counters["sim_s_per_flight"] = sim_s / static_cast<double>(state.iterations());
  state.counters["x_realtime"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepFlight)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

void BM_RealtimeLoopJitter(benchmark::State& state) {
  for (auto _ : state) {
    std::atomic<bool> stop_busy{false};
    const bool pinned = state.range(2) != 0;
    std::thread busy([&] {  // keeps the other core busy
      if (pinned) pin_current_thread_to_cpu(1);
      volatile double x = 1;
      while (!stop_busy.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
    sim::SimulatedUav uav(sim::rmax_params(), kHome);
    FlightNode node(config(), uav.vehicle(), nullptr);
    node.start(Time{0});
    node.submit(cmd(R"({"id":1,"cmd":"takeoff","alt_m":25})"), [](const std::string&) {});
    Executive exec;
    exec.add_loop({"flight", 100, [&](Time now, double dt) { node.tick(now, dt); }, pinned ? 0 : -1});
    SteadyClock clock;
    std::atomic<bool> stop{false};
    exec.run_realtime(clock, stop, clock.now() + std::chrono::seconds(static_cast<int>(state.range(0))),
                      state.range(1) != 0);
    stop_busy = true;
    busy.join();
    const auto& s = exec.stats(0);
    state.counters["p50_us"] = s.quantile_us(0.5);
    state.counters["p99_us"] = s.quantile_us(0.99);
    state.counters["max_us"] = s.max_us();
    state.counters["overruns"] = static_cast<double>(s.overruns());
    state.counters["periods"] = static_cast<double>(s.count());
  }
}
// Args: seconds, SCHED_FIFO (1 = ask for real-time priority; needs root or CAP_SYS_NICE), pinned (1 = the
// loop on CPU 0 and the busy thread on CPU 1, LoopSpec::cpu).
BENCHMARK(BM_RealtimeLoopJitter)
    ->Args({10, 0, 0})->Args({10, 1, 0})->Args({10, 0, 1})->Args({10, 1, 1})
    ->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EkfPredict(benchmark::State& state) {
  NavEkf ekf(EkfParams{}, sim::earth_field_ned(5, 70));
  sim::ImuSample m;
  m.specific_force_mps2 = {0.1, 0.0, -9.8};
  m.rate_radps = {0.01, 0.0, 0.02};
  for (auto _ : state) {
    m.t_s += 0.005;
    ekf.predict(m);
    benchmark::DoNotOptimize(ekf.estimate());
  }
}
BENCHMARK(BM_EkfPredict);

void BM_SimulatedVehicleStep(benchmark::State& state) {
  sim::SimulatedUav uav(sim::rmax_params());  // airframe + sensors under the EKF and the controller
  Setpoint sp;
  sp.vel_ned_mps = {0, 0, -1};
  uav.vehicle().send(sp);
  for (auto _ : state) uav.vehicle().advance(0.01);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimulatedVehicleStep);

void BM_ParseCommandLine(benchmark::State& state) {
  std::string line = R"({"id":12,"cmd":"goto","lat":58.4012,"lon":15.5801,"alt_m":30,"speed_mps":8})";
  for (auto _ : state) benchmark::DoNotOptimize(server::parse_line(line));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * line.size()));
}
BENCHMARK(BM_ParseCommandLine);

void BM_FrameDecode(benchmark::State& state) {
  std::vector<uint8_t> bytes;
  for (uint32_t i = 0; i < 100; ++i) link::encode({i + 1, link::SampleMsg{"state.pos_ned", i * 0.01, {1, 2, 3}}}, bytes);
  for (auto _ : state) {
    link::FrameDecoder d;
    std::vector<link::Frame> out;
    d.feed(bytes, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * 100);
}
BENCHMARK(BM_FrameDecode);

}  // namespace

BENCHMARK_MAIN();
