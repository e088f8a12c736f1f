// Chronicle engine throughput: the standard traffic chronicles over a stream of primitive events from
// 1,000 cars (pairs of cars overtaking each other on 50 roads, crossing visits with turns, stops, speed).
#include <benchmark/benchmark.h>

#include <random>

#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/reasoning/traffic.hpp"

using namespace kestrel::reasoning;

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
  // Each "step" is one car doing one thing; 1000 cars make ~25 events per second each.
  double t = 0;
  std::uniform_int_distribution<int> pick(0, cars - 1), what(0, 9);
  std::vector<int> phase(static_cast<std::size_t>(cars), 0);
  while (s.events.size() < n_events) {
    t += 1.0 / (25.0 * cars);
    int a = pick(rng);
    int b = a ^ 1;  // its partner
    Symbol ca = car[static_cast<std::size_t>(a)], cb = car[static_cast<std::size_t>(b)];
    Symbol r = road[static_cast<std::size_t>(a % 50)], x = crossing[static_cast<std::size_t>(a % 40)];
    int w = what(rng);
    if (w < 6) {  // relation changes: behind -> beside -> in front -> beside -> behind ...
      static const char* seq[][2] = {{"behind_end", "beside_start"}, {"beside_end", "in_front_start"},
                                     {"in_front_end", "beside_start"}, {"beside_end", "behind_start"}};
      int& ph = phase[static_cast<std::size_t>(a)];
      ev(seq[ph][0], {ca, cb, r}, t);
      ev(seq[ph][1], {ca, cb, r}, t);
      ph = (ph + 1) % 4;
    } else if (w < 8) {
      ev("in_crossing_start", {ca, x}, t);
      ev("in_crossing_end", {ca, x}, t + 1e-6);
      ev("turned", {ca, x, s.sym.intern(dirs[a % 4])}, t + 2e-6);
      t += 3e-6;
    } else if (w < 9) {
      ev(a % 2 ? "stopped_start" : "stopped_end", {ca}, t);
    } else {
      ev(a % 3 ? "near_crossing_start" : "near_crossing_end", {ca, x}, t);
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
