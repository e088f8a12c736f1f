// The station as a fleet-bus subscriber (apps/kestrel/station/bus.*): a real mosquitto on a free
// loopback port (tests/fleet/broker.hpp), vehicles as fleet::Publisher (or a raw MQTT client, for a
// last will and for malformed payloads), the station's /api/state and WebSocket feed over real
// sockets. Plus the picture's bounds without any network.
#include <gtest/gtest.h>

#include <mosquitto.h>

#include <nlohmann/json.hpp>

#include "broker.hpp"
#include "bus.hpp"
#include "kestrel/fleet/message.hpp"
#include "kestrel/fleet/publisher.hpp"
#include "station_fixture.hpp"

using namespace kestrel::station;
using namespace kestrel::station::test;
namespace fleet = kestrel::fleet;
using fleet::test::Broker;
using fleet::test::eventually;
using nlohmann::json;

namespace {

StationConfig bus_config(const Broker& b, const std::string& fleet_name = "+") {
  StationConfig c = test_config();
  c.mqtt = "127.0.0.1:" + std::to_string(b.port());
  c.fleet = fleet_name;
  return c;
}

json state(const Running& s) { return json::parse(request(s.port(), http::verb::get, "/api/state").body); }

/// The bus vehicle `id` ("fleet/vehicle") in /api/state, or null.
json vehicle(const json& st, const std::string& id) {
  for (const auto& u : st["uavs"])
    if (u.value("source", "") == "bus" && u["id"] == id) return u;
  return nullptr;
}

std::vector<json> bus_events(const json& st, const std::string& kind) {
  std::vector<json> out;
  for (const auto& e : st["events"])
    if (e.value("source", "") == "bus" && e["kind"] == kind) out.push_back(e);
  return out;
}

fleet::PublisherOptions vehicle_options(const Broker& b, const std::string& fleet_name, const std::string& name) {
  fleet::PublisherOptions o;
  o.broker = fleet::parse_broker("127.0.0.1:" + std::to_string(b.port()));
  o.fleet = fleet_name;
  o.vehicle = name;
  o.reconnect_max_s = 0.2;
  return o;
}

std::string telemetry(double lat, double lon, double alt, const std::string& mode) {
  return json{{"lat", lat}, {"lon", lon}, {"alt_m", alt}, {"vel_ned_mps", {3.0, 4.0, 0.0}}, {"yaw_deg", 90.0}, {"mode", mode},
              {"on_ground", false}}
      .dump();
}

const std::string kOvertake =
    R"({"type":"overtake","t_start":8.65,"t_end":9.15,"overtaker":{"car":"2","tracks":["2","3"]},)"
    R"("overtaken":{"car":"1","tracks":["1"]},"road":"main","lat":58.4108282,"lon":15.6259636})";

/// A raw MQTT client: publishes what it is given, unchecked (malformed payloads), and can vanish
/// without a DISCONNECT (its last will goes out, as for a crashed vehicle).
struct RawClient {
  explicit RawClient(std::uint16_t port, const std::string& will_topic = "", const std::string& will = "") {
    mosquitto_lib_init();
    m = mosquitto_new(nullptr, true, this);
    mosquitto_publish_callback_set(m, [](mosquitto*, void* self, int) { ++static_cast<RawClient*>(self)->acked; });
    if (!will_topic.empty()) mosquitto_will_set(m, will_topic.c_str(), static_cast<int>(will.size()), will.data(), 1, true);
    EXPECT_EQ(mosquitto_connect(m, "127.0.0.1", port, 5), MOSQ_ERR_SUCCESS);
    mosquitto_loop_start(m);
  }
  void publish(const std::string& topic, const std::string& payload, bool retain = false) {
    EXPECT_EQ(mosquitto_publish(m, nullptr, topic.c_str(), static_cast<int>(payload.size()), payload.data(), 1, retain),
              MOSQ_ERR_SUCCESS);
  }
  /// Closes the socket without DISCONNECT: the broker sends the last will.
  void vanish() {
    mosquitto_loop_stop(m, true);
    mosquitto_destroy(m);
    m = nullptr;
  }
  ~RawClient() {
    if (!m) return;
    mosquitto_disconnect(m);
    mosquitto_loop_stop(m, false);
    mosquitto_destroy(m);
  }
  mosquitto* m = nullptr;
  std::atomic<int> acked{0};  ///< QoS 1 publishes the broker acknowledged
};

/// Every message a viewer gets, read on a thread (the test polls it).
struct Feed {
  explicit Feed(Ws& w) : ws(w), reader([this] {
    for (;;) {
      beast::flat_buffer b;
      beast::error_code ec;
      ws.ws.read(b, ec);
      if (ec) return;
      std::lock_guard lock(mu);
      got.push_back(json::parse(beast::buffers_to_string(b.data())));
    }
  }) {}
  ~Feed() {
    beast::error_code ec;
    beast::get_lowest_layer(ws.ws).socket().shutdown(tcp::socket::shutdown_both, ec);  // ends the read
    reader.join();
  }
  std::vector<json> messages() {
    std::lock_guard lock(mu);
    return got;
  }
  Ws& ws;
  std::mutex mu;
  std::vector<json> got;
  std::thread reader;
};

std::string payload(const std::string& fleet_name, const std::string& veh, fleet::Kind kind, std::uint64_t seq,
                    const std::string& data) {
  fleet::Message m;
  m.kind = kind;
  m.fleet = fleet_name;
  m.vehicle = veh;
  m.session = "raw";
  m.seq = seq;
  m.t_s = 1;
  m.data = data;
  return fleet::encode(m);
}

std::string topic(const std::string& fleet_name, const std::string& veh, fleet::Kind kind) {
  return fleet::topic_string({fleet_name, veh, kind});
}

}  // namespace

