// Scenario tests of the traffic pipeline (kestrel/traffic/pipeline.hpp) on synthetic matched positions:
// outcomes are the recognised chronicle events.
#include "kestrel/traffic/pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "kestrel/traffic/event_json.hpp"

using namespace kestrel::reasoning;
using namespace kestrel::traffic;

namespace {
std::vector<const Event*> named_events(const std::vector<Event>& out, const SymbolTable& sym, const std::string& name) {
  std::vector<const Event*> r;
  for (const auto& e : out)
    if (sym.text(e.name) == name) r.push_back(&e);
  return r;
}

/// What the pipeline scenes share: symbols, road facts, the standard chronicles, the output.
struct PipelineScene {
  explicit PipelineScene(unsigned seed) : rng(seed) {}
  SymbolTable sym;
  RoadContext ctx;
  ChronicleSet set;
  std::unique_ptr<TrafficPipeline> pipe;
  std::vector<Event> out;
  std::mt19937 rng;
  /// Loads the standard chronicles and builds the pipeline over `ctx` (call once ctx is filled).
  void start() {
    parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), sym, set);
    finalize_chronicles(set, traffic_vocabulary());
    pipe = std::make_unique<TrafficPipeline>(ctx, sym, set);
  }
  /// A matched position travelling forward in the rightmost lane, certain.
  RoadPosition position(double t, const std::string& track, Symbol road, double s_m) {
    RoadPosition p;
    p.t_s = t;
    p.track = sym.intern(track);
    p.road = road;
    p.direction = TravelDirection::kForward;
    p.s_m = s_m;
    p.offset_m = 1.6;
    p.lane = 0;
    p.p = 1;
    return p;
  }
  std::vector<const Event*> named(const std::string& name) const { return named_events(out, sym, name); }
  /// The direction of the one turn recognised ("none" / "several" when there is not exactly one).
  std::string single_turn() const {
    auto turns = named("turn");
    return turns.size() == 1 ? sym.text(turns[0]->args[2]) : (turns.empty() ? "none" : "several");
  }
};

struct Scene : PipelineScene {

  Scene() : PipelineScene(7) {
    Symbol r1 = sym.intern("r1"), r2 = sym.intern("r2");
    ctx.roads[r1] = RoadFacts{1, 1, 25, 2000};
    ctx.roads[r2] = RoadFacts{1, 1, 14, 500};
    ctx.crossings.push_back({sym.intern("X"), 1000, 0, 8, {}, {}});
    ctx.turns[RoadContext::turn_key(r1, TravelDirection::kForward, r2, TravelDirection::kForward)] = sym.intern("left");
    start();
  }
  RoadPosition at(double t, const std::string& track, const std::string& road, double s, double noise = 0) {
    std::normal_distribution<double> n(0, noise);
    return position(t, track, sym.intern(road), s + (noise > 0 ? n(rng) : 0));
  }
  /// "car" at car_v m/s from s = 0 and "truck" at truck_v from truck_s0 on r1 for `duration` s at 20 Hz
  /// (the car's samples 0.01 s after the truck's), positions with `noise`; the overtakes recognised.
  std::vector<const Event*> pass(double duration, double truck_s0, double truck_v, double car_v, double noise) {
    for (int i = 0; i < static_cast<int>(duration * 20); ++i) {
      const double t = i * 0.05;
      pipe->push(at(t, "truck", "r1", truck_s0 + truck_v * t, noise), out);
      pipe->push(at(t + 0.01, "car", "r1", car_v * (t + 0.01), noise), out);
    }
    pipe->finish(out);
    return named("overtake");
  }
};
}  // namespace

