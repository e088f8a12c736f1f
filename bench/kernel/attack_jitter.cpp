// The flight loop's jitter with and without an attack on the command server (issue 19): runs
// `SimServer` in real time for S seconds twice — quiet, then with the flood, lock-out and
// brute-force attackers of tests/kernel/server_attack.hpp — with an operator sending a command
// every 50 ms, and prints, for each run, the control loop's lateness quantiles and a histogram of
// it, and the operator's reply latencies. This is the table in docs/SECURITY.md.
//
// Each pair runs twice: the control loop at normal priority, and under SCHED_FIFO
// (SimServerOptions::realtime_priority, `sim serve --realtime-priority`; ignored without root or
// CAP_SYS_NICE).
//
// usage: kernel_attack_jitter [SECONDS]   (default 20)
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "kestrel/kernel/sim_server.hpp"
#include "server_attack.hpp"

using namespace kestrel::kernel;

namespace {

struct Histogram {
  // Lateness of each control period against the first one's, in microseconds.
  static constexpr double kEdges_us[] = {50, 100, 200, 500, 1000, 2000, 5000, 10000};
  std::vector<uint64_t> counts = std::vector<uint64_t>(std::size(kEdges_us) + 1, 0);
  void add(double us) {
    size_t i = 0;
    while (i < std::size(kEdges_us) && us >= kEdges_us[i]) ++i;
    ++counts[i];
  }
};

void run(double seconds, bool attacked, bool fifo) {
  SimServerOptions o;
  o.token = "tok";
  o.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
  o.ground_link_failsafe = false;
  o.realtime_priority = fifo;
  SimServer server(o);
  Histogram hist;
  std::chrono::steady_clock::time_point first;
  bool have_first = false;
  server.on_tick([&](Time now, const FlightNode&) {
    auto t = std::chrono::steady_clock::now();
    if (!have_first) first = t - std::chrono::duration_cast<std::chrono::steady_clock::duration>(now), have_first = true;
    double late_us = std::chrono::duration<double, std::micro>(t - first - now).count();
    hist.add(late_us < 0 ? 0 : late_us);
  });
  std::atomic<bool> stop{false};
  std::thread loop([&] { server.run(stop); });
  kestrel::kernel::testing::Client op(server.port());
  op.send(R"({"auth":"tok"})");
  op.line();
  kestrel::kernel::testing::Attack attack(server.port(), "tok");
  if (attacked) attack.start();
  const int n = static_cast<int>(seconds * 1000 / 50);
  auto lat = kestrel::kernel::testing::operator_session(op, n, 50, 2000, [](int id) {
    return "{\"id\":" + std::to_string(id) + ",\"cmd\":\"set_ptu\",\"pan_deg\":" + std::to_string(id % 40) +
           ",\"tilt_deg\":-10}";
  });
  if (attacked) attack.stop();
  stop = true;
  loop.join();
  const auto& st = server.loop_stats();
  std::printf("%s, %s: %llu periods; loop lateness p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.0f us, %llu overruns\n",
              attacked ? "attacked" : "quiet", fifo ? "SCHED_FIFO loop" : "normal priority", static_cast<unsigned long long>(st.count()), st.quantile_us(0.5),
              st.quantile_us(0.99), st.quantile_us(0.999), st.max_us(), static_cast<unsigned long long>(st.overruns()));
  std::printf("  histogram of tick lateness (us):");
  for (size_t i = 0; i < hist.counts.size(); ++i) {
    if (i < std::size(Histogram::kEdges_us)) std::printf(" <%g: %llu", Histogram::kEdges_us[i], static_cast<unsigned long long>(hist.counts[i]));
    else std::printf(" >=%g: %llu", Histogram::kEdges_us[i - 1], static_cast<unsigned long long>(hist.counts[i]));
  }
  std::printf("\n  operator: %zu commands, reply p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", lat.ms.size(), lat.quantile(0.5),
              lat.quantile(0.99), lat.max());
  if (attacked)
    std::printf("  attack: %llu flood lines, %llu squatter connects, %llu guesses\n",
                static_cast<unsigned long long>(attack.counts().flood_lines.load()),
                static_cast<unsigned long long>(attack.counts().squatter_connects.load()),
                static_cast<unsigned long long>(attack.counts().guesses.load()));
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 20;
  for (bool fifo : {false, true}) {
    run(seconds, false, fifo);
    run(seconds, true, fifo);
  }
  return 0;
}