TEST(StationBus, ShowsWhatEachVehicleOnTheBusDoesInTheStateAndTheFeed) {
  Broker broker;
  Running s(bus_config(broker));
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == true; })) << state(s)["fleet"];
  Ws viewer(s.port(), "/ws");
  EXPECT_EQ(viewer.next()["type"], "hello");
  const json snap = viewer.next();
  ASSERT_EQ(snap["type"], "snapshot");
  EXPECT_TRUE(snap["fleet"].is_object());

  Feed feed(viewer);
  // (A vehicle name cannot carry markup: fleet names are [A-Za-z0-9_.-]; event fields can, below.)
  fleet::Publisher uav(vehicle_options(broker, "sar", "uav-0"));
  fleet::Publisher traffic(vehicle_options(broker, "city", "traffic"));
  for (int i = 0; i < 20; ++i) uav.publish(fleet::Kind::telemetry, 0.1 * i, telemetry(58.40 + 1e-4 * i, 15.52, 10.0 + i, "transit"));
  uav.publish(fleet::Kind::state, 2, telemetry(58.4025, 15.52, 29, "transit"));
  uav.publish(fleet::Kind::transition, 2.1,
              R"({"event":"mode.done","exited":["transit"],"entered":["scan","<script>x</script>"],"configuration":["scan","<script>x</script>"]})");
  uav.publish(fleet::Kind::saliency, 3, R"({"event":"body_confirmed","t":3,"id":4,"class":"person","lat":58.401,"lon":15.5201,"certainty":0.93})");
  uav.publish(fleet::Kind::saliency, 3.5, R"({"event":"body_confirmed","t":3.5,"id":5,"class":"dummy","lat":58.4012,"lon":15.5203,"certainty":0.6})");
  uav.publish(fleet::Kind::saliency, 4, R"({"event":"body_withdrawn","t":4,"id":5,"class":"dummy","lat":58.4012,"lon":15.5203,"certainty":0.2})");
  traffic.publish(fleet::Kind::event, 9.15, kOvertake);
  traffic.publish(fleet::Kind::event, 12, R"({"type":"<img src=x onerror=alert(1)>","t":12,"car":{"car":"<script>","tracks":["7"]},"lat":58.41,"lon":15.62})");

  ASSERT_TRUE(eventually([&] { return bus_events(state(s), "traffic").size() == 2 && bus_events(state(s), "body_withdrawn").size() == 1; }))
      << state(s).dump(1);
  const json st = state(s);
  const json v = vehicle(st, "sar/uav-0");
  ASSERT_TRUE(v.is_object()) << st["uavs"];
  EXPECT_EQ(v["status"], "online");
  EXPECT_NEAR(v["lat"].get<double>(), 58.4025, 1e-9);
  EXPECT_DOUBLE_EQ(v["alt"].get<double>(), 29);
  EXPECT_DOUBLE_EQ(v["speed"].get<double>(), 5);
  EXPECT_EQ(v["mode"], "transit");
  EXPECT_EQ(v["configuration"], json::array({"scan", "<script>x</script>"}));
  EXPECT_EQ(v["event"], "mode.done");
  EXPECT_EQ(v["bodies"], 1) << "one confirmed, one confirmed and withdrawn";
  EXPECT_EQ(vehicle(st, "city/traffic")["traffic_events"], 2);
  EXPECT_TRUE(vehicle(st, "city/traffic")["lat"].is_null()) << "the traffic reasoning has no position";

  const auto tr = bus_events(st, "traffic");
  EXPECT_EQ(tr[0]["traffic_type"], "overtake");
  EXPECT_EQ(tr[0]["uav"], "city/traffic");
  EXPECT_DOUBLE_EQ(tr[0]["t"].get<double>(), 9.15);
  EXPECT_DOUBLE_EQ(tr[0]["t_start"].get<double>(), 8.65);
  EXPECT_NEAR(tr[0]["lat"].get<double>(), 58.4108282, 1e-9);
  EXPECT_NEAR(tr[0]["lon"].get<double>(), 15.6259636, 1e-9);
  EXPECT_EQ(tr[0]["involved"], json::array({"overtaken: car 1 (track 1)", "overtaker: car 2 (tracks 2, 3)", "road: main"}));
  EXPECT_EQ(tr[1]["traffic_type"], "<img src=x onerror=alert(1)>") << "free text is kept as text (the page shows it with textContent)";
  EXPECT_EQ(tr[1]["involved"], json::array({"car: car <script> (track 7)"}));

  int confirmed = 0;
  for (const auto& b : st["bodies"]) confirmed += b["kind"] == "body_confirmed" && b["uav"] == "sar/uav-0";
  EXPECT_EQ(confirmed, 1);

  // The feed: the vehicles as "fleet" messages with their trails, every event once.
  std::map<std::string, int> kinds;
  std::size_t trail_points = 0;
  json last_fleet;
  auto tally = [&] {
    kinds.clear();
    trail_points = 0;
    for (const auto& m : feed.messages()) {
      if (m["type"] == "fleet") {
        last_fleet = m;
        for (const auto& e : m["vehicles"])
          if (e["id"] == "sar/uav-0") trail_points += e["trail"].size();
      }
      if (m["type"] == "event" && m.value("source", "") == "bus") ++kinds[m["kind"].get<std::string>()];
    }
    json u;
    if (last_fleet.is_object())
      for (const auto& e : last_fleet["vehicles"])
        if (e["id"] == "sar/uav-0") u = e;
    return kinds["traffic"] == 2 && kinds["body_withdrawn"] == 1 && u.is_object() && u["lat"] == 58.4025 && u["bodies"] == 1;
  };
  ASSERT_TRUE(eventually(tally)) << last_fleet.dump(1);
  // Fleet messages coalesce in a viewer's outbox like telemetry (a gap in a trail, never a stale
  // position): what arrived of the trail is at most the whole of it.
  EXPECT_GE(trail_points, 1u);
  EXPECT_LE(trail_points, 21u);
  EXPECT_EQ(kinds["body_confirmed"], 2);
  EXPECT_GE(kinds["bus_status"], 2) << "both vehicles came online";
  EXPECT_EQ(last_fleet["vehicles"].size(), 2u);
  EXPECT_TRUE(last_fleet["wall_ms"].is_number());

  // A clean close says offline.
  traffic.close();
  ASSERT_TRUE(eventually([&] { return vehicle(state(s), "city/traffic")["status"] == "offline"; }));
  // A snapshot (a viewer that comes now) has every vehicle with its trail.
  Ws late(s.port(), "/ws");
  late.next();
  const json snap2 = late.next();
  const json v2 = vehicle(snap2, "sar/uav-0");
  ASSERT_TRUE(v2.is_object());
  EXPECT_EQ(v2["trail"].size(), 21u) << "20 telemetry samples 11 m apart and the state";
}