TEST(TrafficPipeline, OvertakeOnNoisyPositions) {
  Scene sc;
  // Truck at 20 m/s starting 60 m ahead, car at 28 m/s: the car passes it at t = 7.5 s.
  auto ov = sc.pass(20, 60, 20, 28, 1.5);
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

// A slow pass (0.5 m/s relative, as a lane-change overtake on a 2+2 road): the relation is decided only
// 0.5 m beyond its border (hysteresis), 1 s after the border at this speed; the overtake reports the
// estimated border crossings (last behind at -3 m, first in front at +3 m), not the decisions.
TEST(TrafficPipeline, SlowPassIsTimedAtTheBorderCrossings) {
  Scene sc;
  // Truck at 20 m/s 10 m ahead, car at 20.5 m/s: d = -10 + 0.5 t; -3 m at t = 14 s, +3 m at t = 26 s.
  auto ov = sc.pass(40, 10, 20, 20.5, 0);
  ASSERT_EQ(ov.size(), 1u);
  EXPECT_EQ(sc.sym.text(ov[0]->args[0]), "car");
  EXPECT_NEAR(ov[0]->t_start, 14.0, 0.2);
  EXPECT_NEAR(ov[0]->t_end, 26.0, 0.2);
}

// Speeding on noisy positions (2.5 m spread at 20 Hz): 1 m/s above the threshold (limit 25 + 2 m/s) for
// 30 s is one episode, starting when the true speed passes the threshold; the filtered speed alone dips
// below the end threshold (limit + 1) now and then and cut it into several.
TEST(TrafficPipeline, SpeedingOnNoisyPositionsIsOneEpisode) {
  int episodes = 0, on_time = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    Scene sc;
    sc.rng.seed(seed);
    double s = 0;
    for (int i = 0; i < 900; ++i) {
      const double t = i * 0.05;
      const double v = t < 5 ? 24 : std::min(28.0, 24 + (t - 5));  // 27 m/s (the threshold) at t = 8 s
      s += v * 0.05;
      sc.pipe->push(sc.at(t, "7", "r1", s, 2.5), sc.out);
    }
    sc.pipe->finish(sc.out);
    auto sp = sc.named("speeding");
    episodes += static_cast<int>(sp.size());
    if (sp.size() == 1 && std::fabs(sp[0]->t_start - 8.0) <= 1.5) ++on_time;
  }
  EXPECT_LE(episodes, 11);  // one per run, one spare
  EXPECT_GE(on_time, 9);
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

namespace {
// A four-way crossing X at the origin with arms west (w: (-1000,0) -> (0,0)), east (e: (0,0) -> (1000,0)),
// north (n: (0,0) -> (0,1000)) and south (s: (0,0) -> (0,-1000)); observed positions in local metres.
struct Cross : PipelineScene {
  Symbol w = sym.intern("w"), e = sym.intern("e"), n = sym.intern("n"), s = sym.intern("s");

  explicit Cross(bool with_turn_table = true) : PipelineScene(11) {
    for (Symbol r : {w, e, n, s}) ctx.roads[r] = RoadFacts{1, 1, 14, 1000};
    CrossingFacts x{sym.intern("X"), 0, 0, 8, {}, {}};
    auto arm = [&](Symbol road, TravelDirection in, double de, double dn) {
      CrossingArm a{road, in, {}};
      for (int i = 0; i <= 8; ++i) a.line.push_back({de * 10 * i, dn * 10 * i});
      x.arms.push_back(a);
    };
    arm(w, TravelDirection::kForward, -1, 0);
    arm(e, TravelDirection::kBackward, 1, 0);
    arm(n, TravelDirection::kBackward, 0, 1);
    arm(s, TravelDirection::kBackward, 0, -1);
    ctx.crossings.push_back(x);
    if (with_turn_table) {
      ctx.turns[RoadContext::turn_key(w, TravelDirection::kForward, n, TravelDirection::kForward)] = sym.intern("left");
      ctx.turns[RoadContext::turn_key(w, TravelDirection::kForward, s, TravelDirection::kForward)] = sym.intern("right");
      ctx.turns[RoadContext::turn_key(w, TravelDirection::kForward, e, TravelDirection::kForward)] = sym.intern("straight");
    }
    start();
  }
  // A car driving east on w to the crossing, then along `exit` (north or south) at 12 m/s; observed
  // with noise. Returns the position at time t (true, before noise) and the road it is really on.
  RoadPosition drive(double t, const std::string& track, bool north, double noise, Symbol matched = kNoSymbol) {
    return at(t, track, -60 + 12 * t, north, noise, matched);
  }
  // Track 30 drives north through the crossing and is lost from 10 m before it to 8 m after; track 31
  // then appears on the north road, `jump_m` farther on than the car could have got.
  void lose_at_the_crossing(double jump_m) {
    for (int i = 0; i < 220; ++i) {
      double t = i * 0.05;
      double d = -60 + 12 * t;
      if (d > -10 && d < 8) continue;
      auto p = drive(t, d < 0 ? "30" : "31", true, 1.0);
      if (d >= 8) p.n_m += jump_m, p.s_m += jump_m;
      pipe->push(p, out);
    }
    pipe->finish(out);
  }
  // At `d` metres along the path (0 = the crossing's centre).
  RoadPosition at(double t, const std::string& track, double d, bool north, double noise, Symbol matched = kNoSymbol) {
    std::normal_distribution<double> g(0, noise);
    double pe = d < 0 ? d : 0, pn = d < 0 ? 0 : (north ? d : -d);
    double e_m = pe + g(rng);
    double n_m = pn + g(rng);
    Symbol road = d < 0 ? w : (north ? n : s);
    RoadPosition p = position(t, track, matched != kNoSymbol ? matched : road,
                              d < 0 ? 1000 + e_m : (north ? n_m : -n_m));
    p.e_m = e_m;
    p.n_m = n_m;
    if (std::hypot(p.e_m, p.n_m) < 8) p.crossing = sym.intern("X");
    return p;
  }
};
}  // namespace

TEST(TrafficPipeline, TurnFromTheCrossingArmsWhenTheMatchedRoadJitters) {
  Cross sc;
  for (int i = 0; i < 200; ++i) {
    double t = i * 0.05;
    // Around the crossing the matcher puts the car on the south road and then the east road, longer
    // than on the right roads: the roads held longest before and after would give "straight".
    double d = -60 + 12 * t;
    Symbol wrong = d > -40 && d < -5 ? sc.s : (d > 5 && d < 45 ? sc.e : kNoSymbol);
    auto p = sc.drive(t, "7", true, 1.5, wrong);
    if (wrong == sc.e) p.s_m = 20, p.direction = TravelDirection::kForward;
    sc.pipe->push(p, sc.out);
  }
  sc.pipe->finish(sc.out);
  auto turns = sc.named("turn");
  ASSERT_EQ(turns.size(), 1u);
  EXPECT_EQ(sc.sym.text(turns[0]->args[2]), "left");
  EXPECT_NEAR(turns[0]->t_start, (60 - 8) / 12.0, 0.4);
  EXPECT_NEAR(turns[0]->t_end, (60 + 8) / 12.0, 0.4);
}

TEST(TrafficPipeline, TurnClassFromTheArmsGeometryWithoutATopologyEntry) {
  Cross sc(false);
  for (int i = 0; i < 200; ++i) sc.pipe->push(sc.drive(i * 0.05, "7", false, 1.0), sc.out);
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.single_turn(), "right");
}

