#include "kestrel/reasoning/chronicle_engine.hpp"

#include <gtest/gtest.h>

#include "kestrel/traffic/pipeline.hpp"

using namespace kestrel::reasoning;
using namespace kestrel::traffic;

namespace {
struct Fixture {
  SymbolTable sym;
  ChronicleSet set;
  std::unique_ptr<ChronicleEngine> engine;
  std::vector<Event> out;

  explicit Fixture(const std::string& text) {
    parse_chronicles(text, "t.chron", traffic_vocabulary(), sym, set);
    finalize_chronicles(set, traffic_vocabulary());
    engine = std::make_unique<ChronicleEngine>(set);
  }
  void push(const std::string& name, std::vector<std::string> args, double t) {
    Event e;
    e.name = sym.intern(name);
    e.arity = static_cast<std::uint8_t>(args.size());
    for (std::size_t i = 0; i < args.size(); ++i) e.args[i] = sym.intern(args[i]);
    e.t_start = e.t_end = t;
    engine->push(e, out);
  }
  std::vector<const Event*> named(const std::string& n) const {
    std::vector<const Event*> r;
    for (const auto& e : out)
      if (sym.text(e.name) == n) r.push_back(&e);
    return r;
  }
};

const char* kOvertake = R"(
chronicle overtake(?a, ?b, ?r) {
  event behind_end(?a, ?b, ?r) at t1
  event in_front_start(?a, ?b, ?r) at t2
  t2 - t1 in [0, 60]
  no behind_start(?a, ?b, ?r) in (t1, t2)
  no in_front_start(?a, ?b, ?r) in (t1, t2)
  report t_start = t1, t_end = t2
})";
}  // namespace

TEST(ChronicleEngine, RecognisesInTheStepOfTheCompletingEventWithExplanation) {
  Fixture f(kOvertake);
  f.push("behind_end", {"A", "B", "r1"}, 10);
  f.push("beside_start", {"A", "B", "r1"}, 10);
  EXPECT_TRUE(f.out.empty());
  f.push("in_front_start", {"A", "B", "r1"}, 13);
  auto got = f.named("overtake");
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->t_start, 10);
  EXPECT_EQ(got[0]->t_end, 13);
  EXPECT_EQ(f.sym.text(got[0]->args[0]), "A");
  ASSERT_TRUE(got[0]->because);
  ASSERT_EQ(got[0]->because->events.size(), 2u);
  EXPECT_EQ(f.sym.text(got[0]->because->events[0].name), "behind_end");
  EXPECT_EQ(got[0]->because->events[1].t_end, 13);
}

TEST(ChronicleEngine, BindingsMustAgree) {
  Fixture f(kOvertake);
  f.push("behind_end", {"A", "B", "r1"}, 10);
  f.push("in_front_start", {"A", "C", "r1"}, 11);
  f.push("in_front_start", {"A", "B", "r2"}, 12);
  EXPECT_TRUE(f.out.empty());
}

TEST(ChronicleEngine, NonOccurrenceKillsAndOnlyTheFirstEndIsUsed) {
  Fixture f(kOvertake);
  f.push("behind_end", {"A", "B", "r"}, 10);
  f.push("behind_start", {"A", "B", "r"}, 11);  // fell back: the instance from t=10 dies
  f.push("behind_end", {"A", "B", "r"}, 12);
  f.push("in_front_start", {"A", "B", "r"}, 14);
  f.push("in_front_end", {"A", "B", "r"}, 14.5);
  f.push("in_front_start", {"A", "B", "r"}, 15);  // flicker: a second start does not make a second overtake
  auto got = f.named("overtake");
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->t_start, 12);
  EXPECT_EQ(got[0]->t_end, 14);
}

TEST(ChronicleEngine, CompleteRecognitionFindsEveryInstance) {
  Fixture f(R"(chronicle pair(?a) {
    event stopped_start(?a) at t1
    event stopped_end(?a) at t2
    t2 - t1 in [0, 10] })");
  f.push("stopped_start", {"A"}, 1);
  f.push("stopped_start", {"A"}, 2);
  f.push("stopped_end", {"A"}, 3);
  EXPECT_EQ(f.named("pair").size(), 2u);
}

TEST(ChronicleEngine, PartialInstancesExpire) {
  Fixture f(kOvertake);
  for (int i = 0; i < 1000; ++i) f.push("behind_end", {"A" + std::to_string(i), "B", "r"}, i * 0.01);
  EXPECT_EQ(f.engine->stats().live, 1000u);
  f.push("stopped_start", {"X"}, 100);  // time passes beyond every window
  EXPECT_EQ(f.engine->stats().live, 0u);
  EXPECT_EQ(f.engine->stats().expired, 1000u);
}