TEST(StationBus, AStationThatConnectsLateShowsTheRetainedStateAndALostVehicle) {
  Broker broker;
  {
    fleet::Publisher uav(vehicle_options(broker, "sar", "uav-1"));
    uav.publish(fleet::Kind::state, 5, telemetry(58.4003, 15.5211, 20, "scan"));
    ASSERT_TRUE(eventually([&] { return uav.stats().sent >= 2; }));  // online, state
  }
  // A vehicle that vanishes without a word: the broker sends its last will.
  RawClient crash(broker.port(), topic("sar", "uav-2", fleet::Kind::status),
                  payload("sar", "uav-2", fleet::Kind::status, 1, R"({"online":false,"will":true})"));
  crash.publish(topic("sar", "uav-2", fleet::Kind::status), payload("sar", "uav-2", fleet::Kind::status, 1, R"({"online":true})"), true);
  crash.publish(topic("sar", "uav-2", fleet::Kind::state), payload("sar", "uav-2", fleet::Kind::state, 2, telemetry(58.401, 15.522, 15, "land")), true);
  ASSERT_TRUE(eventually([&] { return crash.acked == 2; }));
  crash.vanish();

  Running s(bus_config(broker, "sar"));
  ASSERT_TRUE(eventually([&] {
    const json st = state(s);
    return vehicle(st, "sar/uav-1").is_object() && vehicle(st, "sar/uav-2").is_object() && vehicle(st, "sar/uav-2")["status"] == "lost";
  })) << state(s).dump(1);
  const json st = state(s);
  const json v1 = vehicle(st, "sar/uav-1");
  EXPECT_EQ(v1["status"], "offline");
  EXPECT_EQ(v1["mode"], "scan");
  EXPECT_NEAR(v1["lat"].get<double>(), 58.4003, 1e-9);
  EXPECT_NEAR(vehicle(st, "sar/uav-2")["lat"].get<double>(), 58.401, 1e-9);
  bool lost_event = false;
  for (const auto& e : bus_events(st, "bus_status")) lost_event |= e["uav"] == "sar/uav-2" && e["status"] == "lost" && e["retained"] == true;
  EXPECT_TRUE(lost_event);
}

