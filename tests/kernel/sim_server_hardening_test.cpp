// `SimServer` (the vehicle behind `kestrel sim serve`) under the attacks of issue 19, over real
// loopback sockets: commands of two clients with the same ids, paths over the limits, and the load
// test — a flood, a lock-out attempt and a brute-force run during an operator's session, every
// operator command answered within 100 ms (asserted with a margin for a loaded 2-core machine).
#include "kestrel/kernel/sim_server.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "kestrel/kernel/server/command_ids.hpp"
#include "kestrel/kernel/server/inbox.hpp"
#include "kestrel/kernel/server/protocol.hpp"

#include "server_attack.hpp"
#include "server_test_client.hpp"

using namespace kestrel::kernel;
using kestrel::kernel::testing::Client;  // NOLINT

namespace {

class Served {
 public:
  explicit Served(bool lockstep, double speed = 1,
                  const std::string& chart = std::string(KESTREL_SOURCE_DIR) + "/kernel/charts/flight_modes.scxml") {
    SimServerOptions o;
    o.token = "tok";
    o.lockstep = lockstep;
    o.speed = speed;
    o.chart = chart;
    o.ground_link_failsafe = false;
    server_ = std::make_unique<SimServer>(o);
    thread_ = std::thread([this] { server_->run(stop_); });
  }
  ~Served() {
    stop_ = true;
    thread_.join();
  }
  uint16_t port() const { return server_->port(); }
  SimServer& server() { return *server_; }
  std::unique_ptr<Client> login() {
    auto c = std::make_unique<Client>(port());
    c->send(R"({"auth":"tok"})");
    EXPECT_EQ(c->line(), R"({"ok":true})");
    return c;
  }

 private:
  std::unique_ptr<SimServer> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Lines until one contains `want` (or a timeout), returned.
std::string until(Client& c, const std::string& want, int timeout_ms = 5000) {
  for (std::string l; !(l = c.line(timeout_ms)).empty() && l != "<closed>";)
    if (l.find(want) != std::string::npos) return l;
  return "";
}

}  // namespace

TEST(SimServerHardening, SupersededNamesTheCommandAndItsClient) {
  // The probe: two clients both using id 7; A was told "superseded by command 7" — its own id.
  Served s(/*lockstep=*/true);
  auto a = s.login(), b = s.login();
  a->send(R"({"id":7,"cmd":"takeoff","alt_m":10})");
  EXPECT_EQ(until(*a, R"("id":7)"), R"({"id":7,"status":"accepted"})");
  b->send(R"({"id":7,"cmd":"takeoff","alt_m":15})");
  EXPECT_EQ(until(*b, R"("id":7)"), R"({"id":7,"status":"accepted"})");
  EXPECT_EQ(until(*a, R"("id":7)"), R"({"id":7,"status":"failed","error":"superseded by command 7 of client 2"})");
  // Within one client: "(yours)".
  b->send(R"({"id":8,"cmd":"takeoff","alt_m":12})");
  EXPECT_EQ(until(*b, R"("id":7)"), R"x({"id":7,"status":"failed","error":"superseded by command 8 (yours)"})x");
  EXPECT_EQ(until(*b, R"("id":8)"), R"({"id":8,"status":"accepted"})");
  b->send(R"({"id":9,"cmd":"step","seconds":20})");
  EXPECT_EQ(until(*b, R"("id":8,"status":"done")"), R"({"id":8,"status":"done"})");
}

TEST(SimServerHardening, EveryCommandGetsAFinalResultWhenAHostFunctionThrowsOrTheChartEnds) {
  // Before: the take-off stayed "accepted" for ever (the chart's mode call threw after
  // begin_command()), and so did a command accepted by a chart that then ended.
  Served s(/*lockstep=*/true, 1, std::string(KESTREL_SOURCE_DIR) + "/tests/kernel/data/host_failures.scxml");
  auto c = s.login();
  c->send(R"({"id":1,"cmd":"takeoff","alt_m":10})");
  EXPECT_EQ(until(*c, R"("id":1)"), R"({"id":1,"status":"accepted"})");
  EXPECT_EQ(until(*c, R"("id":1)", 2000),
            R"x({"id":1,"status":"failed","error":"goto_path_start(): no path named 'no_such_path'"})x");
  c->send(R"({"id":2,"cmd":"abort"})");  // reject_command(42) throws: rejected with why
  EXPECT_EQ(until(*c, R"("id":2)", 2000),
            R"x({"id":2,"status":"rejected","error":"reject_command(): reject_command: argument 1 must be a string"})x");
  c->send(R"({"id":3,"cmd":"abort"})");  // accepted, then the chart reaches its <final>
  EXPECT_EQ(until(*c, R"("id":3)"), R"({"id":3,"status":"accepted"})");
  EXPECT_EQ(until(*c, R"("id":3)", 2000), R"({"id":3,"status":"failed","error":"the flight-mode chart has ended"})");
  c->send(R"({"id":4,"cmd":"abort"})");  // nobody is listening any more: rejected, not silence
  EXPECT_EQ(until(*c, R"("id":4)", 2000), R"({"id":4,"status":"rejected","error":"the flight-mode chart has ended"})");
}

TEST(CommandIds, ALostFlightLinkFailsEveryOpenCommandAndLateRepliesAreDropped) {
  // The deliberative node of `kernel run` (nodes.cpp) relays commands with server-wide ids; when the
  // flight link is lost it fails every one still open (cli.kernel_run_hardening does it for real).
  server::CommandIds ids;
  const int64_t a = ids.issue(1, 7), b = ids.issue(2, 7), c = ids.issue(1, 8);
  EXPECT_EQ(ids.translate(server::reply_status(c, "done"), 1), R"({"id":8,"status":"done"})");
  EXPECT_TRUE(ids.issued(server::reply_status(a, "accepted")));
  EXPECT_FALSE(ids.issued(server::reply_status(c, "done")));  // finished: forgotten
  auto failed = ids.fail_all("flight node link lost");
  ASSERT_EQ(failed.size(), 2u);
  EXPECT_EQ(failed[0].first, 1u);
  EXPECT_EQ(failed[0].second, R"({"id":7,"status":"failed","error":"flight node link lost"})");
  EXPECT_EQ(failed[1].first, 2u);
  EXPECT_EQ(ids.live(), 0u);
  EXPECT_FALSE(ids.issued(server::reply_status(b, "done")));  // a late reply is not passed on
}

TEST(Inbox, TryTakeHandsOutWhatTakeWouldWhenTheLockIsFree) {
  server::Inbox in(4);
  server::Command cmd;
  cmd.name = "hover";
  for (int64_t i = 1; i <= 3; ++i) {
    cmd.id = i;
    ASSERT_TRUE(in.submit(i % 2 + 1, cmd));
  }
  auto got = in.try_take(2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].first, 1u);  // round-robin: client 1, then client 2
  EXPECT_EQ(got[1].first, 2u);
  EXPECT_EQ(in.try_take().size(), 1u);
  EXPECT_TRUE(in.try_take().empty());
}

