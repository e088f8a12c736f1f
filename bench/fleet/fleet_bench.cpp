// The fleet bus through a real mosquitto broker on loopback (tests/fleet/broker.hpp): what publish()
// costs the flight loop's thread, end-to-end throughput per QoS (publisher -> broker -> subscriber),
// the one-message latency distribution, and the decoder's cost. Wall time is measured here (and only
// here: the library never reads a clock). Figures and the command in docs/PERFORMANCE.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <vector>

#include "broker.hpp"
#include "kestrel/fleet/message.hpp"
#include "kestrel/fleet/publisher.hpp"
#include "kestrel/fleet/subscriber.hpp"

namespace {

using namespace kestrel::fleet;
using Clock = std::chrono::steady_clock;

const std::string kTelemetry =
    R"({"lat":58.39464088168765,"lon":15.578749992374485,"alt_m":29.98,"vel_ned_mps":[7.99,0.01,-0.02],"yaw_deg":0.3,"mode":"scan","on_ground":false})";

/// 0: telemetry (QoS 0); 1: state (QoS 1, retained); 2: transition (QoS 1, deduplicated by the subscriber).
Kind kind_for(int k) { return k == 0 ? Kind::telemetry : k == 1 ? Kind::state : Kind::transition; }

struct Counter {
  std::mutex mu;
  std::condition_variable cv;
  std::uint64_t n = 0;
  void add() {
    std::lock_guard lock(mu);
    ++n;
    cv.notify_all();
  }
  bool wait_for_count(std::uint64_t target, double seconds) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return n >= target; });
  }
};

/// A broker, a subscriber counting what arrives, and a publisher, all connected.
struct Rig {
  test::Broker broker;
  Counter got;
  Subscriber sub;
  Publisher pub;
  explicit Rig(std::size_t queue = 1 << 16)
      : sub(sub_options(broker), callbacks(got)), pub(pub_options(broker, queue)) {
    test::eventually([&] { return sub.stats().connected && pub.stats().connected; });
    got.wait_for_count(1, 5);  // the publisher's status online
  }
  static SubscriberOptions sub_options(const test::Broker& b) {
    SubscriberOptions o;
    o.broker = {"127.0.0.1", b.port()};
    o.fleet = "bench";
    return o;
  }
  static SubscriberCallbacks callbacks(Counter& c) {
    SubscriberCallbacks cb;
    cb.message = [&c](const Message&) { c.add(); };
    return cb;
  }
  static PublisherOptions pub_options(const test::Broker& b, std::size_t queue) {
    PublisherOptions o;
    o.broker = {"127.0.0.1", b.port()};
    o.fleet = "bench";
    o.vehicle = "uav";
    o.queue_capacity = queue;
    o.max_inflight = 256;
    return o;
  }
};

/// What the flight loop pays per publish(): the queue push and the wake-up, broker connected.
void BM_PublishCall(benchmark::State& state) {
  Rig rig(1 << 22);
  double t = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rig.pub.publish(Kind::telemetry, t += 0.01, kTelemetry));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PublishCall)->Iterations(200000);

/// Messages per second from publish() to the subscriber's callback, in batches of 5,000 (the argument: kind_for).
void BM_Throughput(benchmark::State& state) {
  const int qos = static_cast<int>(state.range(0));
  Rig rig;
  const Kind kind = kind_for(qos);
  std::uint64_t expected = rig.got.n;
  std::uint64_t lost = 0;
  double t = 0;
  for (auto _ : state) {
    for (int i = 0; i < 5000; ++i) rig.pub.publish(kind, t += 0.01, kTelemetry);
    expected += 5000;
    if (!rig.got.wait_for_count(expected, qos == 0 ? 2 : 30)) {
      lost += expected - rig.got.n;  // QoS 0 may be dropped; count it
      expected = rig.got.n;
    }
  }
  state.SetItemsProcessed(state.iterations() * 5000);
  state.counters["lost"] = static_cast<double>(lost);
}
BENCHMARK(BM_Throughput)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// One message at a time: publish() to the subscriber's callback; p50 / p99 / max in microseconds.
void BM_Latency(benchmark::State& state) {
  const int qos = static_cast<int>(state.range(0));
  Rig rig;
  const Kind kind = kind_for(qos);
  std::vector<double> us;
  double t = 0;
  for (auto _ : state) {
    const std::uint64_t target = rig.got.n + 1;
    const auto t0 = Clock::now();
    rig.pub.publish(kind, t += 0.01, kTelemetry);
    rig.got.wait_for_count(target, 5);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    state.SetIterationTime(s);
    us.push_back(s * 1e6);
  }
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[us.size() * 99 / 100];
  state.counters["max_us"] = us.back();
}
BENCHMARK(BM_Latency)->Arg(0)->Arg(2)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_Decode(benchmark::State& state) {
  Message m;
  m.kind = Kind::telemetry;
  m.fleet = "bench";
  m.vehicle = "uav";
  m.session = "0123456789abcdef";
  m.seq = 123456;
  m.t_s = 1234.5;
  m.data = kTelemetry;
  const std::string payload = encode(m);
  const std::string topic = topic_string({"bench", "uav", Kind::telemetry});
  for (auto _ : state) benchmark::DoNotOptimize(decode(topic, payload));
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(payload.size()));
}
BENCHMARK(BM_Decode);

}  // namespace

BENCHMARK_MAIN();
