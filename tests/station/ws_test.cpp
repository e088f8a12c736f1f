// The live feed at /ws over real sockets: a viewer without the token watches (hello, snapshot, pong)
// but a command from it closes the socket with "policy violation"; the viewer's outbox coalesces
// telemetry and keeps events. (Flights: flight_test.cpp.)
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "station_fixture.hpp"

using namespace kestrel::station;
using namespace kestrel::station::test;
using nlohmann::json;

namespace {



}  // namespace

TEST(StationWs, WithoutTheTokenAViewerWatchesButACommandClosesIt) {
  Running s;
  Ws v(s.port(), "/ws");
  const auto hello = v.next();
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_FALSE(hello["can_command"].get<bool>());
  const auto snap = v.next();
  EXPECT_EQ(snap["type"], "snapshot");
  EXPECT_TRUE(snap["uavs"].is_array());
  v.send({{"type", "ping"}});
  EXPECT_EQ(v.next()["type"], "pong");
  v.send({{"type", "fly"}, {"token", "wrong"}});
  beast::flat_buffer b;
  beast::error_code ec;
  v.ws.read(b, ec);
  EXPECT_EQ(ec, websocket::error::closed) << ec.message();
  EXPECT_EQ(v.ws.reason().code, websocket::close_code::policy_error);
  EXPECT_EQ(s.station.runs(), 0) << "nothing flew";
}

TEST(StationOutbox, TelemetryCoalescesEventsStay) {
  Outbox o(3, 10);
  auto t = [](int i) { return std::make_shared<const std::string>("t" + std::to_string(i)); };
  EXPECT_TRUE(o.push(t(0), true));
  EXPECT_TRUE(o.push(std::make_shared<const std::string>("e"), false));
  for (int i = 1; i < 8; ++i) EXPECT_TRUE(o.push(t(i), true));
  EXPECT_EQ(o.size(), 4u);
  EXPECT_EQ(o.dropped(), 5u);
  EXPECT_EQ(*o.pop(), "e");
  EXPECT_EQ(*o.pop(), "t5");
  EXPECT_EQ(*o.pop(), "t6");
  EXPECT_EQ(*o.pop(), "t7");
  EXPECT_EQ(o.pop(), nullptr);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(o.push(std::make_shared<const std::string>("e"), false));
  EXPECT_FALSE(o.push(std::make_shared<const std::string>("e"), false)) << "too slow to keep";
}