TEST(TrafficPipeline, CarLostAtACrossingIsReLinkedOnTheExitRoad) {
  Cross sc;
  sc.lose_at_the_crossing(0);  // track 31 appears 1.5 s later where the car should be
  EXPECT_EQ(sc.pipe->stats().cars, 1u);
  EXPECT_EQ(sc.pipe->stats().relinks, 1u);
  const auto& tracks = sc.pipe->tracks_of(sc.sym.intern("30"));
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(sc.sym.text(tracks[1]), "31");
  auto turns = sc.named("turn");
  ASSERT_EQ(turns.size(), 1u);
  EXPECT_EQ(sc.sym.text(turns[0]->args[2]), "left");
  // Entered (8 m from the centre, 52 m from the start) and left (at 68 m) while unseen: decided when the
  // new track is linked, the times estimated along the way through the gap at constant speed.
  EXPECT_NEAR(turns[0]->t_start, 52 / 12.0, 0.3);
  EXPECT_NEAR(turns[0]->t_end, 68 / 12.0, 0.3);
}

TEST(TrafficPipeline, NewTrackFarFromALostCarIsANewCar) {
  Cross sc;
  sc.lose_at_the_crossing(35);  // appears 35 m farther than the lost car could be
  EXPECT_EQ(sc.pipe->stats().cars, 2u);
  EXPECT_EQ(sc.pipe->stats().relinks, 0u);
  EXPECT_TRUE(sc.named("turn").empty());
}

TEST(TrafficPipeline, ACarCreepingAtTheBorderOfTheAreaMakesNoUTurn) {
  Cross sc;
  // Creeping in a queue at 1.5 m/s from 20 m to 8 m before the centre, its (biased) positions in the area
  // between 13 and 9.5 m before it; then it drives in at 12 m/s and turns left.
  double t = 0, d = -20;
  while (d < 30) {
    RoadPosition p = sc.at(t, "5", d, true, 0.2);
    if (d >= -13 && d < -9.5) p.crossing = sc.sym.intern("X");
    sc.pipe->push(p, sc.out);
    t += 0.05;
    d += 0.05 * (d > -8 ? 12 : 1.5);
  }
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.named("enter_crossing").size(), 2u);  // the border visit is seen ...
  auto turns = sc.named("turn");                      // ... but it is no u-turn
  ASSERT_EQ(turns.size(), 1u);
  EXPECT_EQ(sc.sym.text(turns[0]->args[2]), "left");
}

namespace {
// Cross with the crossing's area given as a polygon (a 12 m square around the centre).
struct CrossWithArea : Cross {
  CrossWithArea() {
    auto& x = ctx.crossings[0];
    x.polygon = {{-6, -6}, {6, -6}, {6, 6}, {-6, 6}};
    x.radius_m = std::hypot(6.0, 6.0);
  }
};
}  // namespace