TEST(StationBus, ReconnectsAfterTheBrokerRestartsAndShowsWhatComesAfter) {
  Broker broker;
  Running s(bus_config(broker));
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == true; }));
  fleet::Publisher traffic(vehicle_options(broker, "city", "traffic"));
  traffic.publish(fleet::Kind::event, 1, kOvertake);
  ASSERT_TRUE(eventually([&] { return bus_events(state(s), "traffic").size() == 1; }));

  broker.kill();
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == false; }));
  EXPECT_EQ(bus_events(state(s), "traffic").size(), 1u) << "what was shown stays";
  broker.start();
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == true && traffic.stats().connected; }, 15));
  traffic.publish(fleet::Kind::event, 20, R"({"type":"turn","t_start":19,"t_end":20,"car":{"car":"9","tracks":["9"]},"crossing":"x1","direction":"left","lat":58.41,"lon":15.62})");
  ASSERT_TRUE(eventually([&] { return bus_events(state(s), "traffic").size() == 2; })) << state(s).dump(1);
  const auto ev = bus_events(state(s), "traffic");
  EXPECT_EQ(ev[1]["traffic_type"], "turn");
  EXPECT_GE(state(s)["fleet"]["connects"].get<int>(), 2);
}

TEST(StationBus, WithAClientIdWhatIsPublishedWhileTheStationIsAwayIsShownWhenItIsBack) {
  Broker broker;
  StationConfig c = bus_config(broker);
  c.mqtt_client_id = "station-under-test";
  fleet::Publisher traffic(vehicle_options(broker, "city", "traffic"));
  {
    Running s(c);
    ASSERT_TRUE(eventually([&] { return vehicle(state(s), "city/traffic").is_object(); }));
  }  // the station goes away; the broker keeps its session
  traffic.publish(fleet::Kind::event, 3, kOvertake);
  ASSERT_TRUE(eventually([&] { return traffic.stats().sent >= 2; }));  // online, the event
  Running again(c);
  ASSERT_TRUE(eventually([&] { return bus_events(state(again), "traffic").size() == 1; })) << state(again).dump(1);
  EXPECT_EQ(bus_events(state(again), "traffic")[0]["traffic_type"], "overtake");
  // Without one, a station sees only what comes while it is there (and the retained state).
  Running fresh(bus_config(broker));
  ASSERT_TRUE(eventually([&] { return vehicle(state(fresh), "city/traffic").is_object(); }));
  EXPECT_TRUE(bus_events(state(fresh), "traffic").empty());
}

