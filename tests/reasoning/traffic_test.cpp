// Scenario tests of the traffic pipeline on synthetic matched positions: virtual time steps forward,
// outcomes are the recognised chronicle events.
#include "kestrel/reasoning/traffic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kestrel/reasoning/event_json.hpp"

using namespace kestrel::reasoning;

namespace {
struct Scene {
  SymbolTable sym;
  RoadContext ctx;
  ChronicleSet set;
  std::unique_ptr<TrafficPipeline> pipe;
  std::vector<Event> out;
  std::mt19937 rng{7};

  Scene() {
    Symbol r1 = sym.intern("r1"), r2 = sym.intern("r2");
    ctx.roads[r1] = RoadFacts{1, 1, 25, 2000};
    ctx.roads[r2] = RoadFacts{1, 1, 14, 500};
    ctx.crossings.push_back({sym.intern("X"), 1000, 0, 8});
    ctx.turns[RoadContext::turn_key(r1, TravelDirection::kForward, r2, TravelDirection::kForward)] = sym.intern("left");
    parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), sym, set);
    finalize_chronicles(set, traffic_vocabulary());
    pipe = std::make_unique<TrafficPipeline>(ctx, sym, set);
  }
  RoadPosition at(double t, const std::string& track, const std::string& road, double s, double noise = 0) {
    std::normal_distribution<double> n(0, noise);
    RoadPosition p;
    p.t_s = t;
    p.track = sym.intern(track);
    p.road = sym.intern(road);
    p.direction = TravelDirection::kForward;
    p.s_m = s + (noise > 0 ? n(rng) : 0);
    p.offset_m = 1.6;
    p.lane = 0;
    p.p = 1;
    return p;
  }
  std::vector<const Event*> named(const std::string& name) const {
    std::vector<const Event*> r;
    for (const auto& e : out)
      if (sym.text(e.name) == name) r.push_back(&e);
    return r;
  }
};
}  // namespace

TEST(TrafficPipeline, OvertakeOnNoisyPositions) {
  Scene sc;
  // Truck at 20 m/s starting 60 m ahead, car at 28 m/s: the car passes it at t = 7.5 s.
  for (int i = 0; i < 400; ++i) {
    double t = i * 0.05;
    sc.pipe->push(sc.at(t, "truck", "r1", 60 + 20 * t, 1.5), sc.out);
    sc.pipe->push(sc.at(t + 0.01, "car", "r1", 28 * t, 1.5), sc.out);
  }
  sc.pipe->finish(sc.out);
  auto ov = sc.named("overtake");
  ASSERT_EQ(ov.size(), 1u);
  EXPECT_EQ(sc.sym.text(ov[0]->args[0]), "car");
  EXPECT_EQ(sc.sym.text(ov[0]->args[1]), "truck");
  EXPECT_NEAR(ov[0]->t_start, 7.5 - 3.0 / 8, 0.6);  // last behind: 3 m before
  EXPECT_NEAR(ov[0]->t_end, 7.5 + 3.0 / 8, 0.6);
  EventWriter w(sc.set, sc.sym, [&](Symbol c) -> const std::vector<Symbol>& { return sc.pipe->tracks_of(c); });
  std::string json = w.to_json(*ov[0], false);
  EXPECT_NE(json.find("\"overtaker\":{\"car\":\"car\",\"tracks\":[\"car\"]}"), std::string::npos) << json;
  EXPECT_NE(json.find("\"road\":\"r1\""), std::string::npos);
}

TEST(TrafficPipeline, TrackLossKeepsTheCarIdentity) {
  Scene sc;
  for (int i = 0; i < 300; ++i) {
    double t = i * 0.05;
    if (t > 5 && t < 6.5) continue;  // tracker lost the car for 1.5 s ...
    std::string track = t < 6 ? "17" : "42";  // ... and restarted it under a new id
    sc.pipe->push(sc.at(t, track, "r1", 100 + 15 * t, 1.0), sc.out);
  }
  sc.pipe->finish(sc.out);
  const auto& tracks = sc.pipe->tracks_of(sc.sym.intern("17"));
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(sc.sym.text(tracks[1]), "42");
  EXPECT_EQ(sc.pipe->stats().cars, 1u);
  EXPECT_EQ(sc.pipe->stats().relinks, 1u);
}

TEST(TrafficPipeline, TurnAtACrossing) {
  Scene sc;
  const Symbol x = sc.sym.intern("X");
  for (int i = 0; i < 200; ++i) {
    double t = i * 0.05;
    RoadPosition p = t < 5 ? sc.at(t, "9", "r1", 900 + 20 * t) : sc.at(t, "9", "r2", 20 * (t - 5));
    if (t >= 4.6 && t < 5.4) p.crossing = x;
    sc.pipe->push(p, sc.out);
  }
  sc.pipe->finish(sc.out);
  auto turns = sc.named("turn");
  ASSERT_EQ(turns.size(), 1u);
  EXPECT_EQ(sc.sym.text(turns[0]->args[2]), "left");
  EXPECT_NEAR(turns[0]->t_start, 4.6, 0.3);
  EXPECT_NEAR(turns[0]->t_end, 5.4, 0.3);
  EXPECT_EQ(sc.named("enter_crossing").size(), 1u);
  EXPECT_EQ(sc.named("leave_crossing").size(), 1u);
}

TEST(TrafficPipeline, OutOfOrderInputWithinTheBoundIsReordered) {
  Scene sc;
  std::vector<RoadPosition> ps;
  for (int i = 0; i < 100; ++i) ps.push_back(sc.at(i * 0.1, "5", "r1", 10 + 10 * i * 0.1));
  std::swap(ps[40], ps[45]);  // 0.5 s out of order: inside the 2 s bound
  ps.push_back(sc.at(1.0, "6", "r1", 500));  // 8.9 s late: beyond it
  for (const auto& p : ps) sc.pipe->push(p, sc.out);
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.pipe->stats().late, 1u);
}