TEST(TrafficPipeline, CrossingVisitFromTheFilteredPositionInTheArea) {
  // 40 cars turn right through the 12 m area at 8 m/s, in the right-hand lanes (1.6 m right of the road
  // lines), cutting the corner on a 4.4 m arc: 6.9 m of their path lies in the area. Observed at 10 Hz
  // with a bias of 2 m (a different direction per car) and 2.5 m of noise on each axis, so single
  // samples fall outside the area about as often as inside. The input's own flag says "inside" for the
  // raw samples in the area (as the GIS adapter's point-in-crossing query does).
  CrossWithArea sc;
  const Symbol x = sc.sym.intern("X");
  std::normal_distribution<double> g(0, 2.5);
  const double arc = 4.4 * 3.14159265358979 / 2, v = 8;
  int matched = 0;
  for (int k = 0; k < 40; ++k) {
    const double t0 = 30.0 * k, a = 2.4 * k;
    const std::string track = std::to_string(100 + k);
    for (int i = 0; i < 150; ++i) {
      const double t = t0 + i * 0.1, d = -54 + v * (t - t0);  // d: path length past the arc's start
      double e, n;
      Symbol road;
      if (d < 0) e = -6 + d, n = -1.6, road = sc.w;
      else if (d < arc) e = -6 + 4.4 * std::sin(d / 4.4), n = -6 + 4.4 * std::cos(d / 4.4), road = sc.s;
      else e = -1.6, n = -6 - (d - arc), road = sc.s;
      RoadPosition p = sc.position(t, track, road, road == sc.w ? 1000 + e : -n);
      p.e_m = e + 2 * std::cos(a) + g(sc.rng);
      p.n_m = n + 2 * std::sin(a) + g(sc.rng);
      p.crossing = std::fabs(p.e_m) < 6 && std::fabs(p.n_m) < 6 ? x : kNoSymbol;
      sc.pipe->push(p, sc.out);
    }
  }
  sc.pipe->finish(sc.out);
  // The truth: in the area from d = 0 to d = arc.
  for (const Event* e : sc.named("turn")) {
    const double k = std::floor(e->t_start / 30), t_in = 30 * k + 54 / v, t_out = t_in + arc / v;
    matched += sc.sym.text(e->args[2]) == "right" && std::fabs(e->t_start - t_in) <= 1 && std::fabs(e->t_end - t_out) <= 1;
  }
  EXPECT_GE(matched, 38);
  EXPECT_LE(sc.named("turn").size(), 40u);
}

TEST(TrafficPipeline, PositionsBeforeATrackIsACarGiveTheWayIntoTheCrossing) {
  // A track appears 14 m before the crossing's centre and is a car only after its probation, when it is
  // already in the area: its positions from before then still show the arm it came in on (the matcher
  // has it on the exit road all the time).
  Cross sc;
  for (int i = 0; i < 100; ++i) sc.pipe->push(sc.at(i * 0.05, "12", -14 + 12 * i * 0.05, false, 0.5, sc.s), sc.out);
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.single_turn(), "right");
}

TEST(TrafficPipeline, ATrackSeenWhileTheLostCarWasStillSeenIsAnotherCar) {
  // Track 17 is last seen at 5 s; track 42, 6 m behind it at the same speed, started at 4.8 s: within
  // the gate of 17's predicted position, but seen at the same time as 17, so another object.
  Scene sc;
  for (int i = 0; i < 300; ++i) {
    double t = i * 0.05;
    if (t <= 5) sc.pipe->push(sc.at(t, "17", "r1", 100 + 15 * t, 0.5), sc.out);
    if (t >= 4.8) sc.pipe->push(sc.at(t + 0.01, "42", "r1", 94 + 15 * t, 0.5), sc.out);
  }
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.pipe->stats().relinks, 0u);
  EXPECT_EQ(sc.pipe->stats().cars, 2u);
}

TEST(TrafficPipeline, ATrackMovingAgainstItsMatchedDirectionIsNotReLinked) {
  // A slow car (3 m/s) is lost at 5 s; 1 s later a track appears where it would be, matched to the same
  // road and direction but moving the other way at 4 m/s (within the speed gate of 8 m/s).
  Scene sc;
  for (int i = 0; i < 300; ++i) {
    double t = i * 0.05;
    if (t <= 5) sc.pipe->push(sc.at(t, "17", "r1", 100 + 3 * t, 0.3), sc.out);
    if (t >= 6) sc.pipe->push(sc.at(t, "42", "r1", 118 - 4 * (t - 6), 0.3), sc.out);
  }
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.pipe->stats().relinks, 0u);
}

TEST(TrafficPipeline, PassingInsideACrossingIsNoOvertake) {
  // A car (20 m/s) closes on a slow one (2 m/s) that enters crossing X (s 995..1005) first; the car
  // drives through X and is in front when the slow one comes out. Their relation ended when the slow
  // one entered X (as in the ground truth, where a car in a junction is on no road), so the order
  // after it is a new relation, not the end of an overtake.
  Scene sc;
  const Symbol x = sc.sym.intern("X");
  for (int i = 0; i < 240; ++i) {
    const double t = i * 0.05;
    for (auto [track, s] : {std::pair{"slow", 988 + 2 * t}, std::pair{"fast", 860 + 20 * t}}) {
      RoadPosition p = sc.at(t + (track[0] == 'f' ? 0.01 : 0), track, "r1", s);
      if (s >= 995 && s <= 1005) p.crossing = x;
      sc.pipe->push(p, sc.out);
    }
  }
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.named("enter_crossing").size(), 2u);
  EXPECT_TRUE(sc.named("overtake").empty());
}