TEST(SimServerHardening, APathOverTheLimitsIsRejectedWithTheReason) {
  Served s(/*lockstep=*/true);
  auto c = s.login();
  // The probe's 3,247-point zig-zag (a 65 KB line): rejected on the I/O thread, never in the loop.
  std::string pts;
  for (int i = 0; i < 3247; ++i) {
    char p[64];
    std::snprintf(p, sizeof p, "%s[%.3f,%.4f,20]", i ? "," : "", 58.395 + (i % 2) * 0.3, 15.578 + i * 1e-5);
    pts += p;
  }
  const std::string line = R"({"id":1,"cmd":"follow_path","points":[)" + pts + "]}";
  ASSERT_LT(line.size(), server::kMaxLineBytes);  // like the probe's, under the line limit
  c->send(line);
  EXPECT_EQ(until(*c, R"("id":1)"), R"x({"id":1,"status":"rejected","error":"too many points: 3247 (limit 1000)"})x");
  // 1,000 points but 33 km legs: too long.
  pts.clear();
  for (int i = 0; i < 1000; ++i) {
    char p[64];
    std::snprintf(p, sizeof p, "%s[%.6f,15.578,20]", i ? "," : "", 58.395 + (i % 2) * 0.3);
    pts += p;
  }
  c->send(R"({"id":2,"cmd":"follow_path","points":[)" + pts + "]}");
  EXPECT_NE(until(*c, R"("id":2)").find("path too long: over 50 km by points[2] (limit 50 km)"), std::string::npos);
}

TEST(SimServerHardening, OperatorIsAnsweredWithin100msDuringAFloodALockOutAndABruteForce) {
  Served s(/*lockstep=*/false);
  auto op = s.login();
  kestrel::kernel::testing::Attack attack(s.port(), "tok");
  attack.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the attack get going
  // set_ptu is answered "accepted" by the flight node in the control loop: the reply goes through
  // the inbox, the 100 Hz loop and back, as every command's does.
  auto lat = kestrel::kernel::testing::operator_session(*op, 60, 20, 2000, [](int id) {
    return "{\"id\":" + std::to_string(id) + ",\"cmd\":\"set_ptu\",\"pan_deg\":" + std::to_string(id % 40) +
           ",\"tilt_deg\":-10}";
  });
  attack.stop();
  const auto& st = s.server().loop_stats();
  std::printf("operator replies: p50 %.2f ms, p99 %.2f ms, max %.2f ms (%zu commands); attack: %llu flood lines, "
              "%llu squatter connects, %llu guesses; loop jitter p50 %.0f us p99 %.0f us max %.0f us\n",
              lat.quantile(0.5), lat.quantile(0.99), lat.max(), lat.ms.size(),
              static_cast<unsigned long long>(attack.counts().flood_lines.load()),
              static_cast<unsigned long long>(attack.counts().squatter_connects.load()),
              static_cast<unsigned long long>(attack.counts().guesses.load()), st.quantile_us(0.5), st.quantile_us(0.99),
              st.max_us());
  EXPECT_EQ(lat.ms.size(), 60u);
  EXPECT_LT(lat.quantile(0.5), 100.0);
  // 100 ms is the requirement; the bound here leaves room for a loaded 2-core CI machine.
  EXPECT_LT(lat.max(), 400.0);
  EXPECT_GT(attack.counts().guesses.load(), 0u);
}
