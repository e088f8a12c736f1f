// How much viewers slow a flight: the default two-UAV search-and-rescue mission flown by the station
// in lockstep, as fast as the machine goes (speed 0), with N WebSocket viewers on loopback reading
// everything (one client thread, as a browser's would), or N viewers that never read (the slow ones,
// whose telemetry is dropped). The bare mission (no station) is the reference. Wall time per flight.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/tasks/sar.hpp"
#include "server.hpp"
#include "station.hpp"

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using namespace kestrel;

double process_cpu() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double thread_cpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

station::StationConfig config() {
  station::StationConfig c;
  c.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  c.web_dir = std::string(KESTREL_SOURCE_DIR) + "/apps/kestrel/station/web";
  c.token = "bench";
  c.publish_interval_s = 0;  // a message every step: the most the viewers can be sent
  c.speed = 0;
  c.wall_ms = [] {
    return std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  c.steady_s = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  c.sleep_s = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
  c.thread_cpu_s = thread_cpu;
  return c;
}

/// N viewers on one client thread: each reads every message as it comes (or never, when `read` is false).
class Viewers {
 public:
  Viewers(unsigned short port, int n, bool read) {
    for (int i = 0; i < n; ++i) {
      auto ws = std::make_unique<websocket::stream<beast::tcp_stream>>(ioc_);
      beast::get_lowest_layer(*ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
      ws->handshake("127.0.0.1", "/ws");
      socks_.push_back(std::move(ws));
      bufs_.emplace_back();
    }
    if (read)
      for (size_t i = 0; i < socks_.size(); ++i) pump(i);
    thread_ = std::thread([this] { ioc_.run(); });
  }
  ~Viewers() {
    ioc_.stop();
    thread_.join();
  }
  long messages() const { return messages_; }

 private:
  void pump(size_t i) {
    socks_[i]->async_read(bufs_[i], [this, i](beast::error_code ec, std::size_t) {
      if (ec) return;
      bufs_[i].consume(bufs_[i].size());
      ++messages_;
      pump(i);
    });
  }
  asio::io_context ioc_;
  asio::executor_work_guard<asio::io_context::executor_type> work_{ioc_.get_executor()};
  std::vector<std::unique_ptr<websocket::stream<beast::tcp_stream>>> socks_;
  std::vector<beast::flat_buffer> bufs_;
  long messages_ = 0;
  std::thread thread_;
};

void BM_StationFlight(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool read = state.range(1) != 0;
  station::Station st(config());
  station::Server server(st, "127.0.0.1", 0);
  server.start();
  Viewers viewers(server.port(), n, read);
  while (st.viewers() < static_cast<size_t>(n)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  // One untimed flight first: the process's first flight pays for loading the chart, the scene and
  // the caches (about 0.7 s more on this machine), which is no viewer's doing.
  st.start_mission("{}");
  st.wait();
  const long read_before = viewers.messages();
  const size_t published_before = st.published();
  double cpu = 0;
  for (auto _ : state) {
    st.start_mission("{}");
    st.wait();
    cpu += st.last_flight_cpu_s();
  }
  // The flight thread's own CPU time: what the lockstep loop and its publishing cost, apart from
  // the other agents' load on the machine (the wall time above includes that).
  state.counters["flight_cpu_s"] = cpu / state.iterations();
  state.counters["viewers"] = n;
  state.counters["messages_out"] = static_cast<double>(st.published() - published_before) / state.iterations();
  state.counters["messages_read"] = static_cast<double>(viewers.messages() - read_before) / state.iterations();
}
BENCHMARK(BM_StationFlight)->ArgNames({"viewers", "reading"})
    ->Args({0, 1})->Args({1, 1})->Args({5, 1})->Args({20, 1})->Args({20, 0})
    ->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The figure, "20 viewers at once without slowing a lockstep run by more than 5 %", as a paired
// measurement: this VM's wall times vary by 10-20 % from one flight to the next (other tenants, CPU
// steal), more than the effect sought. So two stations live side by side, one with no viewer and one
// with N reading viewers; each iteration flies one flight on each, in alternating order, and the
// counters are the median and the mean of the per-pair ratio (N viewers / none) - 1, in percent.
// Second argument: the publishing interval in wall milliseconds (0: a message every 0.1 s step, the
// most there can be; 50: the CLI's default, StationConfig::publish_interval_s).
void BM_StationViewerCost(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  station::StationConfig c = config();
  c.publish_interval_s = static_cast<double>(state.range(1)) / 1000.0;
  station::Station bare(c);
  station::Station watched(c);
  station::Server bare_server(bare, "127.0.0.1", 0);
  station::Server watched_server(watched, "127.0.0.1", 0);
  bare_server.start();
  watched_server.start();
  Viewers viewers(watched_server.port(), n, true);
  while (watched.viewers() < static_cast<size_t>(n)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  // One flight: its wall time, and the CPU time the rest of the process (the station's I/O thread and
  // the viewers' client thread; the other station idles) spent meanwhile, as a share of the flight
  // thread's own. That share is the viewers' whole cost: where a core is free for it (this 2-core
  // machine), it cannot slow the flight; on a machine with no core to spare it bounds the slowdown.
  struct Flight {
    double wall_s, others_pct;
  };
  const auto fly = [](station::Station& st) {
    const double p0 = process_cpu();
    const auto t0 = std::chrono::steady_clock::now();
    st.start_mission("{}");
    st.wait();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double flight = st.last_flight_cpu_s();
    return Flight{wall, 100.0 * (process_cpu() - p0 - flight) / flight};
  };
  fly(bare);  // untimed warm-up of both
  fly(watched);
  std::vector<double> ratios, others_watched, others_bare;
  long k = 0;
  for (auto _ : state) {
    Flight with{}, without{};
    if (k++ % 2 == 0) {
      without = fly(bare);
      with = fly(watched);
    } else {
      with = fly(watched);
      without = fly(bare);
    }
    ratios.push_back(with.wall_s / without.wall_s - 1.0);
    others_watched.push_back(with.others_pct);
    others_bare.push_back(without.others_pct);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t m = v.size();
    return m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
  };
  double mean = 0;
  for (double r : ratios) mean += r;
  mean /= static_cast<double>(ratios.size());
  state.counters["viewers"] = n;
  state.counters["slowdown_median_pct"] = 100.0 * median(ratios);
  state.counters["slowdown_mean_pct"] = 100.0 * mean;
  state.counters["slowdown_min_pct"] = 100.0 * *std::min_element(ratios.begin(), ratios.end());
  state.counters["slowdown_max_pct"] = 100.0 * *std::max_element(ratios.begin(), ratios.end());
  state.counters["others_cpu_pct_watched"] = median(others_watched);
  state.counters["others_cpu_pct_bare"] = median(others_bare);
}
BENCHMARK(BM_StationViewerCost)->ArgNames({"viewers", "interval_ms"})->Args({20, 0})->Args({20, 50})->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SarMissionBare(benchmark::State& state) {
  tasks::SarConfig c;
  c.mission.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  c.scene = tasks::default_sar_scene();
  c.mission.area = tasks::default_area();
  {
    kernel::VirtualClock warm;  // untimed, as in BM_StationFlight
    benchmark::DoNotOptimize(tasks::run_sar_mission(c, warm));
  }
  double cpu = 0;
  for (auto _ : state) {
    kernel::VirtualClock clock;
    const double c0 = thread_cpu();
    benchmark::DoNotOptimize(tasks::run_sar_mission(c, clock));
    cpu += thread_cpu() - c0;
  }
  state.counters["flight_cpu_s"] = cpu / state.iterations();
}
BENCHMARK(BM_SarMissionBare)->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
