// The publisher and the subscriber against a real mosquitto broker on loopback (broker.hpp): every
// kind round trip, retained state and the offline status for a late subscriber, messages published
// while the broker is down delivered after it restarts, exactly-once dedup, malformed messages
// reported, and a publisher that never waits for a broker that does not answer.
#include <gtest/gtest.h>

#include <mosquitto.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "broker.hpp"
#include "kestrel/fleet/publisher.hpp"
#include "kestrel/fleet/subscriber.hpp"

namespace kestrel::fleet {
namespace {

using test::Broker;
using test::eventually;

/// Everything a subscriber hands on, kept for the assertions.
struct Inbox {
  std::mutex mu;
  std::vector<Message> messages;
  std::vector<std::string> errors;
  SubscriberCallbacks callbacks() {
    SubscriberCallbacks cb;
    cb.message = [this](const Message& m) {
      std::lock_guard lock(mu);
      messages.push_back(m);
    };
    cb.malformed = [this](const PayloadError& e) {
      std::lock_guard lock(mu);
      errors.push_back(e.what());
    };
    return cb;
  }
  std::size_t count(Kind k) {
    std::lock_guard lock(mu);
    std::size_t n = 0;
    for (const auto& m : messages) n += m.kind == k;
    return n;
  }
  std::vector<Message> of(Kind k) {
    std::lock_guard lock(mu);
    std::vector<Message> out;
    for (const auto& m : messages)
      if (m.kind == k) out.push_back(m);
    return out;
  }
};

SubscriberOptions sub_options(const Broker& b, std::string client_id = "") {
  SubscriberOptions o;
  o.broker = {"127.0.0.1", b.port()};
  o.fleet = "f";
  o.client_id = std::move(client_id);
  return o;
}

PublisherOptions pub_options(std::uint16_t port, std::string vehicle = "uav1") {
  PublisherOptions o;
  o.broker = {"127.0.0.1", port};
  o.fleet = "f";
  o.vehicle = std::move(vehicle);
  o.session = "run1";
  return o;
}

/// A plain MQTT client (libmosquitto, no fleet code) that publishes raw payloads.
void raw_publish(std::uint16_t port, const std::vector<std::pair<std::string, std::string>>& messages, int qos) {
  mosquitto_lib_init();
  mosquitto* m = mosquitto_new(nullptr, true, nullptr);
  ASSERT_EQ(mosquitto_connect(m, "127.0.0.1", port, 5), MOSQ_ERR_SUCCESS);
  mosquitto_loop_start(m);
  for (const auto& [topic, payload] : messages) {
    int mid = 0;
    ASSERT_EQ(mosquitto_publish(m, &mid, topic.c_str(), static_cast<int>(payload.size()), payload.data(), qos, false),
              MOSQ_ERR_SUCCESS);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the QoS handshakes finish
  mosquitto_disconnect(m);
  mosquitto_loop_stop(m, false);
  mosquitto_destroy(m);
}

TEST(FleetBus, EveryKindArrivesWithItsEnvelope) {
  Broker broker;
  Inbox inbox;
  Subscriber sub(sub_options(broker), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  Publisher pub(pub_options(broker.port()));
  pub.publish(Kind::telemetry, 0.1, R"({"lat":58.39})");
  pub.publish(Kind::state, 0.1, R"({"mode":"takeoff"})");
  pub.publish(Kind::transition, 0.2, R"({"entered":["takeoff"]})");
  pub.publish(Kind::saliency, 0.3, R"({"event":"body_confirmed","id":4})");
  pub.publish(Kind::event, 0.4, R"({"type":"overtake"})");
  pub.publish(Kind::track, 0.5, R"({"t":0.5,"track_id":"3","lat":58.4,"lon":15.6})");
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::track) == 1 && inbox.count(Kind::telemetry) == 1; }));
  const auto t = inbox.of(Kind::transition);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].vehicle, "uav1");
  EXPECT_EQ(t[0].session, "run1");
  EXPECT_DOUBLE_EQ(t[0].t_s, 0.2);
  EXPECT_EQ(t[0].data, R"({"entered":["takeoff"]})");
  EXPECT_FALSE(t[0].retained);
  EXPECT_EQ(inbox.of(Kind::saliency).at(0).data, R"({"event":"body_confirmed","id":4})");
  EXPECT_EQ(inbox.of(Kind::track).at(0).data, R"({"lat":58.4,"lon":15.6,"t":0.5,"track_id":"3"})");  // keys sorted
  EXPECT_FALSE(inbox.of(Kind::track).at(0).retained);
  // Status online came first on the connection; sequence numbers count every message of the session.
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::status) == 1; }));
  EXPECT_EQ(inbox.of(Kind::status)[0].data, R"({"online":true})");
  std::set<std::uint64_t> seqs;
  for (const auto& m : inbox.messages) seqs.insert(m.seq);
  EXPECT_EQ(seqs, (std::set<std::uint64_t>{1, 2, 3, 4, 5, 6, 7}));
  EXPECT_TRUE(inbox.errors.empty());
}

