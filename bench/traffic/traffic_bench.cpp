// End-to-end `kestrel traffic` throughput (traffic::run, the CLI's one call: CSV text -> map matching ->
// anchoring -> relations -> chronicles -> JSON lines), the pipeline alone on matched positions, and
// memory over an hour-long stream. Synthetic traffic on a straight 6 km two-way road, two lanes per
// direction, with a crossing every 1.5 km.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "kestrel/gis/road_network.hpp"
#include "kestrel/traffic/pipeline.hpp"
#include "kestrel/traffic/run.hpp"

using namespace kestrel::reasoning;
using namespace kestrel::traffic;

namespace {

constexpr double kLat0 = 58.4108, kLon0 = 15.6214;

std::string network_path() {
  static const std::string path = [] {
    kestrel::gis::LocalFrame f({kLat0, kLon0, 0});
    std::string p = (std::filesystem::temp_directory_path() / "kestrel_traffic_bench.geojson").string();
    std::ofstream o(p);
    auto pt = [&](double e, double n) {
      auto g = f.to_geodetic(kestrel::gis::Enu{e, n, 0});
      char buf[64];
      std::snprintf(buf, sizeof buf, "[%.8f,%.8f]", g.lon_deg, g.lat_deg);
      return std::string(buf);
    };
    o << "{\"type\":\"FeatureCollection\",\"features\":[";
    for (int i = 0; i < 4; ++i) {
      o << (i ? "," : "") << "{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":["
        << pt(1500.0 * i, 0) << "," << pt(1500.0 * (i + 1), 0) << "]},\"properties\":{\"id\":\"m" << i
        << "\",\"lanes_forward\":2,\"lanes_backward\":2,\"maxspeed_kmh\":90,\"width_m\":12.8}}";
    }
    for (int i = 1; i < 4; ++i)
      for (int side : {-1, 1})
        o << ",{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":[" << pt(1500.0 * i, 0)
          << "," << pt(1500.0 * i, side * 400.0) << "]},\"properties\":{\"id\":\"s" << i << (side > 0 ? "n" : "s")
          << "\",\"lanes_forward\":1,\"lanes_backward\":1,\"maxspeed_kmh\":50}}";
    o << "]}";
    return p;
  }();
  return path;
}

// CSV text of `cars` cars driving for `seconds` at 10 Hz with 2.5 m noise, grouped by track.
std::string tracks_csv(int cars, double seconds, std::size_t* rows) {
  kestrel::gis::LocalFrame f({kLat0, kLon0, 0});
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1.77);
  std::uniform_real_distribution<double> speed(18, 30), start(0, 5800);
  std::string out = "t,track_id,lat,lon\n";
  *rows = 0;
  char buf[96];
  for (int c = 0; c < cars; ++c) {
    bool east = c % 2 == 0;
    double v = speed(rng), x0 = start(rng);
    double lane = (c % 4 < 2 ? 1.6 : 4.8) * (east ? -1 : 1);
    for (double t = 0; t < seconds; t += 0.1) {
      double x = east ? std::fmod(x0 + v * t, 5900) : 5900 - std::fmod(x0 + v * t, 5900);
      auto g = f.to_geodetic(kestrel::gis::Enu{x + noise(rng), lane + noise(rng), 0});
      std::snprintf(buf, sizeof buf, "%.2f,%d,%.8f,%.8f\n", t, c, g.lat_deg, g.lon_deg);
      out += buf;
      ++*rows;
    }
  }
  return out;
}

void BM_TrafficEndToEnd(benchmark::State& state) {
  const int cars = static_cast<int>(state.range(0));
  std::size_t rows = 0;
  static std::string csv;
  csv = tracks_csv(cars, 60, &rows);
  auto net = kestrel::gis::load_road_network(network_path());
  TrafficRunOptions options;
  options.network = &net;
  options.tracks = "bench.csv";
  options.input_text = csv;
  std::size_t events = 0;
  for (auto _ : state) {
    std::string json;
    TrafficSinks sinks;
    sinks.event = [&](const std::string& e) {
      json += e;
      json += '\n';
    };
    const TrafficRunReport report = run(options, sinks);
    for (const auto& [name, n] : report.events) events += n;
    benchmark::DoNotOptimize(json.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * rows));
  state.counters["positions"] = static_cast<double>(rows);
  state.counters["reported_events_per_run"] = static_cast<double>(events) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_TrafficEndToEnd)->Arg(200)->Unit(benchmark::kMillisecond)->MinTime(3);

// The reasoning part alone (matched positions in), to separate it from map matching.
void BM_TrafficPipelineMatched(benchmark::State& state) {
  const int cars = 1000;
  SymbolTable sym;
  RoadContext ctx;
  std::vector<Symbol> roads;
  for (int i = 0; i < 50; ++i) {
    roads.push_back(sym.intern("r" + std::to_string(i)));
    ctx.roads[roads.back()] = RoadFacts{2, 2, 25, 3000};
  }
  ChronicleSet set;
  parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), sym, set);
  finalize_chronicles(set, traffic_vocabulary());
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1.5);
  std::vector<RoadPosition> ps;
  std::vector<double> v(cars), s0(cars);
  for (int c = 0; c < cars; ++c) {
    v[static_cast<std::size_t>(c)] = 15 + (c * 7919 % 15);
    s0[static_cast<std::size_t>(c)] = (c * 104729 % 2500);
  }
  for (int k = 0; k < 600; ++k)
    for (int c = 0; c < cars; ++c) {
      RoadPosition p;
      p.t_s = k * 0.1 + c * 1e-5;
      p.track = sym.intern(std::to_string(c));
      p.road = roads[static_cast<std::size_t>(c % 50)];
      p.direction = TravelDirection::kForward;
      p.s_m = s0[static_cast<std::size_t>(c)] + v[static_cast<std::size_t>(c)] * k * 0.1 + noise(rng);
      p.offset_m = 1.6;
      p.lane = 0;
      p.p = 1;
      ps.push_back(p);
    }
  for (auto _ : state) {
    TrafficPipeline pipe(ctx, sym, set);
    std::vector<Event> out;
    for (const auto& p : ps) {
      pipe.push(p, out);
      out.clear();
    }
    pipe.finish(out);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ps.size()));
}
BENCHMARK(BM_TrafficPipelineMatched)->Unit(benchmark::kMillisecond)->MinTime(2);