TEST(TrafficPipeline, ACarLostInsideACrossingLeavesItSoonAfter) {
  // Track 3 is lost in the middle of the crossing at 5 s and never seen again; another car keeps the
  // stream going. The visit ends about crossing_lost_s after the last position, not when the car is
  // given up (relink_max_gap_s later).
  Cross sc;
  for (int i = 0; i < 300; ++i) {
    const double t = i * 0.05;
    if (-60 + 12 * t <= 0) sc.pipe->push(sc.drive(t, "3", true, 0.3), sc.out);
    sc.pipe->push(sc.at(t + 0.01, "4", -300 + 12 * t, true, 0.3), sc.out);
  }
  sc.pipe->finish(sc.out);
  auto leave = sc.named("leave_crossing");
  ASSERT_EQ(leave.size(), 1u);
  EXPECT_GE(leave[0]->t_end, 5 + 0.6);
  EXPECT_LE(leave[0]->t_end, 5 + 0.6 + 0.35);
}

TEST(TrafficPipeline, ACarQueuedAtTheBorderEntersWhenItDrivesOn) {
  // A car creeps in a queue at 2 m/s and stops 1 m before the area (12 m square) for 10 s, its observed
  // position biased 1.5 m forward, i.e. 0.5 m inside the area; then it drives on straight through. It
  // enters when it drives on, not while it waits.
  CrossWithArea sc;
  std::normal_distribution<double> g(0, 0.3);
  for (int i = 0; i < 500; ++i) {
    const double t = i * 0.05;
    // True centre: 2 m/s from e = -20 to e = -7 (6.5 s), 10 s still, then 2 m/s^2 on.
    const double e = t < 6.5 ? -20 + 2 * t : (t < 16.5 ? -7 : -7 + (t - 16.5) * (t - 16.5));
    RoadPosition p = sc.position(t, "8", e < 0 ? sc.w : sc.e, e < 0 ? 1000 + e : e);
    p.e_m = e + 1.5 + g(sc.rng);
    p.n_m = g(sc.rng);
    sc.pipe->push(p, sc.out);
  }
  sc.pipe->finish(sc.out);
  auto enter = sc.named("enter_crossing");
  ASSERT_EQ(enter.size(), 1u);
  EXPECT_NEAR(enter[0]->t_end, 16.5 + 1, 1.0);  // the true centre is inside 1 s after driving on
  EXPECT_EQ(sc.single_turn(), "straight");
}

// Below a tracker's 10-25 Hz, filters, gates and windows must not assume many samples per second.
// At 1 Hz a car at 25 m/s moves 25 m between samples: its along-road filter starts with an unknown
// speed, and a fixed 12 m gate rejected every sample (the speed was never learnt, no relation, no
// overtake). The gate now also allows for the filter's own uncertainty.
TEST(TrafficAtLowRates, OvertakeSeenAtOneHertz) {
  Scene sc;
  for (int i = 0; i < 40; ++i) {
    sc.pipe->push(sc.at(i, "truck", "r1", 100 + 15.0 * i), sc.out);
    sc.pipe->push(sc.at(i + 0.01, "car", "r1", 25.0 * (i + 0.01)), sc.out);
  }
  sc.pipe->finish(sc.out);
  EXPECT_EQ(sc.named("overtake").size(), 1u);
  EXPECT_EQ(sc.pipe->stats().outliers, 0u);
}

// A car on r1 at 20 m/s reaching crossing X (s = 1000) at t = 5 s and leaving on r2, sampled every
// `period` s; the samples with t in [in_from, in_to] carry the crossing flag.
void drive_through_x(Scene& sc, double period, int samples, double in_from, double in_to) {
  const Symbol x = sc.sym.intern("X");
  for (int i = 0; i < samples; ++i) {
    const double t = i * period;
    RoadPosition p = t <= 5 ? sc.at(t, "9", "r1", 900 + 20 * t) : sc.at(t, "9", "r2", 20 * (t - 5));
    if (t >= in_from && t <= in_to) p.crossing = x;
    sc.pipe->push(p, sc.out);
  }
  sc.pipe->finish(sc.out);
}

// At 4 Hz the 0.2 s majority window over the in-crossing flag holds one sample, and it needs two
// votes: no crossing was ever entered; it now keeps at least the last two samples. At 1 Hz a car may
// be seen only once inside a crossing: a track that slow decides on each sample.
TEST(TrafficAtLowRates, TurnAtACrossingAtFourAndAtOneHertz) {
  struct Case {
    double period;
    int samples;
    double in_from, in_to;
  };
  for (const Case& k : {Case{0.25, 40, 4.6, 5.3}, Case{1, 12, 5, 5}}) {
    Scene sc;
    drive_through_x(sc, k.period, k.samples, k.in_from, k.in_to);
    EXPECT_EQ(sc.named("enter_crossing").size(), 1u) << k.period;
    EXPECT_EQ(sc.named("leave_crossing").size(), 1u) << k.period;
    EXPECT_EQ(sc.single_turn(), "left") << k.period;
  }
}

