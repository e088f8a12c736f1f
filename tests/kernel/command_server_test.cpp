// The command server over real loopback sockets: authentication, replies, malformed and oversize
// lines, floods, slow and half-open clients, connection limits; and the defences of issue 19:
// nothing read after a failed auth, rate-limited attempts on the injected clock, unauthenticated
// connections in their own budget, one bounded queue per client.
#include "kestrel/kernel/server/command_server.hpp"
#include "kestrel/kernel/server/inbox.hpp"
#include "server_test_client.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <thread>

using namespace kestrel::kernel::server;
using kestrel::kernel::testing::Client;

namespace {

/// Records commands and answers each with accepted+done through the server.
struct EchoSink : CommandSink {
  CommandServer* server = nullptr;
  std::mutex mu;
  std::vector<Command> got;
  bool submit(ClientId c, Command cmd) override {
    std::lock_guard lk(mu);
    got.push_back(cmd);
    server->reply(c, reply_status(cmd.id, "accepted"));
    server->reply(c, reply_status(cmd.id, "done"));
    return true;
  }
};

/// A clock the test moves by hand (thread-safe: the server reads it on its I/O thread).
class ManualClock final : public kestrel::kernel::Clock {
 public:
  kestrel::kernel::Time now() const override { return kestrel::kernel::Time(us_.load()); }
  void sleep_until(kestrel::kernel::Time t) override {
    if (t.count() > us_.load()) us_ = t.count();
  }
  void advance_s(double s) { us_ += static_cast<int64_t>(s * 1e6); }

 private:
  std::atomic<int64_t> us_{0};
};

struct Fixture : ::testing::Test {
  EchoSink sink;
  std::unique_ptr<CommandServer> server;
  void SetUp() override { start({}); }
  void start(ServerOptions o) {
    o.token = "tok";
    if (o.auth_timeout_s == ServerOptions{}.auth_timeout_s) o.auth_timeout_s = 0.5;
    server.reset();
    server = std::make_unique<CommandServer>(o, sink);
    sink.server = server.get();
  }
  std::unique_ptr<Client> authed() {
    auto c = std::make_unique<Client>(server->port());
    c->send(R"({"auth":"tok"})");
    EXPECT_EQ(c->line(), R"({"ok":true})");
    return c;
  }
};

}  // namespace

TEST_F(Fixture, AuthenticatesAndRepliesAcceptedThenDone) {
  auto c = authed();
  c->send(R"({"id":1,"cmd":"takeoff","alt_m":10})");
  EXPECT_EQ(c->line(), R"({"id":1,"status":"accepted"})");
  EXPECT_EQ(c->line(), R"({"id":1,"status":"done"})");
  EXPECT_EQ(server->authenticated_clients(), 1u);
}

TEST_F(Fixture, WrongTokenOrAnyOtherFirstLineClosesTheConnection) {
  Client a(server->port());
  a.send(R"({"auth":"wrong"})");
  EXPECT_NE(a.line().find("\"ok\":false"), std::string::npos);
  EXPECT_EQ(a.line(), "<closed>");
  Client b(server->port());
  b.send(R"({"id":1,"cmd":"hover"})");
  b.line();
  EXPECT_EQ(b.line(), "<closed>");
  EXPECT_TRUE(sink.got.empty());
}

TEST_F(Fixture, MalformedLinesGetAnErrorAndTheConnectionStaysUp) {
  auto c = authed();
  c->send("this is not json");
  EXPECT_NE(c->line().find(R"("status":"error")"), std::string::npos);
  c->send(R"({"id":4,"cmd":"warp","factor":9})");
  EXPECT_EQ(c->line(), R"({"id":4,"status":"rejected","error":"unknown command 'warp'"})");
  c->send(R"({"id":5,"cmd":"takeoff","alt_m":-1})");
  EXPECT_NE(c->line().find("rejected"), std::string::npos);
  c->send(std::string(200000, 'x'));  // over the 64 KiB line limit
  EXPECT_NE(c->line().find("line too long"), std::string::npos);
  c->send(R"({"id":6,"cmd":"hover"})");
  EXPECT_EQ(c->line(), R"({"id":6,"status":"accepted"})");
}