TEST(StationBus, MalformedPayloadsAreCountedNotShownAndTheStationCarriesOn) {
  Broker broker;
  Running s(bus_config(broker));
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == true; }));
  RawClient raw(broker.port());
  using K = fleet::Kind;
  raw.publish(topic("f", "bad0", K::telemetry), "not json at all");                                  // the decoder's
  raw.publish(topic("f", "bad1", K::event), payload("f", "other", K::event, 1, R"({"type":"x"})"));  // topic and payload disagree
  raw.publish(topic("f", "bad2", K::telemetry), payload("f", "bad2", K::telemetry, 1, R"({"lat":"north","lon":15})"));  // the station's
  raw.publish(topic("f", "bad3", K::telemetry), payload("f", "bad3", K::telemetry, 1, R"({"lat":123,"lon":15})"));
  raw.publish(topic("f", "bad4", K::transition), payload("f", "bad4", K::transition, 1, R"({"configuration":"scan"})"));
  raw.publish(topic("f", "bad5", K::saliency), payload("f", "bad5", K::saliency, 1, R"({"event":"body_confirmed","lat":58,"lon":15})"));
  raw.publish(topic("f", "bad6", K::event), payload("f", "bad6", K::event, 1, R"({"lat":58,"lon":15})"));
  raw.publish(topic("f", "bad7", K::status), payload("f", "bad7", K::status, 1, R"({"online":"yes"})"));
  raw.publish(topic("f", "bad8", K::telemetry), payload("f", "bad8", K::telemetry, 1, R"({"lat":58,"lon":15,"vel_ned_mps":[1]})"));
  raw.publish("kestrel/v1/f/bad9", "{}");  // not even delivered: not under the subscription kestrel/v1/+/+/+
  raw.publish(topic("f", "good", K::telemetry), payload("f", "good", K::telemetry, 1, telemetry(58.4, 15.52, 3, "takeoff")));
  ASSERT_TRUE(eventually([&] { return vehicle(state(s), "f/good").is_object() && state(s)["fleet"]["malformed"] == 9; }))
      << state(s)["fleet"];
  const json st = state(s);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(vehicle(st, "f/bad" + std::to_string(i)).is_null()) << i;
  EXPECT_TRUE(vehicle(st, "f/other").is_null());
  EXPECT_TRUE(bus_events(st, "traffic").empty());
  EXPECT_FALSE(st["fleet"]["last_malformed"].get<std::string>().empty());
  EXPECT_EQ(request(s.port(), http::verb::get, "/").status, 200) << "the station still serves";
}

TEST(StationBus, AViewerThatNeverReadsDoesNotHoldTheSubscriber) {
  Broker broker;
  Running s(bus_config(broker));
  ASSERT_TRUE(eventually([&] { return state(s)["fleet"]["connected"] == true; }));
  Ws slow(s.port(), "/ws", 4096);  // reads nothing until the end
  fleet::Publisher traffic(vehicle_options(broker, "city", "traffic"));
  const int n = 3000;
  for (int i = 0; i < n; ++i)
    traffic.publish(fleet::Kind::event, i, json{{"type", "enter_crossing"}, {"t", i}, {"car", {{"car", std::to_string(i)}, {"tracks", {"1"}}}},
                                                {"crossing", "x"}, {"lat", 58.41}, {"lon", 15.62}}.dump());
  // Every event reaches the station's state while the viewer's socket is full: the subscriber is not held.
  ASSERT_TRUE(eventually([&] {
    const json f = state(s)["fleet"];
    return f["delivered"].get<int>() >= n + 1;  // and the status
  }, 30)) << state(s)["fleet"];
  const json st = state(s);
  EXPECT_EQ(bus_events(st, "traffic").size(), kMaxBusEvents) << "the newest kMaxBusEvents (the online status went first)";
  EXPECT_EQ(st["fleet"]["events_dropped"].get<std::size_t>(), n + 1 - kMaxBusEvents);
  EXPECT_EQ(bus_events(st, "traffic").back()["involved"][0], "car: car " + std::to_string(n - 1) + " (track 1)");
  // The viewer, reading at last, gets every event in order (events are never coalesced).
  int next = 0;
  while (next < n) {
    const json m = slow.next();
    if (m["type"] != "event" || m["kind"] != "traffic") continue;
    ASSERT_EQ(m["t"].get<int>(), next) << "in order, none lost";
    ++next;
  }
}