/// A burst far beyond the broker's in-flight window (mosquitto's default max_inflight_messages 20)
/// arrives whole: with QoS 2, Debian's mosquitto 2.0.11 held most of such a burst for ever.
TEST(FleetBus, ABurstOfEventsArrivesWhole) {
  Broker broker;
  Inbox inbox;
  Subscriber sub(sub_options(broker), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  Publisher pub(pub_options(broker.port()));
  for (int i = 0; i < 3000; ++i) pub.publish(Kind::event, i, R"({"type":"burst"})");
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::event) == 3000; }, 60)) << inbox.count(Kind::event);
  EXPECT_EQ(sub.stats().duplicates, 0u);
}

TEST(FleetBus, LateSubscriberSeesRetainedStateAndOfflineStatus) {
  Broker broker;
  {
    Publisher pub(pub_options(broker.port(), "uav7"));
    pub.publish(Kind::state, 5.0, R"({"mode":"scan"})");
    pub.publish(Kind::state, 6.0, R"({"mode":"return"})");
    pub.publish(Kind::transition, 6.0, R"({"entered":["return"]})");
    pub.close();
    EXPECT_EQ(pub.stats().sent, pub.stats().published);
  }
  Inbox inbox;
  Subscriber sub(sub_options(broker), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::state) == 1 && inbox.count(Kind::status) == 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto st = inbox.of(Kind::state);
  ASSERT_EQ(st.size(), 1u);  // only the last state is retained
  EXPECT_TRUE(st[0].retained);
  EXPECT_EQ(st[0].data, R"({"mode":"return"})");
  EXPECT_EQ(inbox.of(Kind::status)[0].data, R"({"online":false})");
  EXPECT_EQ(inbox.count(Kind::transition), 0u);  // events are not retained
}