std::size_t rss_kib() {
  std::ifstream s("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  s >> pages >> resident;
  return resident * 4;
}

// One hour of 100 cars at 10 Hz through the reasoning pipeline: partial instances and resident memory at
// 15 and 60 minutes (flat means the same).
void BM_TrafficHourLongMemory(benchmark::State& state) {
  for (auto _ : state) {
    SymbolTable sym;
    RoadContext ctx;
    Symbol road = sym.intern("ring");
    ctx.roads[road] = RoadFacts{2, 2, 25, 1e9};
    ChronicleSet set;
    parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), sym, set);
    finalize_chronicles(set, traffic_vocabulary());
    TrafficPipeline pipe(ctx, sym, set);
    std::mt19937 rng(9);
    std::normal_distribution<double> noise(0, 1.5);
    std::vector<Event> out;
    std::size_t live15 = 0, rss15 = 0;
    for (int k = 0; k < 36000; ++k) {
      for (int c = 0; c < 100; ++c) {
        RoadPosition p;
        p.t_s = k * 0.1 + c * 1e-4;
        // Cars come and go: every 5 minutes each car gets a new track id (a new car).
        p.track = sym.intern(std::to_string(c) + "/" + std::to_string(k / 3000));
        p.road = road;
        p.direction = TravelDirection::kForward;
        double v = 18 + (c % 10);
        p.s_m = c * 40.0 + v * k * 0.1 + 3 * std::sin(k * 0.01 * (c % 7)) + noise(rng);
        p.lane = c % 2;
        p.p = 1;
        pipe.push(p, out);
        out.clear();
      }
      if (k == 9000) {
        live15 = pipe.engine_stats().live;
        rss15 = rss_kib();
      }
    }
    state.counters["partial_instances_15min"] = static_cast<double>(live15);
    state.counters["partial_instances_60min"] = static_cast<double>(pipe.engine_stats().live);
    state.counters["rss_MiB_15min"] = static_cast<double>(rss15) / 1024.0;
    state.counters["rss_MiB_60min"] = static_cast<double>(rss_kib()) / 1024.0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * 3600000));
}
BENCHMARK(BM_TrafficHourLongMemory)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
