// Whole flights through the station (unit;scenario: a lockstep search-and-rescue mission each): over
// HTTP to the end with the state to show for it, live over the WebSocket feed with the token (plan,
// telemetry stamped with the producing step's wall time and in order, bodies with certainty, the end,
// the same events for a second viewer), and with a viewer that never reads, which the flight does not wait for.
#include <gtest/gtest.h>

#include <set>

#include <nlohmann/json.hpp>

#include "station_fixture.hpp"

using namespace kestrel::station;
using namespace kestrel::station::test;
using nlohmann::json;

TEST(StationFlight, AFlightRunsToTheEndAndTheStateSaysWhatHappened) {
  Running s;
  const auto ok = request(s.port(), http::verb::post, "/api/mission", "{}", "s3cret-token");
  ASSERT_EQ(ok.status, 202) << ok.body;
  s.station.wait();
  const auto j = json::parse(request(s.port(), http::verb::get, "/api/state").body);
  ASSERT_EQ(j["uavs"].size(), 2u);
  for (const auto& u : j["uavs"]) {
    EXPECT_TRUE(u["on_ground"].get<bool>());
    EXPECT_NEAR(u["lat"].get<double>(), 58.3996, 0.002);
  }
  EXPECT_GE(j["bodies"].size(), 10u);
  EXPECT_GT(j["coverage"].get<double>(), 0.95);
  EXPECT_EQ(j["events"].back()["kind"], "run_finished");
  EXPECT_TRUE(j["result"]["all_landed"].get<bool>()) << j["result"].dump();
  EXPECT_EQ(j["result"]["bodies_found"], 11);
  // The token also comes as X-Kestrel-Token; a second run starts once the first landed.
  asio::io_context ioc;
  beast::tcp_stream st(ioc);
  st.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), s.port()));
  http::request<http::string_body> req{http::verb::post, "/api/mission", 11};
  req.set(http::field::host, "x");
  req.set("X-Kestrel-Token", "s3cret-token");
  req.prepare_payload();
  http::write(st, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(st, b, res);
  EXPECT_EQ(res.result_int(), 202u);
  s.station.wait();
  EXPECT_EQ(s.station.runs(), 2);
}

TEST(StationFlight, WithTheTokenAViewerFliesAndSeesTheFlightLive) {
  Running s;
  Ws watcher(s.port(), "/ws");  // a second viewer, no token: sees the same flight
  Ws v(s.port(), "/ws?token=s3cret-token");
  EXPECT_TRUE(v.next()["can_command"].get<bool>());
  EXPECT_EQ(v.next()["type"], "snapshot");
  EXPECT_EQ(watcher.next()["type"], "hello");
  EXPECT_EQ(watcher.next()["type"], "snapshot");
  v.send({{"type", "fly"}});
  int telemetry = 0, bodies = 0;
  long last_seq = 0;
  double last_t = -1;
  bool ack = false, plan = false, finished = false, footprints = false;
  std::set<std::string> modes;
  while (!finished) {
    const auto m = v.next();
    const auto type = m["type"].get<std::string>();
    if (type == "ack") ack = m["ok"].get<bool>();
    if (type == "plan") plan = m["plan"]["uavs"].size() == 2;
    if (type == "telemetry") {
      ++telemetry;
      EXPECT_GT(m["seq"].get<long>(), last_seq);
      EXPECT_GE(m["t"].get<double>(), last_t);
      last_seq = m["seq"], last_t = m["t"];
      EXPECT_GT(m["wall_ms"].get<double>(), 1.7e12) << "Unix ms of the producing step";
      ASSERT_EQ(m["uavs"].size(), 2u);
      for (const auto& u : m["uavs"]) {
        modes.insert(u["mode"].get<std::string>());
        footprints = footprints || u["footprint"].size() == 4;
        EXPECT_TRUE(u.contains("battery"));
      }
    }
    if (type == "event" && m["kind"] == "body_confirmed") {
      ++bodies;
      EXPECT_GT(m["certainty"].get<double>(), 0.5);
      EXPECT_TRUE(m.contains("lat") && m.contains("uav"));
    }
    if (type == "event" && m["kind"] == "run_finished") finished = true;
  }
  EXPECT_TRUE(ack);
  EXPECT_TRUE(plan);
  EXPECT_TRUE(footprints);
  EXPECT_GT(telemetry, 100);
  EXPECT_GE(bodies, 11);
  for (const char* m : {"takeoff", "scan", "land"}) EXPECT_TRUE(modes.count(m)) << m;
  // The watcher saw the same events (telemetry may be coalesced; events never are).
  int wbodies = 0;
  for (bool end = false; !end;) {
    const auto m = watcher.next();
    wbodies += m["type"] == "event" && m["kind"] == "body_confirmed";
    end = m["type"] == "event" && m["kind"] == "run_finished";
  }
  EXPECT_EQ(wbodies, bodies);
  EXPECT_EQ(s.station.viewers(), 2u);
}

TEST(StationFlight, AViewerThatNeverReadsDoesNotHoldTheFlight) {
  Running s;
  Ws slow(s.port(), "/ws", 2048);  // tiny receive buffer, and it does not read while the mission flies
  while (s.station.viewers() < 1) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(request(s.port(), http::verb::post, "/api/mission", "{}", "s3cret-token").status, 202);
  s.station.wait();  // the flight ends without the slow viewer reading a byte
  const auto published = s.station.published();
  int telemetry = 0, events = 0;
  for (bool end = false; !end;) {
    const auto m = slow.next();
    telemetry += m["type"] == "telemetry";
    events += m["type"] == "event";
    end = m["type"] == "event" && m["kind"] == "run_finished";
  }
  EXPECT_LT(telemetry, static_cast<int>(published) / 2) << "old telemetry dropped for the slow viewer";
  const auto state = json::parse(request(s.port(), http::verb::get, "/api/state").body);
  EXPECT_EQ(events, static_cast<int>(state["events"].size())) << "but every event delivered";
}