TEST(FleetBus, MessagesPublishedWhileTheBrokerIsDownArriveAfterItRestarts) {
  Broker broker;
  Inbox inbox;
  // A persistent session, saved by the broker (autosave every second) before it is killed.
  Subscriber sub(sub_options(broker, "station-test"), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  Publisher pub(pub_options(broker.port()));
  for (int i = 0; i < 5; ++i) pub.publish(Kind::transition, i, R"({"n":)" + std::to_string(i) + "}");
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::transition) == 5; }));
  ASSERT_TRUE(eventually([&] { return std::filesystem::exists(broker.db()); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // the session is in the broker's file
  broker.kill();
  ASSERT_TRUE(eventually([&] { return !pub.stats().connected; }));
  for (int i = 5; i < 25; ++i) {
    pub.publish(Kind::transition, i, R"({"n":)" + std::to_string(i) + "}");
    pub.publish(Kind::telemetry, i, R"({"n":)" + std::to_string(i) + "}");
  }
  EXPECT_GE(pub.stats().queued, 20u);
  broker.start();
  ASSERT_TRUE(eventually([&] { return inbox.count(Kind::transition) == 25; }, 15))
      << inbox.count(Kind::transition) << " transitions";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::set<double> times;
  for (const auto& m : inbox.of(Kind::transition)) times.insert(m.t_s);
  EXPECT_EQ(times.size(), 25u);  // each once
  const auto st = pub.stats();
  EXPECT_EQ(st.connects, 2u);
  ASSERT_EQ(st.first_seq.size(), 2u);
  EXPECT_GT(st.first_seq[1], st.first_seq[0]);
  EXPECT_EQ(st.refused, 0u);
}

TEST(FleetBus, ExactlyOnceKindsAreDeduplicatedOthersAreNot) {
  Broker broker;
  Inbox inbox;
  Subscriber sub(sub_options(broker), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  Message m;
  m.fleet = "f";
  m.vehicle = "v";
  m.session = "s";
  m.seq = 3;
  m.data = "{}";
  m.kind = Kind::transition;
  const std::string transition = encode(m);
  m.kind = Kind::state;
  const std::string state = encode(m);
  m.kind = Kind::transition;
  m.session = "s2";  // another run of the same vehicle: not a duplicate
  const std::string other = encode(m);
  m.kind = Kind::track;  // tracked positions too: the traffic reasoning must see each once
  m.seq = 4;
  m.data = R"({"t":1,"track_id":"1","lat":58,"lon":15})";
  const std::string track = encode(m);
  raw_publish(broker.port(),
              {{"kestrel/v1/f/v/transition", transition}, {"kestrel/v1/f/v/transition", transition},
               {"kestrel/v1/f/v/state", state}, {"kestrel/v1/f/v/state", state}, {"kestrel/v1/f/v/transition", other},
               {"kestrel/v1/f/v/track", track}, {"kestrel/v1/f/v/track", track}},
              2);
  ASSERT_TRUE(eventually([&] { return sub.stats().received == 7; }));
  EXPECT_EQ(inbox.count(Kind::transition), 2u);
  EXPECT_EQ(inbox.count(Kind::track), 1u);
  EXPECT_EQ(inbox.count(Kind::state), 2u);
  EXPECT_EQ(sub.stats().duplicates, 2u);
}

TEST(FleetBus, DedupStateStaysBoundedInSessions) {
  Broker broker;
  Inbox inbox;
  SubscriberOptions o = sub_options(broker);
  o.max_sessions = 2;
  Subscriber sub(o, inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  std::vector<std::pair<std::string, std::string>> msgs;
  for (const char* session : {"a", "b", "c", "a"}) {
    Message m;
    m.kind = Kind::event;
    m.fleet = "f";
    m.vehicle = "v";
    m.session = session;
    m.seq = 1;
    m.data = "{}";
    msgs.emplace_back("kestrel/v1/f/v/event", encode(m));
  }
  raw_publish(broker.port(), msgs, 1);
  ASSERT_TRUE(eventually([&] { return sub.stats().received == 4; }));
  // "c" made room by forgetting "a", so a's message counts as new again (and forgets "b").
  EXPECT_EQ(inbox.count(Kind::event), 4u);
  EXPECT_EQ(sub.stats().sessions_forgotten, 2u);
}

TEST(FleetBus, MalformedMessagesAreReportedAndTheSubscriberCarriesOn) {
  Broker broker;
  Inbox inbox;
  Subscriber sub(sub_options(broker), inbox.callbacks());
  ASSERT_TRUE(eventually([&] { return sub.stats().connected; }));
  Message m;
  m.kind = Kind::event;
  m.fleet = "f";
  m.vehicle = "v";
  m.session = "s";
  m.seq = 1;
  m.data = "{}";
  raw_publish(broker.port(),
              {{"kestrel/v1/f/v/event", "not json"},
               {"kestrel/v1/f/v/bogus", encode(m)},
               {"kestrel/v1/f/v/event", std::string(100, '{')},
               {"kestrel/v1/f/v/event", std::string("\0\x01\x02", 3)},
               {"kestrel/v1/f/v/event", encode(m)}},
              1);
  ASSERT_TRUE(eventually([&] { return sub.stats().received == 5; }));
  EXPECT_EQ(sub.stats().malformed, 4u);
  EXPECT_EQ(inbox.count(Kind::event), 1u);
  std::lock_guard lock(inbox.mu);
  ASSERT_EQ(inbox.errors.size(), 4u);
  EXPECT_NE(inbox.errors[0].find("kestrel/v1/f/v/event: expected a JSON payload"), std::string::npos) << inbox.errors[0];
  EXPECT_NE(inbox.errors[1].find("kestrel/v1/f/v/bogus: expected a topic"), std::string::npos) << inbox.errors[1];
}

/// A "broker" that accepts the TCP connection into its backlog and never answers: the publisher
/// connects, never gets a CONNACK, and publish() must still return at once and stay bounded.
TEST(FleetBus, PublishNeverWaitsForABrokerThatDoesNotAnswer) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(s, 16), 0);
  socklen_t n = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  for (std::uint16_t port : {ntohs(a.sin_port), test::free_port()}) {  // silent, then nobody there at all
    PublisherOptions o = pub_options(port);
    o.queue_capacity = 100;
    o.close_timeout_s = 0.2;
    Publisher pub(o);
    int accepted = 0;
    for (int i = 0; i < 20000; ++i)
      accepted += pub.publish(i % 2 ? Kind::telemetry : Kind::transition, i * 0.01, R"({"i":1})");
    const auto st = pub.stats();
    EXPECT_EQ(st.queued, 100u);
    EXPECT_FALSE(st.connected);
    EXPECT_EQ(st.published, static_cast<std::uint64_t>(accepted));
    EXPECT_EQ(st.dropped + st.refused + st.queued, 20000u);  // QoS 0 made room for QoS 1 first
    EXPECT_GT(st.refused, 0u);
    for (const Kind k : {Kind::state, Kind::event}) EXPECT_FALSE(pub.publish(k, 300, "{}"));  // full of QoS 1
    pub.close();
    EXPECT_FALSE(pub.publish(Kind::telemetry, 301, "{}"));
  }
  ::close(s);
}

}  // namespace
}  // namespace kestrel::fleet