namespace {
// A car on the west arm of `sc` that drives east at 10 m/s, brakes at 4 m/s^2 to stand still with its
// centre at `stop_d` (path metres, 0 = the crossing's centre) for `wait_s`, then drives on at 2 m/s^2
// (straight on, or north when `north`). Observed at 10 Hz with a constant `bias_m` along the way and
// `noise` (per axis). `track_at(t)` names the track of each position ("" = not seen).
struct StopAndGo {
  double stop_d = -100, wait_s = 30, bias_m = 0, noise = 2.5;
  bool north = false;
  // True path position at t; the car stands from t_stop = 5 + 2.5 s (speed below 1 m/s at t_stop - 0.25).
  double d(double t) const {
    const double brake = 5, stand = 7.5, go = 7.5 + wait_s;
    const double d0 = stop_d - 10 * brake - 12.5;  // at t = 0
    if (t < brake) return d0 + 10 * t;
    if (t < stand) return d0 + 10 * brake + 10 * (t - brake) - 2 * (t - brake) * (t - brake);
    if (t < go) return stop_d;
    return stop_d + (t - go) * (t - go);
  }
  template <class TrackAt>
  void run(Cross& sc, double duration, TrackAt track_at) const {
    run_with(sc, duration, [&](double t) -> std::optional<RoadPosition> {
      const std::string track = track_at(t);
      if (track.empty()) return std::nullopt;
      return sc.at(t, track, d(t) + bias_m, north, noise);
    });
  }
  /// As run, each position made by `make(t)` (none: not seen).
  template <class Make>
  void run_with(Cross& sc, double duration, Make make) const {
    for (int i = 0; i < static_cast<int>(duration * 10); ++i)
      if (auto p = make(i * 0.1)) sc.pipe->push(*p, sc.out);
    sc.pipe->finish(sc.out);
  }
};

// The one stop at the crossing recognised, starting within 1.5 s of `t_start`.
void expect_one_stop_from(const Cross& sc, double t_start) {
  auto stops = sc.named("stop_at_crossing");
  ASSERT_EQ(stops.size(), 1u);
  EXPECT_NEAR(stops[0]->t_start, t_start, 1.5);
}
}  // namespace

// A car standing for 30 s, its positions scattered by 2.5 m per axis: one stop, from when it stood
// still, and moving again only when it drives on. (The along-road filter's speed, which follows braking
// and accelerating cars, swings across the 1 m/s / 2 m/s thresholds while the car stands: it gave
// several stops per wait, the last one starting long after the car stood still.)
TEST(TrafficPipeline, StandingCarOnNoisyPositionsIsOneStop) {
  int one_stop = 0, on_time = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    Cross sc;
    sc.rng.seed(seed);
    std::vector<Event> stops, moves;
    sc.pipe->on_primitive([&](const Event& e) {
      if (sc.sym.text(e.name) == "stopped_start") stops.push_back(e);
      if (sc.sym.text(e.name) == "stopped_end") moves.push_back(e);
    });
    StopAndGo car;  // stands from 7.5 s to 37.5 s, 100 m before the crossing
    car.run(sc, 45, [](double) { return std::string("1"); });
    if (stops.size() == 1 && moves.size() == 1 && moves[0].t_end > 37.5) ++one_stop;
    if (!stops.empty() && std::fabs(stops[0].t_start - 7.25) <= 1.5) ++on_time;
  }
  EXPECT_GE(one_stop, 9);
  EXPECT_GE(on_time, 9);
}

// A car brakes to the stop line and waits there 20 s, its observed position biased 3 m forward: 1.5 m
// inside the area while it stands (the braking car's filtered position reaches in as well), so its entry
// is decided while it brakes. It stops within crossing_move_m of where it entered: it has not gone
// through, the visit is undone, and it enters when it drives on. The stop at the crossing starts when it
// stood still and ends at that entry; the turn is timed from it. (Before, the early entry came before
// the stop and no stop at the crossing was recognised; the turn started 20 s early.)
TEST(TrafficPipeline, ACarStoppingAtTheBorderEntersWhenItDrivesOn) {
  CrossWithArea sc;
  StopAndGo car;
  car.stop_d = -7.5, car.wait_s = 20, car.bias_m = 3, car.noise = 0.5;
  car.run(sc, 40, [](double) { return std::string("2"); });
  const double t_go = 7.5 + 20, t_in = t_go + std::sqrt(1.5);  // true centre at the border (-6 m)
  auto stops = sc.named("stop_at_crossing");
  ASSERT_EQ(stops.size(), 1u);
  EXPECT_NEAR(stops[0]->t_start, 7.25, 1.5);
  EXPECT_NEAR(stops[0]->t_end, t_in, 2.0);
  auto turns = sc.named("turn");
  ASSERT_EQ(turns.size(), 1u);
  EXPECT_EQ(sc.sym.text(turns[0]->args[2]), "right");
  EXPECT_NEAR(turns[0]->t_start, t_in, 2.0);
}

