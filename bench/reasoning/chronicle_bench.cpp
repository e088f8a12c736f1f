// Chronicle engine throughput: the standard traffic chronicles over a stream of primitive events from
// 1,000 cars (pairs of cars overtaking each other on 50 roads, crossing visits with turns, stops, speed).
#include <benchmark/benchmark.h>

#include <random>

#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/traffic/pipeline.hpp"

using namespace kestrel::reasoning;
using namespace kestrel::traffic;

namespace {

struct Stream {
  SymbolTable sym;
  ChronicleSet set;
  std::vector<Event> events;
};

Stream make_stream(int cars, std::size_t n_events) {
  Stream s;
  parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), s.sym, s.set);
  finalize_chronicles(s.set, traffic_vocabulary());
  std::mt19937 rng(1);
  std::vector<Symbol> car(static_cast<std::size_t>(cars)), road(50), crossing(40);
  for (int i = 0; i < cars; ++i) car[static_cast<std::size_t>(i)] = s.sym.intern("car" + std::to_string(i));
  for (int i = 0; i < 50; ++i) road[static_cast<std::size_t>(i)] = s.sym.intern("road" + std::to_string(i));
  for (int i = 0; i < 40; ++i) crossing[static_cast<std::size_t>(i)] = s.sym.intern("x" + std::to_string(i));
  const char* dirs[] = {"left", "right", "straight", "u_turn"};
  auto ev = [&](const char* name, std::initializer_list<Symbol> args, double t) {
    Event e;
    e.name = s.sym.intern(name);
    e.arity = static_cast<std::uint8_t>(args.size());
    std::size_t i = 0;
    for (Symbol a : args) e.args[i++] = a;
    e.t_start = e.t_end = t;
    s.events.push_back(e);
  };
  // Each step one car advances one of its two state machines, as the traffic pipeline would emit them:
  // relations with its partner (behind -> beside -> in front -> beside -> behind ...) or a crossing
  // visit (near, stop, enter, leave, turn, away). 1000 cars, ~25 events per car and second.
  double t = 0;
  std::uniform_int_distribution<int> pick(0, cars - 1), what(0, 9);
  std::vector<int> rel(static_cast<std::size_t>(cars), 0), visit(static_cast<std::size_t>(cars), 0);
  while (s.events.size() < n_events) {
    t += 1.0 / (25.0 * cars);
    int a = pick(rng);
    int b = a ^ 1;  // its partner
    Symbol ca = car[static_cast<std::size_t>(a)], cb = car[static_cast<std::size_t>(b)];
    Symbol r = road[static_cast<std::size_t>(a % 50)], x = crossing[static_cast<std::size_t>((a + visit[static_cast<std::size_t>(a)] / 7) % 40)];
    if (what(rng) < 6) {
      static const char* seq[][2] = {{"behind_end", "beside_start"}, {"beside_end", "in_front_start"},
                                     {"in_front_end", "beside_start"}, {"beside_end", "behind_start"}};
      int& ph = rel[static_cast<std::size_t>(a)];
      int k = ph % 4;
      ev(seq[k][0], {ca, cb, r}, t);
      ev(seq[k][1], {ca, cb, r}, t);
      ph = ph + 1;
    } else {
      int& v = visit[static_cast<std::size_t>(a)];
      switch (v % 7) {
        case 0: ev("near_crossing_start", {ca, x}, t); break;
        case 1: ev("stopped_start", {ca}, t); break;
        case 2: ev("stopped_end", {ca}, t); break;
        case 3: ev("in_crossing_start", {ca, x}, t); break;
        case 4: ev("in_crossing_end", {ca, x}, t); break;
        case 5: ev("turned", {ca, x, s.sym.intern(dirs[a % 4])}, t); break;
        case 6: ev("near_crossing_end", {ca, x}, t); break;
      }
      ++v;
    }
  }
  return s;
}

void BM_ChronicleEngine1000Cars(benchmark::State& state) {
  static Stream s = make_stream(1000, 2'000'000);
  std::size_t recognised = 0, peak = 0;
  for (auto _ : state) {
    ChronicleEngine engine(s.set);
    std::vector<Event> out;
    for (const auto& e : s.events) {
      engine.push(e, out);
      if (out.size() > 4096) {
        recognised += out.size();
        out.clear();
      }
    }
    recognised += out.size();
    peak = engine.stats().peak_live;
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * s.events.size()));
  state.counters["recognised_per_run"] = static_cast<double>(recognised) / static_cast<double>(state.iterations());
  state.counters["peak_partial_instances"] = static_cast<double>(peak);
}
BENCHMARK(BM_ChronicleEngine1000Cars)->Unit(benchmark::kMillisecond)->MinTime(2);

}  // namespace
BENCHMARK_MAIN();