TEST(ChronicleEngine, WaitsForAWindowThatEndsInTheFuture) {
  Fixture f(R"(chronicle speeding(?c, ?r) {
    event over_limit_start(?c, ?r) at t1
    no over_limit_end(?c, ?r) in [t1, t1 + 5]
    report t_start = t1 })");
  f.push("over_limit_start", {"A", "r"}, 0);
  f.push("over_limit_start", {"B", "r"}, 1);
  f.push("over_limit_end", {"B", "r"}, 3);
  f.push("stopped_start", {"X"}, 4.9);
  EXPECT_TRUE(f.out.empty());
  f.push("stopped_start", {"X"}, 5.1);
  auto got = f.named("speeding");
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(f.sym.text(got[0]->args[0]), "A");
  f.push("stopped_start", {"X"}, 10);
  EXPECT_EQ(f.named("speeding").size(), 1u);  // B was violated
}

TEST(ChronicleEngine, ChroniclesAreEventsOfOtherChronicles) {
  Fixture f(std::string(kOvertake) + R"(
chronicle double_overtake(?a, ?b, ?c, ?r) {
  event overtake(?a, ?b, ?r) from s1 to e1
  event overtake(?a, ?c, ?r) from s2 to e2
  e2 - e1 in [0, 30]
  report t_start = s1, t_end = e2
})");
  f.push("behind_end", {"A", "B", "r"}, 1);
  f.push("in_front_start", {"A", "B", "r"}, 2);
  f.push("behind_end", {"A", "C", "r"}, 5);
  f.push("in_front_start", {"A", "C", "r"}, 8);
  auto got = f.named("double_overtake");
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->t_start, 1);
  EXPECT_EQ(got[0]->t_end, 8);
  EXPECT_EQ(f.sym.text(got[0]->args[2]), "C");
}

TEST(ChronicleEngine, LateEventsAreCountedNotUsed) {
  Fixture f(kOvertake);
  f.push("behind_end", {"A", "B", "r"}, 10);
  f.push("in_front_start", {"A", "B", "r"}, 9);
  EXPECT_EQ(f.engine->stats().late, 1u);
  EXPECT_TRUE(f.out.empty());
}

TEST(ChronicleEngine, MemoryFlatOverALongStream) {
  Fixture f(kOvertake);
  std::size_t peak_mid = 0;
  for (int i = 0; i < 200000; ++i) {
    double t = i * 0.05;  // 10000 s
    std::string a = "c" + std::to_string(i % 50), b = "c" + std::to_string((i + 1) % 50);
    f.push(i % 3 ? "behind_end" : "behind_start", {a, b, "r"}, t);
    if (i == 100000) peak_mid = f.engine->stats().live;
  }
  EXPECT_LE(f.engine->stats().live, peak_mid + 50);
  EXPECT_LT(f.engine->stats().live, 2000u);
}

// The standard traffic chronicles on one pair of cars cycling behind -> beside -> in front -> beside ->
// behind and through crossings for 10 minutes: partial instances stay few. With `from t to d` events
// (estimated and decision times) an instance started by a later event (in_front_start,
// in_crossing_end) could wait up to two minutes for an earlier one that might still be decided late,
// unless the chronicle says the decisions come in order (d2 - d1 >= 0); without that, the chronicle
// benchmark kept 14x the partial instances and ran 10x slower.
TEST(ChronicleEngine, StandardChroniclesKeepFewPartialInstances) {
  Fixture f(standard_traffic_chronicles());
  const char* rel[][2] = {{"behind_end", "beside_start"}, {"beside_end", "in_front_start"},
                          {"in_front_end", "beside_start"}, {"beside_end", "behind_start"}};
  const char* visit[] = {"near_crossing_start", "in_crossing_start", "in_crossing_end", "near_crossing_end"};
  for (int i = 0; i < 2400; ++i) {
    const double t = i * 0.25;
    f.push(rel[i % 4][0], {"a", "b", "r"}, t);
    f.push(rel[i % 4][1], {"a", "b", "r"}, t);
    const std::string x = "x" + std::to_string(i / 4 % 3);
    f.push(visit[i % 4], {"a", x}, t + 0.1);
    if (i % 4 == 2) f.push("turned", {"a", x, "left"}, t + 0.2);
  }
  EXPECT_EQ(f.named("overtake").size(), 600u);
  EXPECT_EQ(f.named("turn").size(), 600u);
  EXPECT_LT(f.engine->stats().peak_live, 40u);
}
