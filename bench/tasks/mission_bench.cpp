// Push-button mission speed: the whole default mission in virtual time (planning, chart, control,
// vehicle, telemetry, coverage analysis), and the lawnmower planner alone on a large field.
#include <benchmark/benchmark.h>

#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/mission.hpp"

namespace {

// range(0): 1 = with the standard execution-monitoring rules (the default), 0 = without.
void BM_DefaultMission(benchmark::State& state) {
  kestrel::tasks::MissionConfig cfg;
  cfg.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  if (state.range(0) == 0) cfg.monitors.clear();
  double sim_s = 0;
  for (auto _ : state) {
    kestrel::kernel::VirtualClock clock;
    auto r = kestrel::tasks::run_mission(cfg, clock, nullptr);
    if (!r.finished) state.SkipWithError("mission did not finish");
    sim_s += r.sim_time_s;
    benchmark::DoNotOptimize(r);
  }
  // Simulated seconds per wall second: how much faster than real time the mission runs.
  state.counters["sim_s_per_s"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DefaultMission)->ArgName("monitors")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_Lawnmower(benchmark::State& state) {
  const double side = static_cast<double>(state.range(0));
  std::vector<Eigen::Vector2d> poly{{0, 0}, {side, 0}, {side * 1.1, side * 0.7}, {0, side}};
  for (auto _ : state) {
    auto path = kestrel::tasks::plan_lawnmower(poly, 20.0, {0, 0});
    benchmark::DoNotOptimize(path);
  }
}
BENCHMARK(BM_Lawnmower)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