// A car waits 12 m before the crossing's centre for 30 s; the tracker loses it for 1.5 s and finds it
// again under a new id, with another bias, matched to the crossing road (near a junction all roads
// meet). Lost standing, it is found where it stood: re-linked, so the stop keeps its start. (Before, a
// car lost outside the area had to be found at its speed times the gap along the way through the
// crossing's centre, and on another arm than the one it came in on: the new track was a new car, and the
// stop at the crossing started when it appeared, 13 s late.)
TEST(TrafficPipeline, ACarLostWaitingAtACrossingIsFoundWhereItStood) {
  Cross sc;
  StopAndGo car;
  car.stop_d = -12, car.wait_s = 30, car.noise = 1.0;
  car.run_with(sc, 50, [&](double t) -> std::optional<RoadPosition> {
    if (t >= 20 && t < 21.5) return std::nullopt;
    const bool second = t >= 21.5;
    return sc.at(t, second ? "b" : "a", car.d(t) + (second ? 1.5 : 0), true, car.noise,
                 second && car.d(t) < 0 ? sc.n : kNoSymbol);
  });
  EXPECT_EQ(sc.pipe->stats().cars, 1u);
  EXPECT_EQ(sc.pipe->stats().relinks, 1u);
  expect_one_stop_from(sc, 7.25);
  EXPECT_EQ(sc.single_turn(), "left");
}

namespace {
// How many of 10 runs (2.5 m spread per axis at 10 Hz) see one speeding episode, on road `exit`, starting
// within 0.5 s of t = 5 s: a car at 20 m/s on w (limit set to 25 m/s) that reaches the crossing's centre
// at 5 s and goes on along e (straight) or n (left), both limited to 14 m/s (threshold 16 m/s).
int speeding_from_the_road_start(bool left) {
  int on_time = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    Cross sc;
    sc.rng.seed(seed);
    sc.ctx.roads[sc.w].speed_limit_mps = 25;  // (the pipeline reads the facts as it goes)
    std::normal_distribution<double> g(0, 2.5);
    for (int i = 0; i < 200; ++i) {
      const double t = i * 0.1, d = -100 + 20 * t;
      const double e = (d < 0 || !left ? d : 0) + g(sc.rng), n = (d < 0 || !left ? 0 : d) + g(sc.rng);
      const Symbol road = d < 0 ? sc.w : (left ? sc.n : sc.e);
      RoadPosition p = sc.position(t, "1", road, d < 0 ? 1000 + e : (left ? n : e));
      p.e_m = e;
      p.n_m = n;
      if (std::hypot(e, n) < 8) p.crossing = sc.sym.intern("X");
      sc.pipe->push(p, sc.out);
    }
    sc.pipe->finish(sc.out);
    auto sp = sc.named("speeding");
    on_time += sp.size() == 1 && sc.sym.text(sp[0]->args[1]) == (left ? "n" : "e") && std::fabs(sp[0]->t_start - 5) <= 0.5;
  }
  return on_time;
}
}  // namespace

// Speeding from observed positions: a car that comes onto a road above its limit (here straight on
// through the crossing, from a 25 m/s road onto a 14 m/s one at 20 m/s) is speeding from the moment it
// is on it. (The mean speed over the along-road travel of the window restarted where the matched road
// changed, and the episode was stamped a second or more after the car came onto the road.)
TEST(TrafficPipeline, ACarComingOntoASlowerRoadIsSpeedingFromItsStart) { EXPECT_GE(speeding_from_the_road_start(false), 9); }

// The same after a left turn: the line through the positions of a window that holds the turn is shorter
// than the way the car went (at 20 m/s, the window's mean speed fell below the end threshold 2-3 s after
// the turn and the episode restarted 1.5 s late), so the window starts after the turn.
TEST(TrafficPipeline, ACarTurningOntoASlowerRoadIsSpeedingFromItsStart) { EXPECT_GE(speeding_from_the_road_start(true), 9); }

// A car 0.5 m/s below the speeding threshold (limit 25 + 2 m/s) for 35 s, its positions scattered by
// 2.5 m per axis at 10 Hz, is not speeding: the mean speed over 8 s of positions stays below. (Over 4 s
// of along-road travel the noise took it over the threshold now and then, and the end of an episode
// at limit + 1 m/s then kept it for 5 s: several false episodes per run.)
TEST(TrafficPipeline, ACarJustBelowTheThresholdIsNotSpeeding) {
  std::size_t episodes = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    Cross sc;
    sc.rng.seed(seed);
    sc.ctx.roads[sc.w].speed_limit_mps = 25;
    for (int i = 0; i < 350; ++i) {
      const double t = i * 0.1;
      sc.pipe->push(sc.at(t, "1", -990 + 26.5 * t, true, 2.5), sc.out);
    }
    sc.pipe->finish(sc.out);
    episodes += sc.named("speeding").size();
  }
  EXPECT_LE(episodes, 1u);
}