TEST_F(Fixture, AHalfOpenClientIsDroppedAfterTheAuthTimeout) {
  Client c(server->port());
  EXPECT_NE(c.line(2000).find("authentication timed out"), std::string::npos);  // it never said anything
  EXPECT_EQ(c.line(), "<closed>");
  EXPECT_GE(server->stats().auth_failures, 1u);
  EXPECT_EQ(server->stats().auth_timeouts, 1u);
}

TEST_F(Fixture, AFloodIsThrottledAndOthersAreStillServed) {
  auto flooder = authed();
  // 20 000 malformed lines written without reading a single reply.
  std::string burst;
  for (int i = 0; i < 2000; ++i) burst += "{\"id\":1,\"cmd\":\n";
  std::thread t([&] {
    for (int k = 0; k < 10; ++k) flooder->send_raw(burst);
  });
  auto other = authed();
  other->send(R"({"id":7,"cmd":"hover"})");
  EXPECT_EQ(other->line(), R"({"id":7,"status":"accepted"})");
  // Drain the flooder: every line got an error reply (reading pauses, nothing is lost).
  int errors = 0;
  for (std::string l; (l = flooder->line(1000)) != "" && l != "<closed>";) errors += l.find("error") != std::string::npos;
  t.join();
  for (std::string l; (l = flooder->line(500)) != "" && l != "<closed>";) errors += l.find("error") != std::string::npos;
  EXPECT_EQ(errors, 20000);
}

