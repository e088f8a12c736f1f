// The flight loop's jitter with and without an attack on the command server (issue 19): runs
// `SimServer` in real time for S seconds twice — quiet, then with the flood, lock-out and
// brute-force attackers of tests/kernel/server_attack.hpp — with an operator sending a command
// every 50 ms, and prints, for each run, the distribution of the control loop's lateness (the
// executive's 1 us histogram, as quantiles) and the operator's reply latencies. This is the table
// in docs/SECURITY.md.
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

#include "kestrel/kernel/sim_server.hpp"
#include "server_attack.hpp"

using namespace kestrel::kernel;

namespace {

void run(double seconds, bool attacked, bool fifo) {
  SimServerOptions o;
  o.token = "tok";
  o.chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml";
  o.ground_link_failsafe = false;
  o.realtime_priority = fifo;
  SimServer server(o);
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
  std::printf("%s, %s: %llu periods; loop lateness (us) p50 %.0f, p90 %.0f, p99 %.0f, p99.9 %.0f, max %.0f; %llu overruns",
              attacked ? "attacked" : "quiet", fifo ? "SCHED_FIFO loop" : "normal priority",
              static_cast<unsigned long long>(st.count()), st.quantile_us(0.5), st.quantile_us(0.9), st.quantile_us(0.99),
              st.quantile_us(0.999), st.max_us(), static_cast<unsigned long long>(st.overruns()));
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