// No network: the picture stays within its caps whatever the bus sends.
TEST(StationBus, ThePictureIsBounded) {
  BusPicture p;
  fleet::Message m;
  m.fleet = "f";
  m.session = "s";
  m.kind = fleet::Kind::telemetry;
  for (int i = 0; i < 300; ++i) {
    m.vehicle = "v" + std::to_string(i);
    m.data = telemetry(58.4, 15.52, 1, "x");
    p.apply(m, i);
  }
  EXPECT_EQ(p.vehicles(false).size(), kMaxBusVehicles);
  EXPECT_EQ(p.counters()["vehicles_forgotten"], 300 - kMaxBusVehicles);
  EXPECT_EQ(p.vehicles(false)[0]["id"], "f/v100") << "the ones heard from longest ago went (sorted by name: v100 first)";

  // 20 km of flight in 2 m steps: the trail keeps its ends, within kMaxBusTrail points.
  m.vehicle = "v299";
  for (int i = 0; i < 10000; ++i) {
    m.data = telemetry(58.4 + i * 2.0 / 111320.0, 15.52, 1, "x");
    p.apply(m, 1000 + i);
  }
  json trail;
  for (const auto& v : p.vehicles(true))
    if (v["id"] == "f/v299") trail = v["trail"];
  EXPECT_LE(trail.size(), kMaxBusTrail);
  EXPECT_GT(trail.size(), kMaxBusTrail / 4);
  EXPECT_NEAR(trail[0][0].get<double>(), 58.4, 1e-9);
  EXPECT_NEAR(trail.back()[0].get<double>(), 58.4 + 9999 * 2.0 / 111320.0, 64 / 111320.0) << "within the thinned spacing";
  auto fresh = [&] {
    const json f = p.take_feed(0);
    for (const auto& v : f["vehicles"])
      if (v["id"] == "f/v299") return v["trail"].size();
    return std::size_t{99999};
  };
  EXPECT_LE(fresh(), kMaxBusTrail);
  EXPECT_EQ(fresh(), 0u) << "a feed message carries only what is new";

  // Events: the newest kMaxBusEvents; free text clipped at a UTF-8 boundary.
  m.kind = fleet::Kind::event;
  const std::string long_type = "å" + std::string(300, 'x');
  for (int i = 0; i < 1500; ++i) {
    m.data = json{{"type", i == 1499 ? long_type : "t"}, {"t", i}, {"road", std::string(300, 'y')}}.dump();
    p.apply(m, 1e6 + i);
  }
  EXPECT_EQ(p.events().size(), kMaxBusEvents);
  EXPECT_EQ(p.counters()["events_dropped"], 1500 - kMaxBusEvents);
  const std::string t = p.events().back()["traffic_type"];
  EXPECT_LE(t.size(), kMaxBusText + 3);
  EXPECT_EQ(t.substr(0, 2), "å");
  EXPECT_NO_THROW(p.vehicles(true).dump());  // strict: throws on a UTF-8 sequence cut in half
  EXPECT_NO_THROW(json(p.events()).dump());
  EXPECT_EQ(clip("aå", 2), "a\xE2\x80\xA6") << "not half of the å";
  EXPECT_EQ(clip("abc", 3), "abc");

  // Seven kinds of parameters, more than kMaxBusInvolved: the list ends with an ellipsis.
  json many = {{"type", "x"}};
  for (int i = 0; i < 12; ++i) many["p" + std::to_string(i)] = i;
  m.data = many.dump();
  p.apply(m, 2e6);
  EXPECT_EQ(p.events().back()["involved"].size(), kMaxBusInvolved + 1);
}
