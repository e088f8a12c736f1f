// The flight loop's jitter with and without an attack on the command server (issue 19): runs
// `SimServer` in real time for S seconds per condition, with an operator sending a command every
// 50 ms, under three conditions in the same process, one after the other:
//
//   quiet     nothing else in the process
//   cpu load  two threads spinning at normal priority (an unrelated load, one per core of the
//             project machine), no attack: what the machine's contention alone does to the loop
//   attacked  the flood, lock-out and brute-force attackers of tests/kernel/server_attack.hpp
//
// For each it prints the distribution of the control loop's lateness (the executive's 1 us
// histogram, as quantiles and as a histogram of ranges), the work the control thread did per
// period (its own CPU time between two periods: the server's inbox, the flight node, the chart, the
// replies), how often it was preempted (involuntary context switches), the CPU time the hypervisor
// took from this VM meanwhile (steal, /proc/stat) and the operator's reply latencies. This is the
// table in docs/SECURITY.md.
//
// The conditions run twice: the control loop at normal priority, and under SCHED_FIFO
// (SimServerOptions::realtime_priority, `sim serve --realtime-priority`; ignored without root or
// CAP_SYS_NICE).
//
// usage: kernel_attack_jitter [SECONDS]   (default 20)
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "kestrel/kernel/sim_server.hpp"
#include "server_attack.hpp"

using namespace kestrel::kernel;

namespace {

enum class Condition { kQuiet, kCpuLoad, kAttacked };
const char* name(Condition c) {
  return c == Condition::kQuiet ? "quiet" : c == Condition::kCpuLoad ? "cpu load" : "attacked";
}

/// Jiffies (1/100 s) of steal time of all CPUs so far (/proc/stat, 8th value of the "cpu" line).
long long steal_jiffies() {
  std::ifstream f("/proc/stat");
  std::string cpu;
  long long v[8] = {};
  f >> cpu;
  for (auto& x : v) f >> x;
  return v[7];
}

double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) / 1e3;
}

/// Fraction of the periods with a lateness under `us` (by bisection over the quantiles).
double fraction_below(const JitterStats& st, double us) {
  double lo = 0, hi = 1;
  for (int i = 0; i < 30; ++i) {
    double mid = (lo + hi) / 2;
    (st.quantile_us(mid) < us ? lo : hi) = mid;
  }
  return lo;
}

void run(double seconds, Condition cond, bool fifo) {
  SimServerOptions o;
  o.token = "tok";
  o.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
  o.ground_link_failsafe = false;
  o.realtime_priority = fifo;
  SimServer server(o);
  // Per period, on the control thread: its CPU time since the previous period, and its
  // involuntary context switches (read at the end).
  std::vector<double> work_us;
  work_us.reserve(static_cast<size_t>(seconds * 200) + 1000);
  double last_cpu = -1;
  long preempted = 0, waits = 0;
  server.on_tick([&](Time, const FlightNode&) {
    const double c = thread_cpu_us();
    if (last_cpu >= 0) work_us.push_back(c - last_cpu);
    last_cpu = c;
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    preempted = ru.ru_nivcsw;
    waits = ru.ru_nvcsw;
  });
  std::atomic<bool> stop{false};
  std::thread loop([&] { server.run(stop); });
  kestrel::kernel::testing::Client op(server.port());
  op.send(R"({"auth":"tok"})");
  op.line();
  kestrel::kernel::testing::Attack attack(server.port(), "tok");
  std::atomic<bool> stop_load{false};
  std::vector<std::thread> load;
  if (cond == Condition::kAttacked) attack.start();
  if (cond == Condition::kCpuLoad)
    for (int i = 0; i < 2; ++i)
      load.emplace_back([&stop_load] {
        volatile uint64_t x = 0;
        while (!stop_load.load(std::memory_order_relaxed)) x = x + 1;
      });
  const long long steal0 = steal_jiffies();
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(seconds * 1000 / 50);
  auto lat = kestrel::kernel::testing::operator_session(op, n, 50, 2000, [](int id) {
    return "{\"id\":" + std::to_string(id) + ",\"cmd\":\"set_ptu\",\"pan_deg\":" + std::to_string(id % 40) +
           ",\"tilt_deg\":-10}";
  });
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long long steal = steal_jiffies() - steal0;
  if (cond == Condition::kAttacked) attack.stop();
  stop_load = true;
  for (auto& t : load) t.join();
  stop = true;
  loop.join();
  const auto& st = server.loop_stats();
  std::printf("%s, %s: %llu periods; loop lateness (us) p50 %.0f, p90 %.0f, p99 %.0f, p99.9 %.0f, max %.0f; %llu overruns\n",
              name(cond), fifo ? "SCHED_FIFO loop" : "normal priority", static_cast<unsigned long long>(st.count()),
              st.quantile_us(0.5), st.quantile_us(0.9), st.quantile_us(0.99), st.quantile_us(0.999), st.max_us(),
              static_cast<unsigned long long>(st.overruns()));
  std::printf("  lateness histogram (periods):");
  const double edges[] = {0, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 1e12};
  const char* labels[] = {"<0.1", "0.1-0.2", "0.2-0.5", "0.5-1", "1-2", "2-5", "5-10", "10-20", ">=20"};
  for (int i = 0; i < 9; ++i) {
    const double f = fraction_below(st, edges[i + 1]) - fraction_below(st, edges[i]);
    std::printf(" %s ms: %.0f%s", labels[i], f * static_cast<double>(st.count()), i < 8 ? "," : "\n");
  }
  std::sort(work_us.begin(), work_us.end());
  auto wq = [&](double q) {
    return work_us.empty() ? 0.0 : work_us[std::min(work_us.size() - 1, static_cast<size_t>(q * static_cast<double>(work_us.size())))];
  };
  std::printf("  control thread CPU per period (us): p50 %.0f, p99 %.0f, p99.9 %.0f, max %.0f; preempted %ld times, "
              "blocked %ld times besides its sleeps; VM steal %.1f%% of the 2 CPUs\n",
              wq(0.5), wq(0.99), wq(0.999), work_us.empty() ? 0.0 : work_us.back(), preempted,
              waits - static_cast<long>(st.count()),
              100.0 * static_cast<double>(steal) / (wall_s * 100.0 * 2));
  std::printf("  operator: %zu commands, reply p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", lat.ms.size(), lat.quantile(0.5),
              lat.quantile(0.99), lat.max());
  if (cond == Condition::kAttacked)
    std::printf("  attack: %llu flood lines, %llu squatter connects, %llu guesses\n",
                static_cast<unsigned long long>(attack.counts().flood_lines.load()),
                static_cast<unsigned long long>(attack.counts().squatter_connects.load()),
                static_cast<unsigned long long>(attack.counts().guesses.load()));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 20;
  for (bool fifo : {false, true})
    for (Condition c : {Condition::kQuiet, Condition::kCpuLoad, Condition::kAttacked}) run(seconds, c, fifo);
  return 0;
}