// A car waits 22 m from the crossing's area (within near_crossing_m) for 30 s; one of its positions is an
// outlier 25 m to the side. While the car stands, nearness is from its filtered position, which skips
// the outlier: the stop at the crossing is recognised from when it stood. (From the single observed
// position the outlier ended the nearness and started it again after the stop had begun.)
TEST(TrafficPipeline, AnOutlierOfAWaitingCarDoesNotEndItsNearness) {
  Cross sc;
  StopAndGo car;
  car.stop_d = -30, car.wait_s = 30, car.noise = 1.0;
  car.run_with(sc, 50, [&](double t) -> std::optional<RoadPosition> {
    RoadPosition p = sc.at(t, "w1", car.d(t), true, car.noise);
    if (std::fabs(t - 20) < 0.01) p.n_m += 25;  // across the road: the along-road outlier gate does not see it
    return p;
  });
  expect_one_stop_from(sc, 7.25);
}

// A car standing in a queue keeps its direction: with no motion the matcher's direction comes from the
// lateral position alone, which a bias puts on the other side of a two-way road. The queued car's
// positions are matched to the other direction after it stopped; two oncoming cars pass it. Before the
// hold the standing car turned round and each oncoming car "overtook" it.
TEST(TrafficPipeline, AStandingCarKeepsItsDirection) {
  Scene sc;
  std::normal_distribution<double> n(0, 0.8);
  for (int i = 0; i < 60 * 20; ++i) {
    const double t = i * 0.05;
    // Brakes from 10 m/s to a stop at s = 500 (t = 10 s), then stands.
    const double s = t < 10 ? 450 + 10 * t - 0.5 * t * t : 500;
    RoadPosition q = sc.at(t, "queued", "r1", s + n(sc.rng));
    if (t > 15) q.direction = TravelDirection::kBackward;  // seen on the other side of the road
    sc.pipe->push(q, sc.out);
    for (int k = 0; k < 2; ++k) {  // oncoming, 15 m/s from s = 800 at t = 20 s and 35 s
      const double t0 = 20 + 15 * k, so = 800 - 15 * (t - t0);
      if (t < t0 || so < 200) continue;
      RoadPosition o = sc.at(t + 0.01, "oncoming" + std::to_string(k), "r1", so + n(sc.rng));
      o.direction = TravelDirection::kBackward;
      sc.pipe->push(o, sc.out);
    }
  }
  sc.pipe->finish(sc.out);
  EXPECT_TRUE(sc.named("overtake").empty());
}

// A car lost while standing is found again by its new track though the matcher gives the new track the
// other direction (a standing car's direction is only its lateral position): one car, two tracks.
TEST(TrafficPipeline, ACarLostStandingIsReLinkedInEitherMatchedDirection) {
  Scene sc;
  std::normal_distribution<double> n(0, 0.8);
  for (int i = 0; i < 40 * 20; ++i) {
    const double t = i * 0.05;
    if (t > 25 && t < 26.5) continue;  // the tracker loses it for 1.5 s
    const double s = t < 10 ? 450 + 10 * t - 0.5 * t * t : 500;
    RoadPosition p = sc.at(t, t < 25 ? "first" : "second", "r1", s + n(sc.rng));
    if (t >= 25) p.direction = TravelDirection::kBackward;
    sc.pipe->push(p, sc.out);
  }
  sc.pipe->finish(sc.out);
  const auto& tracks = sc.pipe->tracks_of(sc.sym.intern("first"));
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(sc.sym.text(tracks[1]), "second");
  EXPECT_TRUE(sc.pipe->tracks_of(sc.sym.intern("second")).empty());  // not a car of its own
}

// A lost car goes to the new track that continues it best, not to the first whose probation ends: car
// "a" is lost at t = 10 s; 0.5 s later a new vehicle appears 6 m ahead of where "a" would be (within the
// re-link gate) and, 0.05 s after it, "a"'s own new track exactly where it should be. Before, the new
// vehicle took "a" over (and "a"'s own track became another car).
TEST(TrafficPipeline, ALostCarGoesToTheNewTrackThatContinuesItBest) {
  Scene sc;
  for (int i = 0; i < 20 * 20; ++i) {
    const double t = i * 0.05;
    if (t < 10) sc.pipe->push(sc.at(t, "a", "r1", 100 + 10 * t), sc.out);
    if (t >= 10.5) sc.pipe->push(sc.at(t, "newcomer", "r1", 106 + 10 * t), sc.out);
    if (t >= 10.55) sc.pipe->push(sc.at(t + 0.01, "a_again", "r1", 100 + 10 * (t + 0.01)), sc.out);
  }
  sc.pipe->finish(sc.out);
  const auto& tracks = sc.pipe->tracks_of(sc.sym.intern("a"));
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(sc.sym.text(tracks[1]), "a_again");
  EXPECT_EQ(sc.pipe->tracks_of(sc.sym.intern("newcomer")).size(), 1u);  // a car of its own
}