TEST_F(Fixture, ASlowSubscriberLosesTelemetryNotTheServer) {
  auto slow = authed();
  int rcv = 4096;
  setsockopt(slow->fd(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
  slow->send(R"({"cmd":"subscribe","rate_hz":50})");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  Telemetry t;
  t.mode = std::string(400, 'm');  // fat lines fill the socket quickly
  for (int i = 0; i < 20000; ++i) {
    t.t_s = i * 0.02;
    server->publish(t);
  }
  auto st = server->stats();
  for (int i = 0; i < 50 && st.telemetry_dropped == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    st = server->stats();
  }
  EXPECT_GT(st.telemetry_dropped, 0u);
  auto fast = authed();  // the server still answers
  fast->send(R"({"id":8,"cmd":"abort"})");
  EXPECT_EQ(fast->line(), R"({"id":8,"status":"accepted"})");
  // The slow one still gets well-formed lines when it finally reads.
  EXPECT_EQ(slow->line().rfind("{\"type\":\"telemetry\"", 0), 0u);
}

TEST_F(Fixture, TelemetryFollowsTheSubscribedRateInVirtualTime) {
  auto c = authed();
  c->send(R"({"cmd":"subscribe","rate_hz":2})");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  Telemetry t;
  for (int i = 0; i <= 200; ++i) {  // 2 s of 100 Hz samples
    t.t_s = i * 0.01;
    server->publish(t);
  }
  int n = 0;
  while (c->line(300).rfind("{\"type\"", 0) == 0) ++n;
  EXPECT_GE(n, 4);
  EXPECT_LE(n, 5);
}

TEST_F(Fixture, RefusesClientsBeyondTheLimit) {
  ServerOptions o;
  o.max_clients = 2;
  start(o);
  auto a = authed(), b = authed();
  Client c(server->port());
  EXPECT_NE(c.line().find("too many clients"), std::string::npos);
}

TEST(CommandServer, BindsLoopbackOnlyByDefault) {
  EchoSink sink;
  CommandServer s(ServerOptions{}, sink);
  EXPECT_EQ(ServerOptions{}.address, "127.0.0.1");
  EXPECT_GT(s.port(), 0);
  ServerOptions bad;
  bad.address = "not-an-address";
  EXPECT_THROW(CommandServer(bad, sink), std::runtime_error);
}

TEST(GroundLinkMonitor, PlainClientsHoldTheLinkHeartbeatClientsOnlyWhileTheyBeat) {
  GroundLinkMonitor m(3.0);
  EXPECT_FALSE(m.update({0, 0, 0}, 0.0));  // nobody connected
  EXPECT_TRUE(m.update({1, 0, 0}, 1.0));   // a client that never sent a heartbeat: up while connected
  EXPECT_TRUE(m.update({0, 1, 1}, 2.0));   // it switched to heartbeats
  EXPECT_TRUE(m.update({0, 1, 1}, 4.9));
  EXPECT_TRUE(m.update({0, 1, 1}, 5.0));   // 3 s after the last beat: still within the timeout
  EXPECT_FALSE(m.update({0, 1, 1}, 5.1));  // silent for longer: the link is lost, connection or not
  EXPECT_TRUE(m.update({0, 1, 2}, 9.0));   // a beat again: up at once
  EXPECT_TRUE(m.update({1, 1, 2}, 20.0));  // any plain client keeps it up
  EXPECT_FALSE(m.update({0, 0, 2}, 20.1));
}

TEST_F(Fixture, HeartbeatsAreCountedPerClientAndNeedNoReply) {
  auto wait_for = [&](const std::function<bool(const LinkActivity&)>& pred) {
    for (int i = 0; i < 300 && !pred(server->link_activity()); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return pred(server->link_activity());
  };
  auto a = authed();
  auto b = authed();
  ASSERT_TRUE(wait_for([](const LinkActivity& l) { return l.plain_clients == 2; }));
  a->send(R"({"cmd":"heartbeat"})");
  a->send(R"({"cmd":"heartbeat"})");
  ASSERT_TRUE(wait_for([](const LinkActivity& l) { return l.beats == 2; }));
  LinkActivity l = server->link_activity();
  EXPECT_EQ(l.plain_clients, 1u);
  EXPECT_EQ(l.heartbeat_clients, 1u);
  EXPECT_EQ(server->authenticated_clients(), 2u);
  a->send(R"({"id":7,"cmd":"hover"})");  // no reply was owed for the heartbeats: the next line is #7's
  EXPECT_EQ(a->line(), R"({"id":7,"status":"accepted"})");
  EXPECT_EQ(a->line(), R"({"id":7,"status":"done"})");
  a->send(R"({"cmd":"heartbeat","extra":1})");
  EXPECT_NE(a->line().find("heartbeat expects"), std::string::npos);
  a.reset();
  ASSERT_TRUE(wait_for([](const LinkActivity& l) { return l.heartbeat_clients == 0 && l.plain_clients == 1; }));
  b.reset();
  ASSERT_TRUE(wait_for([](const LinkActivity& l) { return l.plain_clients == 0; }));
  EXPECT_EQ(server->stats().heartbeats, 2u);
}

// ---- issue 19: authentication ------------------------------------------------------------------

TEST_F(Fixture, NothingIsReadAfterAFailedAuthEvenInTheSameWrite) {
  // The probe: a wrong guess, the right token and a command in one write used to authenticate and fly.
  Client c(server->port());
  c.send_raw("{\"auth\":\"x\"}\n{\"auth\":\"tok\"}\n{\"id\":1,\"cmd\":\"takeoff\",\"alt_m\":20}\n");
  EXPECT_EQ(c.line(), R"({"ok":false,"error":"authentication failed"})");
  EXPECT_EQ(c.line(), "<closed>");
  auto st = server->stats();
  EXPECT_EQ(st.authenticated, 0u);
  EXPECT_EQ(st.commands, 0u);
  EXPECT_TRUE(sink.got.empty());
}

TEST(CommandServerAuth, GuessesAreRateLimitedPerPeerOnTheInjectedClock) {
  ManualClock clock;  // frozen unless the test moves it
  EchoSink sink;
  ServerOptions o;
  o.token = "right";
  o.clock = &clock;
  CommandServer server(o, sink);
  sink.server = &server;
  // The probe: 200 guesses, then the right token. With time frozen only the peer's burst of 5 is
  // compared at all; the rest, the right token included, are refused unevaluated.
  int failed = 0, limited = 0;
  for (int i = 0; i < 200; ++i) {
    Client c(server.port());
    c.send(R"({"auth":"guess)" + std::to_string(i) + R"("})");
    std::string l = c.line();
    failed += l == R"({"ok":false,"error":"authentication failed"})";
    limited += l.find("too many failed authentication attempts from 127.0.0.1: retry in 1.1 s") != std::string::npos;
  }
  EXPECT_EQ(failed, 5);
  EXPECT_EQ(limited, 195);
  {
    Client c(server.port());
    c.send(R"({"auth":"right"})");
    EXPECT_NE(c.line().find("too many failed authentication attempts"), std::string::npos);
  }
  clock.advance_s(1.0);  // one token back: the next attempt is compared
  Client c(server.port());
  c.send(R"({"auth":"right"})");
  EXPECT_EQ(c.line(), R"({"ok":true})");
  auto st = server.stats();
  EXPECT_EQ(st.auth_failures, 5u);
  EXPECT_EQ(st.auth_rate_limited, 196u);
}

TEST(CommandServerAuth, TheGlobalBudgetHoldsAcrossPeers) {
  ManualClock clock;
  EchoSink sink;
  ServerOptions o;
  o.token = "right";
  o.clock = &clock;
  o.auth_limits.peer_burst = 100;
  o.auth_limits.global_burst = 3;
  CommandServer server(o, sink);
  const char* peers[] = {"127.0.0.2", "127.0.0.3", "127.0.0.4", "127.0.0.5"};
  std::vector<std::string> answers;
  for (const char* p : peers) {
    Client c(server.port(), p);
    c.send(R"({"auth":"wrong"})");
    answers.push_back(c.line());
  }
  EXPECT_EQ(answers[2], R"({"ok":false,"error":"authentication failed"})");
  EXPECT_NE(answers[3].find("too many failed authentication attempts from 127.0.0.5"), std::string::npos);
}

TEST(AuthLimiter, TokenBucketsRefillWithTimeAndStayBounded) {
  AuthLimits lim;
  lim.max_peers = 3;
  AuthLimiter l(lim);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(l.wait_s("a", 0.0), 0.0);
    l.failed("a", 0.0);
  }
  EXPECT_NEAR(l.wait_s("a", 0.0), 1.0, 1e-9);
  EXPECT_NEAR(l.wait_s("a", 0.25), 0.75, 1e-9);
  EXPECT_EQ(l.wait_s("a", 1.0), 0.0);
  EXPECT_EQ(l.wait_s("b", 0.0), 0.0);  // another peer is not held back by a's failures
  for (const char* p : {"b", "c", "d", "e", "f"}) l.failed(p, 2.0);
  EXPECT_LE(l.peers(), 3u);
}

TEST(AuthLimiter, TokensCompareEqualOnlyWhenIdentical) {
  EXPECT_TRUE(token_equals("s3cret", "s3cret"));
  EXPECT_FALSE(token_equals("s3cre", "s3cret"));
  EXPECT_FALSE(token_equals("s3cretX", "s3cret"));
  EXPECT_FALSE(token_equals("S3cret", "s3cret"));
  EXPECT_FALSE(token_equals("", "s3cret"));
  EXPECT_FALSE(token_equals("", ""));  // an empty token never authenticates
  EXPECT_FALSE(token_equals("s3crets3cret", "s3cret"));
}

TEST(CommandServerAuth, TheAuthDeadlineIsOnTheInjectedClock) {
  ManualClock clock;
  EchoSink sink;
  ServerOptions o;
  o.token = "tok";
  o.clock = &clock;
  o.auth_timeout_s = 2;
  CommandServer server(o, sink);
  Client c(server.port());
  EXPECT_EQ(c.line(300), "");  // 0.3 s of real time, none of the server's: still open
  clock.advance_s(2.0);
  EXPECT_NE(c.line().find("authentication timed out after 2.0 s"), std::string::npos);
  EXPECT_EQ(c.line(), "<closed>");
}

TEST_F(Fixture, SilentConnectionsCannotLockTheOperatorOut) {
  // The probe: twelve clients that connect and never authenticate, reconnecting as soon as they are
  // closed, used to fill the 8 client slots (0 of 40 operator connects in 20 s).
  std::atomic<bool> stop{false};
  std::atomic<int> reconnects{0};
  std::vector<std::thread> squatters;
  for (int i = 0; i < 12; ++i)
    squatters.emplace_back([&] {
      while (!stop) {
        Client c(server->port());
        c.line(1000);  // wait until evicted or timed out, then come back at once
        ++reconnects;
      }
    });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  int ok = 0;
  for (int i = 0; i < 40; ++i) {
    Client op(server->port());
    op.send(R"({"auth":"tok"})");
    ok += op.line() == R"({"ok":true})";
  }
  stop = true;
  for (auto& t : squatters) t.join();
  EXPECT_EQ(ok, 40);
  EXPECT_GT(server->stats().evicted_unauthenticated, 0u);
  std::printf("operator connects: %d of 40 authenticated; %d squatter reconnects\n", ok, reconnects.load());
}

TEST_F(Fixture, AuthenticatedClientsKeepTheirSlots) {
  ServerOptions o;
  o.max_clients = 2;
  o.max_unauthenticated = 2;
  start(o);
  auto a = authed(), b = authed();
  std::vector<std::unique_ptr<Client>> silent;
  for (int i = 0; i < 6; ++i) silent.push_back(std::make_unique<Client>(server->port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  a->send(R"({"id":1,"cmd":"hover"})");
  EXPECT_EQ(a->line(), R"({"id":1,"status":"accepted"})");
  b->send(R"({"id":2,"cmd":"hover"})");
  EXPECT_EQ(b->line(), R"({"id":2,"status":"accepted"})");
}

// ---- issue 19: one bounded queue per client --------------------------------------------------

TEST(CommandServerInbox, AFloodingClientFillsOnlyItsOwnQueue) {
  Inbox inbox(16);  // nobody drains it: the worst case for the other client
  ServerOptions o;
  o.token = "tok";
  CommandServer server(o, inbox);
  auto login = [&] {
    auto c = std::make_unique<Client>(server.port());
    c->send(R"({"auth":"tok"})");
    EXPECT_EQ(c->line(), R"({"ok":true})");
    return c;
  };
  auto flooder = login(), other = login();
  std::string burst;
  for (int i = 0; i < 100; ++i) burst += R"({"id":)" + std::to_string(i) + R"(,"cmd":"hover"})" "\n";
  flooder->send_raw(burst);
  int flooder_busy = 0;
  for (std::string l; (l = flooder->line(500)) != "";) flooder_busy += l.find("busy") != std::string::npos;
  EXPECT_EQ(flooder_busy, 84);
  for (int i = 0; i < 10; ++i) other->send(R"({"id":)" + std::to_string(1000 + i) + R"(,"cmd":"hover"})");
  EXPECT_EQ(other->line(500), "");  // no "busy" for it: all ten wait in its own queue
  EXPECT_EQ(inbox.size(), 26u);
  // Handed out round-robin: the other client's commands are not stuck behind the flood.
  auto batch = inbox.take(6);
  std::vector<int64_t> ids;
  for (auto& [c, cmd] : batch) ids.push_back(cmd.id);
  EXPECT_EQ(ids, (std::vector<int64_t>{0, 1000, 1, 1001, 2, 1002}));
}

TEST(Inbox, RoundRobinOverClientsAndBoundedPerClient) {
  Inbox in(2);
  auto cmd = [](int64_t id) {
    Command c;
    c.id = id;
    c.name = "hover";
    return c;
  };
  EXPECT_TRUE(in.submit(5, cmd(1)));
  EXPECT_TRUE(in.submit(5, cmd(2)));
  EXPECT_FALSE(in.submit(5, cmd(3)));  // client 5's queue is full
  EXPECT_TRUE(in.submit(9, cmd(10)));  // client 9 is not affected
  EXPECT_TRUE(in.submit(2, cmd(20)));
  std::vector<std::pair<ClientId, int64_t>> got;
  for (auto& [c, x] : in.take(2)) got.emplace_back(c, x.id);
  for (auto& [c, x] : in.take()) got.emplace_back(c, x.id);
  EXPECT_EQ(got, (std::vector<std::pair<ClientId, int64_t>>{{2, 20}, {5, 1}, {9, 10}, {5, 2}}));
  EXPECT_EQ(in.size(), 0u);
}
