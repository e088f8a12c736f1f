// The periodic executive: lockstep order and determinism, real-time loops and their statistics.
#include "kestrel/kernel/exec/executive.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>

using namespace kestrel::kernel;

TEST(Executive, LockstepFiresLoopsInDueTimeOrderWithStableTies) {
  Executive ex;
  std::string log;
  ex.add_loop({"fast", 100, [&](Time t, double dt) {
                 EXPECT_DOUBLE_EQ(dt, 0.01);
                 if (t.count() % 40000 == 0) log += "F" + std::to_string(t.count() / 1000) + " ";
               }});
  ex.add_loop({"slow", 25, [&](Time t, double) { log += "S" + std::to_string(t.count() / 1000) + " "; }});
  VirtualClock clock;
  Time end = ex.run_lockstep(clock, std::chrono::milliseconds(120));
  EXPECT_EQ(end, std::chrono::milliseconds(120));
  // At 40, 80, 120 ms both are due: the loop added first fires first.
  EXPECT_EQ(log, "F40 S40 F80 S80 F120 S120 ");
  EXPECT_EQ(ex.stats(0).count(), 12u);
  EXPECT_EQ(ex.stats(1).count(), 3u);
  // Continues where it stopped.
  ex.run_lockstep(clock, std::chrono::milliseconds(160));
  EXPECT_EQ(ex.stats(1).count(), 4u);
}

TEST(Executive, LockstepStopsOnRequest) {
  Executive ex;
  int n = 0;
  ex.add_loop({"a", 100, [&](Time, double) { ++n; }});
  VirtualClock clock;
  ex.run_lockstep(clock, std::chrono::seconds(10), [&] { return n == 7; });
  EXPECT_EQ(n, 7);
  EXPECT_EQ(clock.now(), std::chrono::milliseconds(70));
}

TEST(Executive, RealTimeLoopsRunAtTheirRateAndRecordJitter) {
  Executive ex;
  std::atomic<int> a{0}, b{0};
  ex.add_loop({"a", 200, [&](Time, double) { ++a; }});
  ex.add_loop({"b", 50, [&](Time, double) {
                 ++b;
                 if (b == 3) std::this_thread::sleep_for(std::chrono::milliseconds(45));  // one overrun
               }});
  SteadyClock clock;
  std::atomic<bool> stop{false};
  ex.run_realtime(clock, stop, clock.now() + std::chrono::milliseconds(300));
  // Every one of the 60 periods of loop a either ran or was counted as skipped (on a loaded machine,
  // or under ASan, the thread may wake a period late); it never ran more often than its rate.
  EXPECT_NEAR(static_cast<double>(a.load()) + static_cast<double>(ex.stats(0).skipped()), 60, 6);
  EXPECT_LE(a.load(), 62);
  EXPECT_GE(ex.stats(1).overruns(), 1u);
  EXPECT_GE(ex.stats(1).skipped(), 1u);  // it skipped rather than burst
  EXPECT_LE(b.load(), 15);
  EXPECT_GT(ex.stats(0).count(), 0u);
  EXPECT_LE(ex.stats(0).quantile_us(0.5), ex.stats(0).quantile_us(0.99));
  EXPECT_LE(ex.stats(0).quantile_us(0.99), ex.stats(0).max_us());
}

TEST(JitterStats, QuantilesFromTheHistogram) {
  JitterStats s;
  for (int i = 1; i <= 100; ++i) s.record(std::chrono::microseconds(i), i == 100);
  EXPECT_EQ(s.quantile_us(0.5), 50);
  EXPECT_EQ(s.quantile_us(0.99), 99);
  EXPECT_EQ(s.max_us(), 100);
  EXPECT_EQ(s.overruns(), 1u);
  s.record(std::chrono::seconds(1), false);  // beyond the histogram: counted in max
  EXPECT_EQ(s.max_us(), 1e6);
}

TEST(ScaledClock, RunsFasterThanTheWall) {
  ScaledClock c(50);
  Time t0 = c.now();
  c.sleep_until(t0 + std::chrono::milliseconds(500));  // 10 ms of wall time
  EXPECT_GE(c.now() - t0, std::chrono::milliseconds(500));
  EXPECT_LT(c.now() - t0, std::chrono::milliseconds(5000));
}
