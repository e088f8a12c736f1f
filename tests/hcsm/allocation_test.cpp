// Proves the native datamodel's steady state allocates nothing: a counting global operator new
// wraps the benchmark charts (a), (b), (c) and a chart that uses variables, guards, host signals and
// functions, timers and <raise>. After a warm-up (queues and scratch buffers reach their size), N
// more events must cause zero heap allocations. Also measures what one more interpreter instance of
// a loaded chart costs.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "bench_charts.hpp"
#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0};
std::atomic<long> g_bytes{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    g_bytes.fetch_add(static_cast<long>(n), std::memory_order_relaxed);
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// The replacement operator new above allocates with malloc, so free is the matching release; gcc's
// -Wmismatched-new-delete cannot see that through the replacement.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

using namespace kestrel::hcsm;
namespace hb = kestrel::hcsm::bench;

namespace {

struct Count {
  long allocs, bytes;
};

template <class F>
Count counting(F f) {
  g_allocs = 0;
  g_bytes = 0;
  g_counting = true;
  f();
  g_counting = false;
  return {g_allocs.load(), g_bytes.load()};
}

long steady_state_allocations(const std::shared_ptr<const Chart>& chart, const char* event) {
  Interpreter it(chart);
  Time now{0};
  it.start(now);
  auto run = [&](int n) {
    for (int i = 0; i < n; ++i) {
      it.enqueue({event, {}});
      now += Time{1000};
      it.step(now);
    }
  };
  run(200);  // warm-up
  return counting([&] { run(2000); }).allocs;
}

}  // namespace

TEST(HcsmAllocation, BenchmarkChartsAllocateNothingPerEvent) {
  EXPECT_EQ(steady_state_allocations(load_chart_text(hb::ring_chart("kestrel"), "a.scxml"), "e"), 0);
  EXPECT_EQ(steady_state_allocations(load_chart_text(hb::nested_chart("kestrel"), "b.scxml"), "e"), 0);
  EXPECT_EQ(steady_state_allocations(load_chart_text(hb::parallel_chart("kestrel"), "c.scxml"), "e"), 0);
  EXPECT_EQ(steady_state_allocations(load_chart_text(hb::lcca_chart("kestrel", 4), "d.scxml"), "e"), 0);
}

TEST(HcsmAllocation, NativeDatamodelWithGuardsHostCallsTimersAndRaiseAllocatesNothing) {
  double alt_m = 0;
  long calls = 0;
  HostBindings b;
  b.signal("state.alt_m", &alt_m);
  b.function("hold", [&](std::span<const Value> a) {
    ++calls;
    return Value(a[0].as_double());
  });
  auto chart = load_chart_text(R"xml(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
    <datamodel><data id="n" expr="0"/><data id="target_m" expr="10.0"/><data id="v" expr="vec(1, 2, 3)"/></datamodel>
    <state id="climb">
      <onentry><send id="watchdog" event="timeout" delay="5s"/><script>target_m = hold(target_m)</script></onentry>
      <onexit><cancel sendid="watchdog"/></onexit>
      <transition event="tick" cond="state.alt_m &gt;= target_m - 1.0 &amp;&amp; In('climb')" target="cruise">
        <assign location="n" expr="n + 1"/><assign location="v" expr="v * 2.0 - v"/>
      </transition>
      <transition event="tick"><raise event="check"/></transition>
      <transition event="check" cond="n % 2 == 0"><assign location="n" expr="n + 2"/></transition>
    </state>
    <state id="cruise"><transition event="tick" target="climb"/></state>
  </scxml>)xml", "steady.scxml", {&b});
  Interpreter it(chart);
  Time now{0};
  it.start(now);
  auto run = [&](int k) {
    for (int i = 0; i < k; ++i) {
      alt_m = (i % 3 == 0) ? 100.0 : 0.0;
      it.enqueue({"tick", {}});
      now += Time{10'000};
      it.step(now);
    }
  };
  run(300);
  long before = calls;
  EXPECT_EQ(counting([&] { run(3000); }).allocs, 0);
  EXPECT_GT(calls, before) << "the host function really ran";
  EXPECT_GT(it.variable("n")->as_int(), 0);
}

TEST(HcsmAllocation, OneMoreInstanceCostsUnder4KiBPlusVariables) {
  auto chart = load_chart_text(hb::ring_chart("kestrel"), "a.scxml");
  Count c = counting([&] {
    Interpreter it(chart);
    it.start(Time{0});
  });
  std::printf("one more instance of the 50-state ring: %ld bytes in %ld allocations\n", c.bytes, c.allocs);
  EXPECT_LT(c.bytes, 4096);
}
