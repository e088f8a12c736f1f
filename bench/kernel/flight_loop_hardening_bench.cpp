// What the heaviest command that passes the protocol's limits costs the control loop when it
// starts (issue 19, item 5): building the spline path of a 1,000-point, 50 km zig-zag, and checking
// it against the geofence (a 32-gon of 20 km and a 1,000-vertex polygon); and what the probe's
// 3,247-point line costs the I/O thread now (rejected by the parser).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "kestrel/kernel/control/path.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"
#include "kestrel/kernel/server/protocol.hpp"

using namespace kestrel::kernel;

namespace {
/// 1,001 points (the vehicle's position and the protocol's 1,000), legs of 50 m: 50 km.
std::vector<Eigen::Vector3d> max_path() {
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i <= 1000; ++i) w.emplace_back((i % 2) * 49.9, i * 3.0, -20);
  return w;
}

Geofence polygon_fence(int n, double r) {
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    p.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return Geofence(p, 120);
}

void BM_SplineOfTheLargestAcceptedPath(benchmark::State& st) {
  auto w = max_path();
  size_t samples = 0;
  for (auto _ : st) {
    SplinePath p(w, PathLimits{});
    samples = p.samples().size();
    benchmark::DoNotOptimize(samples);
  }
  st.counters["samples"] = static_cast<double>(samples);
  st.counters["MB"] = static_cast<double>(samples * sizeof(PathSample)) / 1e6;
}
BENCHMARK(BM_SplineOfTheLargestAcceptedPath)->Unit(benchmark::kMillisecond);

void BM_SplineOfA3600kmZigzag(benchmark::State& st) {  // 2,000 of the probe's points
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < 2000; ++i) w.emplace_back((i % 2) * 1800.0, i * 2.0, -20);
  size_t samples = 0;
  for (auto _ : st) {
    SplinePath p(w, PathLimits{});
    samples = p.samples().size();
    benchmark::DoNotOptimize(samples);
  }
  st.counters["samples"] = static_cast<double>(samples);
  st.counters["MB"] = static_cast<double>(samples * sizeof(PathSample)) / 1e6;
}
BENCHMARK(BM_SplineOfA3600kmZigzag)->Unit(benchmark::kMillisecond);

void BM_FenceCheckOfTheLargestAcceptedPath(benchmark::State& st) {
  Geofence fence = polygon_fence(static_cast<int>(st.range(0)), 20000);
  auto w = max_path();
  for (auto _ : st) benchmark::DoNotOptimize(fence.check_path(w));
}
BENCHMARK(BM_FenceCheckOfTheLargestAcceptedPath)->Arg(32)->Arg(1000)->Unit(benchmark::kMicrosecond);

void BM_ParseTheProbeLine(benchmark::State& st) {
  std::string line = R"({"id":1,"cmd":"follow_path","points":[)";
  for (int i = 0; i < 3247; ++i) {
    char p[64];
    std::snprintf(p, sizeof p, "%s[%.3f,%.4f,20]", i ? "," : "", 58.395 + (i % 2) * 0.0162, 15.578 + i * 3.4e-5);
    line += p;
  }
  line += "]}";
  for (auto _ : st) benchmark::DoNotOptimize(server::parse_line(line));
  st.counters["bytes"] = static_cast<double>(line.size());
}
BENCHMARK(BM_ParseTheProbeLine)->Unit(benchmark::kMicrosecond);
}  // namespace
BENCHMARK_MAIN();
